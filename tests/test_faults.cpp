// Fault injection (the pipeline's `faults:`): the exact effect of every kind
// in sim mode, checked against what the pipeline's rates and the fault's
// window imply (or, for rates, the fault's own random stream drawn again
// here); determinism; validation with every error at once; variants and
// --set; the resolved pipeline; realtime overruns.
#include <cmath>
#include <regex>

#include "amflow/rng.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

struct FaultRun {
  RunResult result;
  std::vector<FaultEvent> events;
  double metric(const std::string& k) const {
    const auto it = result.metrics.find(k);
    if (it == result.metrics.end()) throw std::runtime_error("no metric " + k);
    return it->second;
  }
  bool has(const std::string& k) const { return result.metrics.count(k) > 0; }
};

FaultRun run(test::Loaded& l) {
  FaultRun r;
  EngineOptions o;
  o.fault_event = [&](const FaultEvent& e) { r.events.push_back(e); };
  Engine e(l.graph, std::move(o));
  r.result = e.run();
  return r;
}

FaultRun run_text(const std::string& yaml, const LoadOptions& opts = {}) {
  auto l = test::load_text(yaml, opts);
  return run(*l);
}

/// A counter at `hz` into a probe triggered by its input, and `faults`.
std::string counter_probe(double hz, double duration, const std::string& faults,
                          const std::string& extra_nodes = "") {
  return "amflow: 2\nplugins: [testkit]\nclock: { duration: " + std::to_string(duration) +
         ", seed: 3 }\nnodes:\n  src: { type: counter, rate: " + std::to_string(hz) +
         " }\n  dst: { type: probe, trigger: in, inputs: { in: src.out } }\n" + extra_nodes +
         "faults:\n" + faults;
}

/// The probe's records: (arrival time, stamp, value) of each message.
struct Seen {
  double t, stamp, value;
};
std::vector<Seen> seen(const FaultRun& r, const std::string& probe = "dst") {
  std::vector<Seen> v;
  const auto n = static_cast<std::size_t>(r.metric(probe + ".count"));
  for (std::size_t i = 0; i < n; ++i) {
    const std::string k = "[" + std::to_string(i) + "]";
    v.push_back({r.metric(probe + ".t" + k), r.metric(probe + ".stamp" + k),
                 r.metric(probe + ".value" + k)});
  }
  return v;
}

/// The messages a fault with `rate` acts on, drawn again from its stream:
/// message k (at k / hz) is in the window [start, end) and draws < rate.
std::vector<int> drawn(std::uint64_t seed, const std::string& fault, double rate, int messages,
                       double hz, double start = 0, double end = 1e9) {
  Rng rng(Rng::derive_seed(seed, "faults." + fault + ".decisions"));
  std::vector<int> hit;
  for (int k = 0; k < messages; ++k) {
    const double t = Time::from_seconds(k / hz).seconds();
    if (t < start || t >= end) continue;
    if (rng.uniform() < rate) hit.push_back(k);
  }
  return hit;
}

}  // namespace

// ------------------------------------------------------------ edge kinds

TEST(FaultInjection, DropInWindowRemovesExactlyTheMessagesInIt) {
  // 100 Hz for 5 s: messages at k / 100; [2.0, 3.5) holds k = 200..349.
  const FaultRun r =
      run_text(counter_probe(100, 5, "  gap: { input: dst.in, kind: drop, window: [2.0, 3.5] }\n"));
  ASSERT_EQ(r.result.status, RunStatus::kCompleted) << r.result.message;
  EXPECT_EQ(r.metric("faults.gap.applied"), 150);
  EXPECT_EQ(r.metric("dst.count"), 500 - 150);
  const auto s = seen(r);
  for (const auto& m : s) EXPECT_FALSE(m.stamp >= 2.0 && m.stamp < 3.5) << m.stamp;
  EXPECT_EQ(s[199].value, 199);
  EXPECT_EQ(s[200].value, 350);
  // A window without a rate reports its edges, not every message.
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[0].action, "begin");
  EXPECT_EQ(r.events[0].t, Time::from_seconds(2.0));
  EXPECT_EQ(r.events[0].target, "dst.in");
  EXPECT_EQ(r.events[1].action, "end (150 affected)");
  EXPECT_EQ(r.events[1].t, Time::from_seconds(3.5));
}

