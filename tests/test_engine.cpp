// The executors: multi-rate schedule, execution order, determinism, faults,
// the non-finite guard, modelled latency, realtime pacing and recording.
#include <sqlite3.h>

#include <cmath>
#include <regex>

#include "amflow/framework/run_db.hpp"
#include "amflow/framework/run_dir.hpp"
#include "test_support.hpp"

using namespace amflow;

namespace {
const char* kHeader = "amflow: 2\nplugins: [testkit, basic]\n";
std::string pipeline(const std::string& clock, const std::string& body) {
  return std::string(kHeader) + "clock: " + clock + "\n" + body;
}
}  // namespace

TEST(SimExecutor, MultiRateScheduleRunsEachNodeAtItsRate) {
  // 30 Hz has no integer period in ns: activations at floor(k 1e9 / 30) must
  // still give exactly 30 per second.
  auto l = test::load_text(pipeline("{ duration: 2.0 }", R"(nodes:
  a: { type: counter, rate: 1000 }
  b: { type: counter, rate: 30 }
  c: { type: counter, rate: 7 }
  sa: { type: sink, rate: 1000, inputs: { in: a.out } }
  sb: { type: sink, trigger: in, inputs: { in: b.out } }
)"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted);
  EXPECT_EQ(r.nodes[0].steps, 2000u);
  EXPECT_EQ(r.nodes[1].steps, 60u);
  EXPECT_EQ(r.nodes[2].steps, 14u);
  EXPECT_EQ(r.metrics.at("sb.count"), 60.0);
  EXPECT_NEAR(r.metrics.at("sb.last_stamp"), std::floor(59 * 1e9 / 30) * 1e-9, 1e-12);
}

TEST(SimExecutor, FeedthroughChainDeliversWithinTheSameTick) {
  // Declared in reverse order on purpose: the engine must order them.
  auto l = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  dst: { type: sink, rate: 10, inputs: { in: r2.out } }
  r2: { type: relay, rate: 10, inputs: { in: r1.out } }
  r1: { type: relay, rate: 10, inputs: { in: src.out } }
  src: { type: counter, rate: 10 }
)"));
  const RunResult r = l->run();
  EXPECT_EQ(r.metrics.at("dst.count"), 10.0);
  EXPECT_EQ(r.metrics.at("dst.max_delay"), 0.0);  // same tick: no delay at all
  EXPECT_EQ(r.metrics.at("dst.last"), 9.0);
  const auto& order = l->graph.order;
  EXPECT_EQ(l->graph.nodes[order.front()].config->name, "src");
  EXPECT_EQ(l->graph.nodes[order.back()].config->name, "dst");
}

TEST(SimExecutor, NonFeedthroughInputSeesThePreviousTick) {
  auto l = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  src: { type: counter, rate: 10 }
  d: { type: delay, rate: 10, inputs: { in: src.out } }
  dst: { type: sink, rate: 10, inputs: { in: d.out } }
)"));
  const RunResult r = l->run();
  // delay publishes (previous input + 1): 0, then 0+1, 1+1, ... 8+1 at the 10th step.
  EXPECT_EQ(r.metrics.at("dst.last"), 9.0);
}

