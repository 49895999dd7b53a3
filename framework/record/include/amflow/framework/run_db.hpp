#pragma once
/// @file
/// run.db, the run's flight recorder: an SQLite database written while the
/// run goes, so that a run that crashes or is killed keeps what it recorded.
///
/// The database is in WAL mode while the run goes; the run's thread hands
/// the rows recorded since the last commit to a writer thread (a copy, a few
/// microseconds) at most once per commit period (1 s of wall time by
/// default) and at the end; the writer commits them in one transaction with
/// the metrics and node statistics so far. A process killed at any moment
/// leaves a database SQLite opens (the WAL is replayed by the next reader),
/// holding everything up to the last commit, with `run.status` = `running`:
/// read_run_folder() reports such a run as killed. At the end the database
/// is folded back into one file (rollback journal), with the final status.
///
/// Tables: run (key, value), params, metrics (key, value), nodes (per-node
/// statistics), series (topic, type, table_name, rows, columns), one
/// "ts:<topic>" table per recorded output (t, one REAL column per field),
/// columns (table_name, column_name, unit, frame: what each column of a ts:
/// table means, from its message type's fields(); '' where none), provenance
/// (key, value), faults (t, fault, target, action), commits (wall_seconds,
/// sim_time, rows): one row per commit.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/provenance.hpp"
#include "amflow/framework/recorder.hpp"

namespace amflow {

/// Counters of a RunDatabase (for the benchmarks and the run's log).
struct RunDatabaseStats {
  std::uint64_t commits = 0;     ///< transactions committed
  std::uint64_t rows = 0;        ///< series rows written
  std::uint64_t events = 0;      ///< fault events written
  double writer_seconds = 0.0;   ///< wall time the writer thread spent in SQLite
  double handoff_seconds = 0.0;  ///< wall time the run's thread spent handing batches over
};

/// Writes run.db while a run goes. Not copyable. All member functions are
/// called from one thread (the run's); the SQLite work happens on a thread
/// of its own.
class RunDatabase {
 public:
  /// Creates `file` (replacing one that exists) with its tables, the run's
  /// `info` (run table; `status` is set to `running`), the graph's
  /// parameters and `provenance`, and commits them.
  /// @throws std::runtime_error naming the file and SQLite's message.
  RunDatabase(const std::filesystem::path& file, const ResolvedGraph& g,
              const std::map<std::string, std::string>& info,
              const std::vector<ProvenanceRow>& provenance);
  /// Finishes the writer thread; whatever was handed over is committed.
  ~RunDatabase();
  RunDatabase(const RunDatabase&) = delete;
  RunDatabase& operator=(const RunDatabase&) = delete;

  /// Hands the rows `rec` recorded since the last call, the metrics and node
  /// statistics of `so_far` and `events` to the writer, which commits them
  /// as one transaction (status still `running`). Returns at once.
  void commit(Recorder& rec, const RunResult& so_far, double wall_seconds,
              std::vector<FaultEvent> events = {});
  /// The last commit: everything left, the final result and `info`
  /// (updating the run table); waits for the writer, then folds the WAL
  /// back into the database file. @throws std::runtime_error if any
  /// commit failed (the message of the first failure).
  void finish(Recorder& rec, const RunResult& r, const std::map<std::string, std::string>& info,
              std::vector<FaultEvent> events = {});
  const RunDatabaseStats& stats() const { return stats_; }

  struct Batch;
  struct Db;

 private:
  void hand_over(std::unique_ptr<Batch> b);
  void writer_loop();
  std::unique_ptr<Batch> make_batch(Recorder& rec, const RunResult& r, double wall_seconds);

  std::unique_ptr<Db> db_;
  std::filesystem::path file_;
  std::mutex m_;
  std::condition_variable cv_, done_cv_;
  std::deque<std::unique_ptr<Batch>> queue_;
  bool quit_ = false, busy_ = false, finished_ = false;
  std::string error_;                        // first failure on the writer thread
  std::vector<bool> table_made_;             // per series: its table is (being) created
  std::vector<std::uint64_t> written_rows_;  // per series, cumulative
  RunDatabaseStats stats_;
  std::thread writer_;
};

/// What a run folder says about its run (read_run_folder()).
struct RunFolderSummary {
  std::filesystem::path folder;
  bool has_pipeline = false, has_provenance = false, has_metrics_json = false, has_db = false;
  /// `completed`, `faulted` or `interrupted` (the run ended and said so);
  /// `killed` (run.db says `running`: the process died; what was committed
  /// is there); `not started` (no run.db: it died before recording began).
  std::string status;
  std::string message;
  double sim_time = 0.0;      ///< sim time reached (the last commit's, for a killed run)
  double wall_seconds = 0.0;  ///< wall time (the last commit's, for a killed run)
  std::uint64_t commits = 0;
  std::map<std::string, double> metrics;  ///< so far, for a killed run (NaN for NULL)
  struct SeriesInfo {
    std::string topic, type;
    std::uint64_t rows = 0;
    double last_t = 0.0;  ///< NaN if no rows
  };
  std::vector<SeriesInfo> series;
  std::map<std::string, std::string> info;  ///< the run table
  std::uint64_t fault_events = 0;
};

/// Reads a run folder, complete or not. @throws std::runtime_error if the
/// folder does not exist, or if run.db exists but is not a run database
/// (naming the file and what is missing).
RunFolderSummary read_run_folder(const std::filesystem::path& folder);

/// One recorded series of a run folder's run.db: `values` holds
/// t.size() rows of columns.size() values (NaN for NULL).
struct SeriesData {
  std::string topic, type;
  std::vector<std::string> columns;
  /// Per column: its unit and frame ("" if none, or if run.db predates them).
  std::vector<std::string> units, frames;
  std::vector<double> t;
  std::vector<double> values;
  double at(std::size_t row, std::size_t col) const { return values[row * columns.size() + col]; }
};

/// Reads the series `topic` of a run folder (finished or killed). @throws
/// std::runtime_error naming run.db, and the topics it records if `topic` is
/// not one of them.
SeriesData read_series(const std::filesystem::path& folder, const std::string& topic);

/// The summary as a few lines of text (what `amflow report` prints).
std::string summary_text(const RunFolderSummary& s);

}  // namespace amflow