TEST(FaultInjection, DropWithRateHitsTheMessagesItsStreamDraws) {
  const FaultRun r = run_text(
      counter_probe(100, 5, "  flaky: { input: dst.in, kind: drop, rate: 0.1, window: [1, 4] }\n"));
  const auto hit = drawn(3, "flaky", 0.1, 500, 100, 1, 4);
  ASSERT_GT(hit.size(), 10u);
  EXPECT_EQ(r.metric("faults.flaky.applied"), static_cast<double>(hit.size()));
  EXPECT_EQ(r.metric("dst.count"), 500.0 - static_cast<double>(hit.size()));
  ASSERT_EQ(r.events.size(), hit.size());  // one event per dropped message
  for (std::size_t i = 0; i < hit.size(); ++i) {
    EXPECT_EQ(r.events[i].t, Time::from_seconds(hit[i] / 100.0));
    EXPECT_EQ(r.events[i].action, "drop");
  }
}

TEST(FaultInjection, DelayShiftsArrivalByExactlyTheDelayAndKeepsOrder) {
  // 100 Hz; messages stamped in [1, 2) arrive 0.2 s late. The link is
  // FIFO: messages after the window wait behind the last delayed one.
  const FaultRun r = run_text(counter_probe(
      100, 4, "  lag: { input: dst.in, kind: delay, delay: 0.2, window: [1.0, 2.0] }\n"));
  EXPECT_EQ(r.metric("faults.lag.applied"), 100);
  int late = 0;
  double prev = -1;
  for (const auto& m : seen(r)) {
    const double d = m.t - m.stamp;
    EXPECT_GT(m.stamp, prev) << "out of order";
    prev = m.stamp;
    if (m.stamp >= 1.0 - 1e-9 && m.stamp < 1.985) {
      EXPECT_NEAR(d, 0.2, 1e-9) << m.stamp;
      ++late;
    } else if (m.stamp < 1.0 || m.stamp > 2.185) {
      EXPECT_NEAR(d, 0.0, 1e-9) << m.stamp;
    }
  }
  // Stamps 1.00..1.98 are each seen 0.2 s late; 1.99 arrives at 2.19 with
  // the backlog and the live 2.19 message, which the probe sees.
  EXPECT_EQ(late, 99);
}

TEST(FaultInjection, FreezeRepeatsTheLastMessageBeforeTheFault) {
  // 10 Hz: in [1, 2) every message is replaced by the one of t = 0.9.
  const FaultRun r = run_text(
      counter_probe(10, 3, "  stuck: { input: dst.in, kind: freeze, window: [1.0, 2.0] }\n"));
  EXPECT_EQ(r.metric("faults.stuck.applied"), 10);
  const auto s = seen(r);
  ASSERT_EQ(s.size(), 30u);
  for (const auto& m : s) {
    if (m.t >= 1.0 - 1e-9 && m.t < 2.0 - 1e-9) {
      EXPECT_EQ(m.value, 9) << m.t;
      EXPECT_NEAR(m.stamp, 0.9, 1e-9) << m.t;
    } else {
      EXPECT_NEAR(m.value, std::round(m.t * 10), 1e-9);
    }
  }
}

TEST(FaultInjection, FreezeWithRestampGivesTheRepeatedMessageTheNewStamp) {
  const FaultRun r = run_text(counter_probe(
      10, 3, "  stuck: { input: dst.in, kind: freeze, window: [1.0, 2.0], restamp: true }\n"));
  for (const auto& m : seen(r))
    if (m.t >= 1.0 - 1e-9 && m.t < 2.0 - 1e-9) {
      EXPECT_EQ(m.value, 9) << m.t;
      EXPECT_NEAR(m.stamp, m.t, 1e-9);
    }
}