TEST(SimExecutor, ModelledLatencyDelaysOutputsExactlyAndSkipsBusyActivations) {
  auto l = test::load_text(pipeline("{ duration: 2.0 }", R"(nodes:
  policy: { type: counter, rate: 10, latency: 0.05 }
  slow: { type: counter, rate: 10, latency: 0.25 }
  dst: { type: sink, trigger: in, inputs: { in: policy.out } }
  dst2: { type: sink, trigger: in, inputs: { in: slow.out } }
)"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted);
  EXPECT_NEAR(r.metrics.at("dst.min_delay"), 0.05, 1e-12);
  EXPECT_NEAR(r.metrics.at("dst.max_delay"), 0.05, 1e-12);
  EXPECT_EQ(r.metrics.at("dst.count"), 20.0);
  // 0.25 s of compute at 10 Hz: busy for 2 more activations after each start
  // (0.1, 0.2 skipped), so it starts at 0.0, 0.3, 0.6, ... 1.8: 7 runs.
  EXPECT_EQ(r.nodes[1].steps, 7u);
  EXPECT_EQ(r.nodes[1].overruns, 13u);
  EXPECT_EQ(r.metrics.at("engine.overruns.slow"), 13.0);
  EXPECT_NEAR(r.metrics.at("dst2.min_delay"), 0.25, 1e-12);
}

// A triggered asynchronous node whose trigger arrives while it is busy: the
// trigger waits (the node runs on it once free) and is one overrun, not one
// for every 1 kHz tick it waits.
TEST(SimExecutor, BusyTriggeredNodeCountsOneOverrunPerTriggerMessage) {
  auto l = test::load_text(pipeline("{ duration: 2.0 }", R"(nodes:
  src: { type: counter, rate: 10 }
  ticks: { type: counter, rate: 1000 }
  slow: { type: sink, trigger: in, latency: 0.25, inputs: { in: src.out } }
)"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted);
  // Runs at 0.0, then 0.25 (on 0.2's message, waiting since 0.1), 0.5, ...:
  // 8 steps, and the messages that came while busy: 0.1, 0.2, 0.3, 0.4 ...
  EXPECT_EQ(r.nodes[2].steps, 8u);
  // 20 messages: 0.0, 0.5, 1.0, 1.5 found it free; the other 16 came while
  // it was busy, one overrun each (4 of them, 0.2, 0.7, 1.2, 1.7, were
  // still pending when it became free, and started a step).
  EXPECT_EQ(r.nodes[2].overruns, 16u);
}

TEST(SimExecutor, SameSeedGivesIdenticalBytesDifferentSeedDoesNot) {
  const std::string yaml = pipeline("{ duration: 1.0, seed: 11 }", R"(nodes:
  n: { type: noise, rate: 100 }
  dst: { type: sink, rate: 100, inputs: { in: n.out } }
  gen: { type: signal_generator, rate: 50, params: { noise_std: 0.3 } }
record: [n.out, gen.signal]
)");
  auto a = test::load_text(yaml);
  auto b = test::load_text(yaml);
  LoadOptions other;
  other.seed = 12;
  auto c = test::load_text(yaml, other);
  const RunResult ra = a->run(), rb = b->run(), rc = c->run();
  EXPECT_EQ(metrics_json(ra), metrics_json(rb));
  EXPECT_NE(metrics_json(ra), metrics_json(rc));
  ASSERT_EQ(a->recorder.series().size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a->recorder.series()[i]->values, b->recorder.series()[i]->values);
    EXPECT_NE(a->recorder.series()[i]->values, c->recorder.series()[i]->values);
  }
  // The noise is N(0,1): 100 samples have a mean within 4 sigma/sqrt(100).
  EXPECT_NEAR(ra.metrics.at("dst.sum") / 100.0, 0.0, 0.4);
}

TEST(SimExecutor, AddingANodeDoesNotChangeAnotherNodesRandomStream) {
  const std::string base = pipeline("{ duration: 0.5, seed: 5 }", R"(nodes:
  n: { type: noise, rate: 100 }
  dst: { type: sink, rate: 100, inputs: { in: n.out } }
EXTRA
)");
  auto a = test::load_text(std::regex_replace(base, std::regex("EXTRA\n"), ""));
  auto b = test::load_text(
      std::regex_replace(base, std::regex("EXTRA"), "  other: { type: noise, rate: 100 }"));
  EXPECT_EQ(a->run().metrics.at("dst.sum"), b->run().metrics.at("dst.sum"));
}

TEST(Faults, StopPolicyEndsTheRunWithTheNodesName) {
  auto l = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  t: { type: thrower, rate: 10, params: { throw_at_step: 3 } }
  dst: { type: sink, rate: 10, inputs: { in: t.out } }
)"));
  const RunResult r = l->run();
  EXPECT_EQ(r.status, RunStatus::kFaulted);
  EXPECT_TRUE(std::regex_search(
      r.message, std::regex("node 't' \\(thrower\\) failed at t = 0.30* s: step threw: "
                            "deliberate failure at step 3")))
      << r.message;
  EXPECT_EQ(r.metrics.at("dst.last"), 2.0);  // the failing step's output never arrived
  EXPECT_EQ(r.metrics.at("engine.faults.t"), 1.0);
}

