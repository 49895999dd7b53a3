#pragma once
/// @file
/// The run directory: runs/<name>/<timestamp>-seed<N>[-<variant>]/ with the
/// resolved pipeline.yaml, provenance.json, metrics.json, run.db (SQLite) and
/// log.txt.

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/provenance.hpp"
#include "amflow/framework/recorder.hpp"

namespace amflow {

class RunDirectory {
 public:
  /// Creates a fresh folder under `out_root` for this pipeline and seed.
  RunDirectory(const std::filesystem::path& out_root, const PipelineConfig& cfg);
  /// Uses exactly `folder` (created if needed; used by `amflow compare`).
  static RunDirectory at(const std::filesystem::path& folder);
  const std::filesystem::path& path() const { return path_; }

  /// Appends a line to log.txt.
  void log_line(const std::string& line);
  /// Writes pipeline.yaml (the resolved document).
  void write_pipeline(const ResolvedGraph& g);
  /// Writes provenance.json (replacing it atomically if there is one), and
  /// keeps it for run.db's `provenance` table. Call it before the run, so
  /// that a run that faults or crashes still has it, and again after the run
  /// if something it reports may have changed (a BLAS loaded lazily).
  void write_provenance(const Provenance& p);
  /// Writes metrics.json (sorted keys, shortest round-trip numbers: same
  /// run → same bytes) and run.db, whose `provenance` table holds the last
  /// write_provenance() (empty if none).
  void write_results(const ResolvedGraph& g, const RunResult& r, const Recorder& rec);

 private:
  RunDirectory() = default;
  void open(const std::filesystem::path& folder);
  std::filesystem::path path_;
  std::ofstream log_;
  std::string started_;
  std::vector<ProvenanceRow> provenance_;
};

/// metrics.json text for a result (exposed for tests and compare).
std::string metrics_json(const RunResult& r);

/// Writes run.db; `provenance` fills its `provenance (key, value)` table
/// (flatten_provenance()). @throws std::runtime_error naming SQLite's message.
void write_run_database(const std::filesystem::path& file, const ResolvedGraph& g,
                        const RunResult& r, const Recorder& rec,
                        const std::map<std::string, std::string>& info,
                        const std::vector<ProvenanceRow>& provenance = {});

}  // namespace amflow