TEST(FaultInjection, OutputFaultTakesOneDecisionPerMessageForEveryConsumer) {
  const FaultRun r =
      run_text(counter_probe(100, 3, "  flaky: { output: src.out, kind: drop, rate: 0.3 }\n",
                             "  dst2: { type: probe, trigger: in, inputs: { in: src.out } }\n"));
  const auto hit = drawn(3, "flaky", 0.3, 300, 100);
  EXPECT_EQ(r.metric("faults.flaky.applied"), static_cast<double>(hit.size()));
  EXPECT_EQ(r.metric("dst.count"), 300.0 - static_cast<double>(hit.size()));
  const auto a = seen(r, "dst"), b = seen(r, "dst2");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].value, b[i].value);
}

// ------------------------------------------------------------ value kinds

namespace {
std::string imu_pipeline(const std::string& faults, double duration = 5) {
  return "amflow: 2\nplugins: [testkit]\nclock: { duration: " + std::to_string(duration) +
         ", seed: 11 }\nnodes:\n  imu: { type: imu_source, rate: 200 }\n"
         "  probe: { type: imu_probe, trigger: imu, inputs: { imu: imu.imu } }\nfaults:\n" +
         faults;
}
}  // namespace

TEST(FaultInjection, NoiseHasTheStandardDeviationSigma) {
  // 1000 samples x 6 components: the sample std of N(0, 0.5) is within
  // 0.5 / sqrt(2 * 6000) = 0.0046 (one sigma); 5% is over five.
  const FaultRun r = run_text(
      imu_pipeline("  n: { input: probe.imu, kind: noise, sigma: 0.5, window: [0, 5] }\n"));
  EXPECT_EQ(r.metric("probe.count"), 1000);
  EXPECT_EQ(r.metric("faults.n.applied"), 1000);
  EXPECT_EQ(r.metric("probe.deviant"), 1000);
  EXPECT_NEAR(r.metric("probe.std"), 0.5, 0.025);
}

TEST(FaultInjection, SpikeChangesOneComponentOfOneMessageByTheMagnitude) {
  const FaultRun r =
      run_text(imu_pipeline("  s: { input: probe.imu, kind: spike, magnitude: 30, rate: 0.05 }\n"));
  const auto hit = drawn(11, "s", 0.05, 1000, 200);
  ASSERT_GT(hit.size(), 20u);
  EXPECT_EQ(r.metric("faults.s.applied"), static_cast<double>(hit.size()));
  EXPECT_EQ(r.metric("probe.deviant"), static_cast<double>(hit.size()));
  EXPECT_EQ(r.metric("probe.deviant_components"), static_cast<double>(hit.size()));
  EXPECT_NEAR(r.metric("probe.max_dev"), 30, 1e-9);
  EXPECT_NEAR(r.metric("probe.min_dev"), 30, 1e-9);
  ASSERT_EQ(r.events.size(), hit.size());
  const std::regex re(R"(spike (angular_velocity|linear_acceleration)\[[012]\] [+-]30)");
  for (const auto& e : r.events) EXPECT_TRUE(std::regex_match(e.action, re)) << e.action;
}

TEST(FaultInjection, NoiseKeepsQuaternionsUnitAndLeavesNoFieldAlone) {
  // 1000 poses, noise 0.1 on position and orientation: every orientation
  // moved and renormalised; position std 0.1 within 5% (3000 samples).
  const FaultRun r = run_text(
      "amflow: 2\nplugins: [testkit]\nclock: { duration: 5, seed: 2 }\nnodes:\n"
      "  mocap: { type: pose_source, rate: 200 }\n"
      "  probe: { type: pose_probe, trigger: pose, inputs: { pose: mocap.pose } }\n"
      "faults:\n  n: { input: probe.pose, kind: noise, sigma: 0.1, window: [0, 5] }\n");
  EXPECT_EQ(r.metric("probe.count"), 1000);
  EXPECT_EQ(r.metric("probe.rotated"), 1000);
  EXPECT_LT(r.metric("probe.max_norm_error"), 1e-12);
  EXPECT_NEAR(r.metric("probe.position_std"), 0.1, 0.005);
}

TEST(FaultInjection, NonfiniteReachesTheConsumer) {
  const FaultRun r =
      run_text(imu_pipeline("  bad: { input: probe.imu, kind: nonfinite, window: [1, 2] }\n"));
  EXPECT_EQ(r.metric("probe.nonfinite"), 200);
  EXPECT_EQ(r.metric("probe.count"), 1000);
}