TEST(Faults, HoldLastKeepsRunningAndDropsOnlyTheFailedStepsOutput) {
  auto l = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  t: { type: thrower, rate: 10, on_fault: hold_last, params: { throw_at_step: 3 } }
  dst: { type: sink, rate: 10, inputs: { in: t.out } }
)"));
  const RunResult r = l->run();
  EXPECT_EQ(r.status, RunStatus::kCompleted);
  EXPECT_EQ(r.metrics.at("dst.count"), 9.0);       // 10 steps, one dropped
  EXPECT_EQ(r.metrics.at("dst.sum"), 45.0 - 3.0);  // 0..9 without 3
  EXPECT_EQ(r.metrics.at("engine.faults"), 1.0);
}

TEST(Faults, DisablePolicyStopsSteppingTheNode) {
  auto l = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  t: { type: thrower, rate: 10, on_fault: disable, params: { throw_at_step: 4, keep_throwing: true } }
  dst: { type: sink, rate: 10, inputs: { in: t.out } }
)"));
  const RunResult r = l->run();
  EXPECT_EQ(r.status, RunStatus::kCompleted);
  EXPECT_EQ(r.nodes[0].steps, 5u);
  EXPECT_TRUE(r.nodes[0].disabled);
  EXPECT_EQ(r.metrics.at("dst.last"), 3.0);
}

TEST(Faults, NonFiniteCommandNeverReachesItsConsumer) {
  auto l = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  ctrl: { type: nan_command, rate: 100, on_fault: hold_last, params: { nan_at_step: 5 } }
  drv: { type: command_sink, rate: 100, inputs: { command: ctrl.command } }
)"));
  const RunResult r = l->run();
  EXPECT_EQ(r.status, RunStatus::kCompleted);
  EXPECT_EQ(r.metrics.at("drv.nonfinite"), 0.0);
  EXPECT_EQ(r.metrics.at("drv.count"), 99.0);
  EXPECT_EQ(r.metrics.at("engine.faults.ctrl"), 1.0);
  auto s = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  ctrl: { type: nan_command, rate: 100, params: { nan_at_step: 5 } }
  drv: { type: command_sink, rate: 100, inputs: { command: ctrl.command } }
)"));
  const RunResult rs = s->run();
  EXPECT_EQ(rs.status, RunStatus::kFaulted);
  EXPECT_TRUE(std::regex_search(
      rs.message, std::regex("published a non-finite value on output 'command' "
                             "\\(amflow.msgs.WholeBodyCommand, field 'f' component 1\\)")))
      << rs.message;
}

