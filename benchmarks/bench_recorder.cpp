// The flight recorder's costs (docs/benchmarks.md): one recorded message
// (a BaseState, 13 columns) into the recorder's tap; handing a second's
// worth of rows to run.db's writer on the run's thread; and the writer's
// commit of them (SQLite, WAL), as a counter per commit.
//
//   taskset -c 1 build/bin/bench_recorder --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <filesystem>

#include "amflow/framework/recorder.hpp"
#include "amflow/framework/run_db.hpp"
#include "amflow/msgs/base_state.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

std::shared_ptr<const void> state_at(double t) {
  auto m = std::make_shared<msgs::BaseState>();
  m->stamp = Time::from_seconds(t);
  m->p = Eigen::Vector3d(t, 2 * t, 1.3);
  m->v = Eigen::Vector3d(0.1, 0.2, 0.3);
  m->eta = Eigen::Vector3d(0.01, 0.02, t);
  m->omega = Eigen::Vector3d(0.4, 0.5, 0.6);
  return m;
}

}  // namespace

// One message into a tap, in memory: what every recorded message costs on
// the run's thread.
static void BM_RecordOneMessage(benchmark::State& st) {
  Recorder rec;
  rec.keep_in_memory(false);
  InputPortImpl& tap = rec.add("est.state", message_type<msgs::BaseState>());
  const auto msg = state_at(1.0);
  std::vector<SeriesRows> sink;
  std::size_t n = 0;
  for (auto _ : st) {
    tap.deliver(msg);
    if (++n == 4096) {  // drain now and then, as the commits do: bounded memory
      st.PauseTiming();
      sink.clear();
      rec.drain(sink);
      n = 0;
      st.ResumeTiming();
    }
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_RecordOneMessage);

// A commit of `rows` BaseState rows (the main job records ~4000 rows per
// second of wall time over 8 series): the time is the run thread's hand-over;
// the writer's SQLite time per commit is the counter writer_ms_per_commit.
static void BM_CommitRows(benchmark::State& st) {
  const auto rows = static_cast<int>(st.range(0));
  const fs::path dir = fs::temp_directory_path() / "amflow-bench-recorder";
  fs::create_directories(dir);
  ResolvedGraph g;
  Recorder rec;
  rec.keep_in_memory(false);
  InputPortImpl& tap = rec.add("est.state", message_type<msgs::BaseState>());
  double t = 0;
  {
    RunDatabase db(dir / "run.db", g, {{"name", "bench"}}, {});
    RunResult so_far;
    so_far.metrics["a"] = 1.0;
    for (auto _ : st) {
      st.PauseTiming();
      for (int i = 0; i < rows; ++i) tap.deliver(state_at(t += 0.002));
      st.ResumeTiming();
      db.commit(rec, so_far, t);
    }
    RunResult r;
    db.finish(rec, r, {{"status", "completed"}});
    const auto& s = db.stats();
    st.counters["writer_ms_per_commit"] =
        s.commits ? 1e3 * s.writer_seconds / static_cast<double>(s.commits) : 0.0;
    st.counters["writer_us_per_row"] = s.rows ? 1e6 * s.writer_seconds / static_cast<double>(s.rows) : 0.0;
  }
  st.SetItemsProcessed(st.iterations() * rows);
  fs::remove_all(dir);
}
// Fixed iterations: the untimed deliveries and the writer's commits take far longer
// than the timed hand-over, which would otherwise run for minutes.
BENCHMARK(BM_CommitRows)->Arg(500)->Arg(4000)->Iterations(200)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