TEST(FaultInjection, NonfiniteReachesTheConsumerOfAGuardedCommand) {
  // The finite guard is the producer's: a fault on the wire gets past it,
  // as a corrupted bus would.
  const FaultRun r = run_text(
      "amflow: 2\nplugins: [testkit]\nclock: { duration: 2 }\nnodes:\n"
      "  cmd: { type: nan_command, rate: 10, params: { nan_at_step: 1000 } }\n"
      "  sink: { type: command_sink, trigger: command, inputs: { command: cmd.command } }\n"
      "faults:\n  bad: { input: sink.command, kind: nonfinite, value: inf, window: [0.5, 1.0] }\n");
  ASSERT_EQ(r.result.status, RunStatus::kCompleted) << r.result.message;
  EXPECT_EQ(r.metric("sink.nonfinite"), 5);
  EXPECT_EQ(r.metric("sink.count"), 20);
}

namespace {
std::string cloud_pipeline(const std::string& faults) {
  return "amflow: 2\nplugins: [testkit]\nclock: { duration: 3, seed: 5 }\nnodes:\n"
         "  lidar: { type: cloud_source, rate: 10, params: { points: 1000, range: 10 } }\n"
         "  probe: { type: cloud_probe, trigger: cloud, inputs: { cloud: lidar.cloud } }\n"
         "faults:\n" +
         faults;
}
}  // namespace

TEST(FaultInjection, DegradeKeepsTheFractionOfThePoints) {
  const FaultRun r = run_text(
      cloud_pipeline("  d: { input: probe.cloud, kind: degrade, keep: 0.3, window: [1, 2] }\n"));
  ASSERT_EQ(r.metric("probe.count"), 30);
  for (int i = 0; i < 30; ++i)
    EXPECT_EQ(r.metric("probe.points[" + std::to_string(i) + "]"), i >= 10 && i < 20 ? 300 : 1000)
        << i;
  EXPECT_NEAR(r.metric("probe.max_range_dev"), 0, 1e-5);  // the kept points are unchanged
}

TEST(FaultInjection, NoiseOnACloudIsARangeErrorOfSigma) {
  // 30 scans x 1000 points: sample std within 0.05 / sqrt(60000) = 0.0002.
  const FaultRun r = run_text(
      cloud_pipeline("  n: { input: probe.cloud, kind: noise, sigma: 0.05, window: [0, 3] }\n"));
  EXPECT_NEAR(r.metric("probe.range_std"), 0.05, 0.002);
  EXPECT_EQ(r.metric("probe.total_points"), 30000);
}

TEST(FaultInjection, BlackZeroesEveryPixel) {
  const FaultRun r = run_text(
      "amflow: 2\nplugins: [testkit]\nclock: { duration: 3 }\nnodes:\n"
      "  cam: { type: image_source, rate: 10 }\n"
      "  probe: { type: image_probe, trigger: image, inputs: { image: cam.image } }\n"
      "faults:\n  dark: { input: probe.image, kind: black, window: [1, 2] }\n");
  EXPECT_EQ(r.metric("probe.count"), 30);
  EXPECT_EQ(r.metric("probe.black"), 10);
  EXPECT_EQ(r.metric("faults.dark.applied"), 10);
}

TEST(FaultInjection, ValueFaultsNeverChangeTheProducersMessage) {
  // Two consumers of one output, the fault on one of them: the other sees
  // clean samples.
  const FaultRun r = run_text(
      "amflow: 2\nplugins: [testkit]\nclock: { duration: 2 }\nnodes:\n"
      "  imu: { type: imu_source, rate: 200 }\n"
      "  probe: { type: imu_probe, trigger: imu, inputs: { imu: imu.imu } }\n"
      "  clean: { type: imu_probe, trigger: imu, inputs: { imu: imu.imu } }\n"
      "faults:\n  n: { input: probe.imu, kind: noise, sigma: 1, window: [0, 2] }\n");
  EXPECT_EQ(r.metric("probe.deviant"), 400);
  EXPECT_EQ(r.metric("clean.deviant"), 0);
  EXPECT_EQ(r.metric("clean.count"), 400);
}