TEST(Inputs, QueueKeepsOrderAndCountsDrops) {
  auto l = test::load_text(pipeline("{ duration: 1.0 }", R"(nodes:
  src: { type: counter, rate: 100 }
  q: { type: queue_sink, rate: 10, inputs: { in: src.out } }
)"));
  const RunResult r = l->run();
  // t = 0: 1 message popped. Each of the 9 later consumer steps finds 10 new
  // messages of which the queue kept the last 4 (6 dropped). The 9 messages
  // after the last consumer step leave 4 queued and 5 more dropped.
  EXPECT_EQ(r.metrics.at("q.popped"), 1.0 + 9 * 4.0);
  EXPECT_EQ(r.metrics.at("q.dropped"), 9 * 6.0 + 5.0);
  EXPECT_EQ(r.metrics.at("q.out_of_order"), 0.0);
}

TEST(Metrics, SameKeyFromTwoNodesIsReported) {
  auto l = test::load_text(pipeline("{ duration: 0.2 }", R"(nodes:
  src: { type: counter, rate: 10 }
  m1: { type: tracking_metrics, rate: 10, inputs: { reference: src.out, measured: src.out } }
  m2: { type: tracking_metrics, rate: 10, inputs: { reference: src.out, measured: src.out } }
)"));
  const RunResult r = l->run();
  ASSERT_EQ(r.metric_conflicts.size(), 3u);
  EXPECT_TRUE(std::regex_search(r.metric_conflicts[0], std::regex("set by both 'm1' and 'm2'")));
}

TEST(RealtimeExecutor, PacesToTheWallClockAndCountsDeadlineMisses) {
  auto l = test::load_text(pipeline("{ mode: realtime, duration: 0.3 }", R"(nodes:
  slow: { type: busy, rate: 100, params: { busy_seconds: 0.02 } }
  src: { type: counter, rate: 100 }
  dst: { type: sink, rate: 100, inputs: { in: src.out } }
)"));
  const auto w0 = std::chrono::steady_clock::now();
  const RunResult r = l->run();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  ASSERT_EQ(r.status, RunStatus::kCompleted);
  EXPECT_GE(wall, 0.3);                        // never faster than the wall clock
  EXPECT_GT(r.nodes[0].deadline_misses, 10u);  // 20 ms of work every 10 ms
  EXPECT_EQ(r.nodes[0].steps, 30u);            // every activation still happens
  EXPECT_EQ(r.metrics.at("engine.deadline_misses.slow"),
            static_cast<double>(r.nodes[0].deadline_misses));
}

TEST(RealtimeExecutor, UnderACpuHogMissesAreCountedTheClockKeepsTimeAndSlowAsyncNodesStallNoOne) {
  // Every core busy with a spinning thread (the other core's load, and
  // ours), a node that takes 25 ms every 100 ms on the executor's thread, and
  // an asynchronous node whose steps take 300 ms on its worker. The 200 Hz
  // probe must still step 600 times in 3 s, its deadline misses counted; the
  // clock must not drift (the executor sleeps to absolute times: the lag of
  // the last fifth is that of the first); and the 300 ms steps must never
  // hold the executor's loop (the probe's largest gap is the 25 ms node's,
  // not 300 ms). The bounds leave room for a loaded test machine: drift and
  // gap are tenths of what a defect would give (a relative sleep loop drifts
  // by the 25 ms node's time per activation: 0.7 s over the run).
  std::atomic<bool> hog_on{true};
  std::vector<std::thread> hogs;
  for (unsigned i = 0; i < std::max(2u, std::thread::hardware_concurrency()); ++i)
    hogs.emplace_back([&] {
      volatile std::uint64_t x = 0;
      while (hog_on.load(std::memory_order_relaxed)) x = x + 1;
    });
  auto l = test::load_text(pipeline("{ mode: realtime, duration: 3.0 }", R"(nodes:
  probe: { type: clock_probe, rate: 200, params: { expected_steps: 600 } }
  late: { type: busy, rate: 10, params: { busy_seconds: 0.025 } }
  policy: { type: busy, rate: 10, latency: 0.01, params: { busy_seconds: 0.3 } }
  dst: { type: sink, trigger: in, inputs: { in: policy.out } }
)"));
  const RunResult r = l->run();
  hog_on = false;
  for (auto& h : hogs) h.join();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_DOUBLE_EQ(r.sim_time.seconds(), 3.0);
  EXPECT_EQ(r.metrics.at("probe.steps"), 600.0);  // every activation happened
  const auto& probe = r.nodes[0];
  ASSERT_EQ(probe.name, "probe");
  EXPECT_GT(probe.deadline_misses, 10u);  // after each of the 30 late steps
  EXPECT_EQ(r.metrics.at("engine.deadline_misses.probe"),
            static_cast<double>(probe.deadline_misses));
  EXPECT_LT(std::abs(r.metrics.at("probe.lag_last") - r.metrics.at("probe.lag_first")), 0.05);
  EXPECT_LT(r.metrics.at("probe.max_lag"), 0.15);
  EXPECT_LT(r.metrics.at("probe.max_gap"), 0.15);  // never the 300 ms step
  EXPECT_GT(r.nodes[2].overruns, 0u);              // the async node skipped activations while busy
  EXPECT_GE(r.metrics.at("dst.count"), 5.0);       // and its outputs still arrived
}

TEST(RealtimeExecutor, AsyncNodeRunsOnItsOwnThreadAndSkipsWhileBusy) {
  auto l = test::load_text(pipeline("{ mode: realtime, duration: 0.4 }", R"(nodes:
  policy: { type: busy, rate: 100, latency: 0.001, params: { busy_seconds: 0.05 } }
  dst: { type: sink, trigger: in, inputs: { in: policy.out } }
)"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted);
  EXPECT_GT(r.nodes[0].overruns, 20u);  // 50 ms of work at 100 Hz: most activations skipped
  EXPECT_GE(r.metrics.at("dst.count"), 2.0);
  EXPECT_GE(r.metrics.at("dst.min_delay"), 0.0);
}

TEST(RealtimeExecutor, SettlesTheLastAsynchronousStepsWhenTheRunEnds) {
  // 20 Hz for 0.5 s: steps at 0, 0.05, ..., 0.45. The tick at 0.45 hands the
  // last steps to the workers and the loop ends at once (0.5 is the end):
  // those steps must still be settled, their outputs delivered (here to
  // the recorder) and their faults counted.
  auto l = test::load_text(pipeline("{ mode: realtime, duration: 0.5 }", R"(nodes:
  src: { type: counter, rate: 20, latency: 0.01 }
  thrower: { type: thrower, rate: 20, latency: 0.01, on_fault: hold_last,
             params: { throw_at_step: 9 } }
record: [src.out]
)"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  ASSERT_EQ(r.nodes[0].name, "src");
  EXPECT_EQ(r.nodes[0].steps, 10u);
  const Series& s = test::series(l->recorder, "src.out");
  ASSERT_EQ(s.rows(), 10u);  // the step at 0.45 too
  EXPECT_DOUBLE_EQ(s.t.back(), 0.45);
  EXPECT_EQ(test::at(s, 9, "value"), 9.0);
  ASSERT_EQ(r.nodes[1].name, "thrower");
  EXPECT_EQ(r.nodes[1].steps, 10u);
  EXPECT_EQ(r.nodes[1].faults, 1u);  // its last step threw
  EXPECT_EQ(r.metrics.at("engine.faults.thrower"), 1.0);
}

TEST(RunDirectory, WritesMetricsPipelineAndSeriesToSqlite) {
  const auto out = test::temp_dir("runs");
  auto l = test::load_text(pipeline("{ duration: 0.5, seed: 2 }", R"(name: rd
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
record: [src.out]
)"));
  RunDirectory dir(out, l->cfg);
  dir.write_pipeline(l->graph);
  const RunResult r = l->run();
  dir.write_results(l->graph, r, l->recorder);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "metrics.json"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "pipeline.yaml"));
  EXPECT_NE(dir.path().string().find("rd/"), std::string::npos);
  EXPECT_NE(dir.path().filename().string().find("-seed2"), std::string::npos);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir.path() / "run.db").c_str(), &db), SQLITE_OK);
  auto scalar = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    double v = NAN;
    if (sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_double(s, 0);
    sqlite3_finalize(s);
    return v;
  };
  EXPECT_EQ(scalar("SELECT COUNT(*) FROM \"ts:src.out\""), 5.0);
  EXPECT_EQ(scalar("SELECT SUM(value) FROM \"ts:src.out\""), 0 + 1 + 2 + 3 + 4.0);
  EXPECT_EQ(scalar("SELECT MAX(t) FROM \"ts:src.out\""), 0.4);
  EXPECT_EQ(scalar("SELECT value FROM metrics WHERE key = 'dst.count'"), 5.0);
  EXPECT_EQ(scalar("SELECT value FROM params WHERE node = 'src' AND name = 'start'"), 0.0);
  EXPECT_EQ(scalar("SELECT steps FROM nodes WHERE name = 'dst'"), 5.0);
  sqlite3_close(db);
}

TEST(RunDirectory, WritesEachColumnsUnitAndFrameFromItsMessagesFields) {
  const auto out = test::temp_dir("runs-units");
  auto l = test::load_text(pipeline("{ duration: 0.3 }", R"(name: units
nodes:
  imu: { type: imu_source, rate: 10 }
  pose: { type: pose_source, rate: 10 }
  f: { type: signal_generator, rate: 10, params: { waveform: constant, amplitude: 1.0 } }
  plant: { type: mass_plant, rate: 10, inputs: { force: f.signal } }
  src: { type: counter, rate: 10 }
record: [imu.imu, pose.pose, plant.position, src.out]
)"));
  RunDirectory dir(out, l->cfg);
  dir.write_pipeline(l->graph);
  const RunResult r = l->run();
  dir.write_results(l->graph, r, l->recorder);

  // Read back as a reader of run.db would: one row per column of each ts:
  // table, in the table's column order.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir.path() / "run.db").c_str(), &db), SQLITE_OK);
  std::vector<std::string> rows;
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT column_name, unit, frame FROM columns WHERE table_name = "
                               "'ts:imu.imu' ORDER BY rowid",
                               -1, &st, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(db);
  while (sqlite3_step(st) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < 3; ++c)
      row +=
          (c ? " " : "") + std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, c)));
    rows.push_back(row);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  EXPECT_EQ(rows, (std::vector<std::string>{
                      "angular_velocity.x rad/s imu", "angular_velocity.y rad/s imu",
                      "angular_velocity.z rad/s imu", "linear_acceleration.x m/s^2 imu",
                      "linear_acceleration.y m/s^2 imu", "linear_acceleration.z m/s^2 imu"}));

  const SeriesData pose = read_series(dir.path(), "pose.pose");
  ASSERT_EQ(pose.columns.size(), 7u);
  EXPECT_EQ(pose.columns[0], "position.x");
  EXPECT_EQ(pose.units[0], "m");
  EXPECT_EQ(pose.frames[0], "parent");
  EXPECT_EQ(pose.columns[3], "orientation.w");
  EXPECT_EQ(pose.units[3], "1");
  EXPECT_EQ(pose.frames[3], "parent_R_child");
  // A Scalar's unit is its port's: mass_plant declares {.unit = "m"}, the
  // test counter none.
  const SeriesData x = read_series(dir.path(), "plant.position");
  EXPECT_EQ(x.units, std::vector<std::string>{"m"});
  const SeriesData n = read_series(dir.path(), "src.out");
  EXPECT_EQ(n.columns, std::vector<std::string>{"value"});
  EXPECT_EQ(n.units, std::vector<std::string>{""});
  EXPECT_EQ(n.t.size(), 3u);
}

