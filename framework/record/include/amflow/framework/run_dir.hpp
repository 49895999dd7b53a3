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
#include "amflow/framework/run_db.hpp"

namespace amflow {

class RunDirectory {
 public:
  /// Creates a fresh folder under `out_root` for this pipeline and seed.
  RunDirectory(const std::filesystem::path& out_root, const PipelineConfig& cfg);
  /// Uses exactly `folder` (created if needed; used by `amflow compare`).
  static RunDirectory at(const std::filesystem::path& folder);
  const std::filesystem::path& path() const { return path_; }

  /// Appends a line to log.txt and flushes it (a crash loses no line).
  void log_line(const std::string& line);
  /// Writes pipeline.yaml (the resolved document).
  void write_pipeline(const ResolvedGraph& g);
  /// Writes provenance.json (replacing it atomically if there is one), and
  /// keeps it for run.db's `provenance` table. Call it before the run, so
  /// that a run that faults or crashes still has it, and again after the run
  /// if something it reports may have changed (a BLAS loaded lazily).
  void write_provenance(const Provenance& p);
  /// Creates run.db (status `running`, with the run's description, the
  /// parameters and the last write_provenance()) and streams `rec` into it:
  /// checkpoint() commits what was recorded since the last commit. Without
  /// it, write_results() writes run.db in one go at the end.
  void begin_recording(const ResolvedGraph& g, Recorder& rec);
  /// Commits the rows recorded since the last commit, the metrics and node
  /// statistics so far and the fault events since (EngineOptions::checkpoint).
  void checkpoint(const RunResult& so_far);
  /// Keeps a fault event for the next commit.
  void fault_event(const FaultEvent& ev) { events_.push_back(ev); }
  /// Writes metrics.json (sorted keys, shortest round-trip numbers: same
  /// run → same bytes) and finishes run.db with everything left, the final
  /// status, metrics and node statistics.
  void write_results(const ResolvedGraph& g, const RunResult& r, Recorder& rec);
  /// The recorder's counters (null before begin_recording()).
  const RunDatabaseStats* recording_stats() const { return db_ ? &db_->stats() : nullptr; }

 private:
  RunDirectory() = default;
  std::map<std::string, std::string> run_info(const ResolvedGraph& g) const;
  void open(const std::filesystem::path& folder);
  std::filesystem::path path_;
  std::ofstream log_;
  std::string started_;
  std::vector<ProvenanceRow> provenance_;
  std::unique_ptr<RunDatabase> db_;
  Recorder* rec_ = nullptr;
  std::vector<FaultEvent> events_;
};

/// metrics.json text for a result (exposed for tests and compare).
std::string metrics_json(const RunResult& r);

/// ages.csv text (realtime runs): one row per measured input, with a header
/// node,input,producer,count,negative,mean_ms,p50_ms,p90_ms,p99_ms,max_ms.
std::string ages_csv(const RunResult& r);

}  // namespace amflow