// ------------------------------------------------------------ node kinds

namespace {
std::string thrower(const std::string& policy) {
  return "amflow: 2\nplugins: [testkit]\nclock: { duration: 3 }\nnodes:\n"
         "  src: { type: counter, rate: 10, on_fault: " +
         policy +
         " }\n  dst: { type: sink, trigger: in, inputs: { in: src.out } }\n"
         "faults:\n  crash: { node: src, kind: throw, window: [1.0, 1.5] }\n";
}
}  // namespace

TEST(FaultInjection, ThrowUnderStopEndsTheRunNamingTheFault) {
  const FaultRun r = run_text(thrower("stop"));
  EXPECT_EQ(r.result.status, RunStatus::kFaulted);
  EXPECT_NE(r.result.message.find("node 'src' (counter) failed at t = 1.0"), std::string::npos)
      << r.result.message;
  EXPECT_NE(r.result.message.find("injected fault 'crash' (kind throw)"), std::string::npos)
      << r.result.message;
  EXPECT_EQ(r.metric("faults.crash.applied"), 1);
}

TEST(FaultInjection, ThrowUnderHoldLastKeepsTheNodeRunning) {
  const FaultRun r = run_text(thrower("hold_last"));
  ASSERT_EQ(r.result.status, RunStatus::kCompleted) << r.result.message;
  EXPECT_EQ(r.metric("faults.crash.applied"), 5);  // steps at 1.0 .. 1.4
  EXPECT_EQ(r.metric("engine.faults.src"), 5);
  EXPECT_EQ(r.metric("dst.count"), 30 - 5);
}