TEST(PlantThroughEngine, MassUnderConstantForceMatchesClosedForm) {
  // m x'' = F - c x' from rest: x(t) = F/c (t - (1 - e^{-a t})/a), a = c/m.
  auto l = test::load_text(pipeline("{ duration: 2.0 }", R"(nodes:
  f: { type: signal_generator, rate: 1000, params: { waveform: constant, amplitude: 3.0 } }
  plant: { type: mass_plant, rate: 250, params: { mass: 2.0, damping: 0.8 }, inputs: { force: f.signal } }
  probe: { type: gain, trigger: in, inputs: { in: plant.position } }
record: [probe.out]
)"));
  l->run();
  const Series& s = *l->recorder.series()[0];
  ASSERT_EQ(s.rows(), 500u);
  const double a = 0.8 / 2.0;
  for (std::size_t i = 1; i < s.rows(); i += 37) {
    // The generator runs first in each tick, so the plant's step over
    // [t - h, t] already holds the force: it acts from t = 0.
    const double t = s.t[i];
    const double x = 3.0 / 0.8 * (t - (1.0 - std::exp(-a * t)) / a);
    EXPECT_NEAR(s.values[i], x, 1e-9) << "t = " << s.t[i];
  }
}

TEST(ResolvePath, SearchesThePipelinesFolderThenDataPathNeverTheSourceTree) {
  // A path that exists relative to the source tree only: an installed amflow
  // must not find it there.
  const std::string rel = "pipelines/examples/pid_mass.yaml";
  ASSERT_TRUE(std::filesystem::exists(std::filesystem::path(AMFLOW_SOURCE_DIR) / rel));
  const std::string yaml =
      "amflow: 2\nplugins: [testkit]\nnodes:\n  p: { type: path_probe, params: { file: " + rel +
      " } }\n";
  unsetenv("AMFLOW_DATA_PATH");
  auto l = test::load_text(yaml);
  const auto dir = l->cfg.file.parent_path();
  std::string msg = test::config_error_of([&] { Engine e(l->graph, {}); });
  EXPECT_NE(msg.find("resolved to '" + (dir / rel).lexically_normal().string() + "'"),
            std::string::npos)
      << msg;
  // Next to the pipeline file, it is found there.
  test::write_file(dir / "local.txt", "x\n");
  auto l2 = test::load_file(test::write_file(
      dir / "p2.yaml",
      "amflow: 2\nplugins: [testkit]\nnodes:\n  p: { type: path_probe, params: { file: "
      "local.txt } }\n"));
  msg = test::config_error_of([&] { Engine e(l2->graph, {}); });
  EXPECT_NE(msg.find("resolved to '" + (dir / "local.txt").string() + "'"), std::string::npos)
      << msg;
  // Through AMFLOW_DATA_PATH.
  setenv("AMFLOW_DATA_PATH", AMFLOW_SOURCE_DIR, 1);
  msg = test::config_error_of([&] { Engine e(l->graph, {}); });
  unsetenv("AMFLOW_DATA_PATH");
  EXPECT_NE(
      msg.find("resolved to '" +
               (std::filesystem::path(AMFLOW_SOURCE_DIR) / rel).lexically_normal().string() + "'"),
      std::string::npos)
      << msg;
}