TEST(FaultInjection, OverrunInSimDelaysTheOutputsAndCountsOverruns) {
  // 10 Hz; the step at 1.0 overruns by 0.25 s: its output appears at 1.25,
  // the activations at 1.1 and 1.2 find the node busy.
  const FaultRun r = run_text(counter_probe(
      10, 3, "  stall: { node: src, kind: overrun, duration: 0.25, window: [1.0, 1.05] }\n"));
  ASSERT_EQ(r.result.status, RunStatus::kCompleted) << r.result.message;
  EXPECT_EQ(r.metric("faults.stall.applied"), 1);
  EXPECT_EQ(r.metric("engine.overruns.src"), 2);
  bool found = false;
  for (const auto& m : seen(r)) {
    EXPECT_FALSE(std::abs(m.stamp - 1.1) < 1e-9 || std::abs(m.stamp - 1.2) < 1e-9);
    if (std::abs(m.stamp - 1.0) < 1e-9) {
      found = true;
      EXPECT_NEAR(m.t, 1.25, 1e-9);
    } else {
      EXPECT_NEAR(m.t, m.stamp, 1e-9);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(r.metric("dst.count"), 28);
}

TEST(FaultInjection, OverrunInRealtimeShowsInTheStepTime) {
  auto l = test::load_text(
      "amflow: 2\nplugins: [testkit]\nclock: { mode: realtime, duration: 0.3 }\nnodes:\n"
      "  src: { type: counter, rate: 20 }\n"
      "  dst: { type: sink, trigger: in, inputs: { in: src.out } }\n"
      "faults:\n  stall: { node: src, kind: overrun, duration: 0.05, window: [0.1, 0.12] }\n");
  const FaultRun r = run(*l);
  ASSERT_EQ(r.result.status, RunStatus::kCompleted) << r.result.message;
  EXPECT_EQ(r.metric("faults.stall.applied"), 1);
  for (const auto& n : r.result.nodes) {
    if (n.name == "src") {
      EXPECT_GE(n.max_step_seconds, 0.05);  // a sleep lasts at least that
    }
  }
}

TEST(FaultInjection, DelayInRealtimeIsDeliveredAtItsDueTick) {
  // The realtime executor wakes for a delayed message: its tick is the due
  // time, so the probe sees it exactly `delay` after its stamp (sim times;
  // nothing here depends on how long anything took).
  auto l = test::load_text(
      "amflow: 2\nplugins: [testkit]\nclock: { mode: realtime, duration: 0.3 }\nnodes:\n"
      "  src: { type: counter, rate: 50 }\n"
      "  dst: { type: probe, trigger: in, inputs: { in: src.out } }\n"
      "faults:\n  lag: { input: dst.in, kind: delay, delay: 0.01, window: [0.1, 0.2] }\n");
  const FaultRun r = run(*l);
  ASSERT_EQ(r.result.status, RunStatus::kCompleted) << r.result.message;
  EXPECT_EQ(r.metric("faults.lag.applied"), 5);  // 0.10, 0.12, ..., 0.18
  int late = 0;
  for (const auto& m : seen(r)) {
    const double d = m.t - m.stamp;
    if (m.stamp > 0.1 - 1e-9 && m.stamp < 0.19) {
      EXPECT_NEAR(d, 0.01, 1e-9) << m.stamp;  // between two of the counter's ticks
      ++late;
    }
  }
  EXPECT_EQ(late, 5);
}

// ------------------------------------------------------------ determinism, metrics

TEST(FaultInjection, SameSeedSameEventsOtherSeedOtherEvents) {
  const std::string yaml =
      counter_probe(100, 3,
                    "  flaky: { input: dst.in, kind: drop, rate: 0.2 }\n"
                    "  lag: { input: dst.in, kind: delay, delay: 0.05, rate: 0.05 }\n");
  auto events = [&](std::uint64_t seed) {
    LoadOptions o;
    o.seed = seed;
    const FaultRun r = run_text(yaml, o);
    std::vector<std::string> v;
    for (const auto& e : r.events)
      v.push_back(std::to_string(e.t.ns) + " " + e.fault + " " + e.action);
    v.push_back(std::to_string(r.metric("faults.flaky.applied")) + " " +
                std::to_string(r.metric("faults.lag.applied")) + " " +
                std::to_string(r.metric("dst.count")));
    return v;
  };
  const auto a = events(1), b = events(1), c = events(2);
  EXPECT_GT(a.size(), 20u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(FaultInjection, AppliedMetricForEveryEnabledFaultEvenIfZero) {
  const FaultRun r = run_text(
      counter_probe(10, 2,
                    "  never: { input: dst.in, kind: drop, window: [1.96, 1.97] }\n"
                    "  off: { input: dst.in, kind: drop, window: [0, 1], enabled: false }\n"));
  EXPECT_EQ(r.metric("faults.never.applied"), 0);
  EXPECT_FALSE(r.has("faults.off.applied"));
  EXPECT_EQ(r.metric("dst.count"), 20);
}

TEST(FaultInjection, FastEdgeEventsAreSummarised) {
  // 2 kHz, every message dropped with probability 0.5: about 1000 a second,
  // reported as 100 events and one summary per second.
  const FaultRun r =
      run_text(counter_probe(2000, 2, "  f: { input: dst.in, kind: drop, rate: 0.5 }\n"));
  const double applied = r.metric("faults.f.applied");
  std::size_t drops = 0, suppressed = 0;
  std::regex re(R"(suppressed (\d+) events)");
  for (const auto& e : r.events) {
    std::smatch m;
    if (e.action == "drop") ++drops;
    if (std::regex_match(e.action, m, re)) suppressed += std::stoul(m[1]);
  }
  EXPECT_EQ(drops, 200u);
  EXPECT_EQ(static_cast<double>(drops + suppressed), applied);
  EXPECT_LE(r.events.size(), 202u);
}

// ------------------------------------------------------------ validation, layers

TEST(FaultInjection, ReportsEveryErrorOfSeveralFaultsAtOnce) {
  const fs::path file = fs::path(AMFLOW_TEST_PIPELINE_DIR) / "invalid-faults-several.yaml";
  const std::string err = test::config_error_of([&] { test::load_file(file); });
  for (
      const char* want : {
          R"(invalid-faults-several.yaml:12:11: error: faults.a.kind: unknown fault kind 'dorp'; did you mean 'drop'\?)",
          R"(invalid-faults-several.yaml:16:12: error: faults.b.input: fault 'b': no node named 'dts'; did you mean 'dst'\?)",
          R"(invalid-faults-several.yaml:22:15: error: faults.c.duration: duration \(s\) must be a positive number, got -0.1)",
          R"(invalid-faults-several.yaml:23:13: error: faults.c.window: the window is empty)",
          R"(invalid-faults-several.yaml:24:3: error: faults.d: fault 'd' needs a 'window)",
      })
    EXPECT_TRUE(std::regex_search(err, std::regex(want))) << want << "\n got:\n" << err;
}

TEST(FaultInjection, VariantsAndSetSwitchAndAddFaults) {
  const fs::path file = fs::path(AMFLOW_TEST_PIPELINE_DIR) / "valid-faults.yaml";
  {
    auto l = test::load_file(file);
    const FaultRun r = run(*l);
    EXPECT_FALSE(r.has("faults.crash.applied"));
    EXPECT_EQ(r.metric("faults.gap.applied"), 50);
  }
  {
    LoadOptions o;
    o.variant = "crashing";
    auto l = test::load_file(file, o);
    const FaultRun r = run(*l);
    EXPECT_EQ(r.metric("faults.crash.applied"), 10);  // 100 Hz relay in [2.0, 2.1)
    EXPECT_EQ(r.metric("engine.faults.relay"), 10);
  }
  {
    LoadOptions o;
    o.variant = "frozen";  // adds a whole fault as a mapping
    auto l = test::load_file(file, o);
    const FaultRun r = run(*l);
    EXPECT_EQ(r.metric("faults.frozen_imu.applied"), 100);
  }
  {
    LoadOptions o;
    o.sets = {"faults.gap.window=[0.5, 0.6]", "faults.crash.enabled=true",
              "faults.extra={input: dst.in, kind: drop, rate: 1, window: [2.5, 2.6]}"};
    auto l = test::load_file(file, o);
    const FaultRun r = run(*l);
    EXPECT_EQ(r.metric("faults.gap.applied"), 10);
    EXPECT_EQ(r.metric("faults.crash.applied"), 10);
    EXPECT_EQ(r.metric("faults.extra.applied"), 10);
  }
}

TEST(FaultInjection, CheckReportsTheFaultErrorsOfEveryVariant) {
  const fs::path file = fs::path(AMFLOW_TEST_PIPELINE_DIR) / "invalid-fault-variant.yaml";
  PrepareOptions po;
  po.plugin_dirs = test::plugin_dirs();
  po.check_variants = true;
  const std::string err = test::config_error_of([&] { prepare_pipeline(file, {}, po); });
  EXPECT_TRUE(std::regex_search(
      err,
      std::regex(
          R"(invalid-fault-variant.yaml:13:\d+: error: faults.x.window: with variant 'late': a window outside the run)")))
      << err;
}

TEST(FaultInjection, ResolvedPipelineReproducesTheFaults) {
  const fs::path file = fs::path(AMFLOW_TEST_PIPELINE_DIR) / "valid-faults.yaml";
  LoadOptions o;
  o.variant = "frozen";
  auto l = test::load_file(file, o);
  YNode doc = resolved_document(l->graph);
  doc.erase("variant");  // a record of which variant ran, not a pipeline key
  const std::string text = to_yaml(doc);
  EXPECT_NE(text.find("faults:"), std::string::npos) << text;
  const auto dir = test::temp_dir("resolved");
  // The resolved file runs to the same faults' effect as the original.
  auto again = test::load_file(test::write_file(dir / "pipeline.yaml", text));
  ASSERT_EQ(again->cfg.faults.size(), l->cfg.faults.size());
  for (std::size_t i = 0; i < l->cfg.faults.size(); ++i) {
    const auto &a = l->cfg.faults[i], &b = again->cfg.faults[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.enabled, b.enabled);
    EXPECT_EQ(a.start, b.start);
    EXPECT_EQ(a.end, b.end);
    EXPECT_EQ(a.rate, b.rate);
    EXPECT_EQ(a.restamp, b.restamp);
  }
  const FaultRun r1 = run(*l), r2 = run(*again);
  EXPECT_EQ(r1.result.metrics, r2.result.metrics);
}
