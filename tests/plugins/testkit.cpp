// Nodes for engine tests: deterministic sources, sinks that report what
// they saw as metrics, feedthrough and non-feedthrough relays, a node that
// publishes a non-finite command, and nodes that fail on purpose; and a
// command contributed to the CLI (`amflow testkit-echo`).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "amflow/command.hpp"
#include "amflow/sdk.hpp"

namespace amflow::testkit {

using msgs::Scalar;

class Counter final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes start, start+1, ... one per step.").output<Scalar>("out", "the count");
    s.param("start", 0, "first value");
  }
  void configure() override {
    out_ = output<Scalar>("out");
    n_ = param<int>("start");
  }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->value = n_++;
    out_.publish(std::move(m));
  }

 private:
  Output<Scalar> out_;
  std::int64_t n_ = 0;
};

class Noise final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes N(0, 1) samples from the node's seeded stream.")
        .output<Scalar>("out", "sample");
  }
  void configure() override { out_ = output<Scalar>("out"); }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->value = rng().normal();
    out_.publish(std::move(m));
  }

 private:
  Output<Scalar> out_;
};

/// Reports <name>.count, <name>.last, <name>.last_stamp, <name>.sum and the
/// delay between a message's stamp and the time it was seen.
class Sink final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Consumes scalars and reports what it saw.").input<Scalar>("in", "anything");
  }
  void configure() override { in_ = input<Scalar>("in"); }
  void step(Time now) override {
    if (!in_.updated()) return;
    const auto m = in_.latest();
    ++count_;
    last_ = m->value;
    sum_ += m->value;
    last_stamp_ = m->stamp.seconds();
    const double d = (now - m->stamp).seconds();
    min_delay_ = std::min(min_delay_, d);
    max_delay_ = std::max(max_delay_, d);
  }
  void stop() override {
    set_metric(name() + ".count", static_cast<double>(count_));
    set_metric(name() + ".last", last_);
    set_metric(name() + ".sum", sum_);
    set_metric(name() + ".last_stamp", last_stamp_);
    set_metric(name() + ".min_delay", count_ ? min_delay_ : NAN);
    set_metric(name() + ".max_delay", count_ ? max_delay_ : NAN);
  }

 private:
  Input<Scalar> in_;
  std::uint64_t count_ = 0;
  double last_ = NAN, sum_ = 0, last_stamp_ = NAN;
  double min_delay_ = INFINITY, max_delay_ = -INFINITY;
};

class QueueSink final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Pops every queued message each step.")
        .input<Scalar>("in", "anything", InputOptions{.queue = 4});
  }
  void configure() override { in_ = input<Scalar>("in"); }
  void step(Time) override {
    while (auto m = in_.pop()) {
      ++popped_;
      if (m->value <= last_) ++out_of_order_;
      last_ = m->value;
    }
  }
  void stop() override {
    set_metric(name() + ".popped", static_cast<double>(popped_));
    set_metric(name() + ".dropped", static_cast<double>(in_.dropped()));
    set_metric(name() + ".out_of_order", static_cast<double>(out_of_order_));
  }

 private:
  Input<Scalar> in_;
  std::uint64_t popped_ = 0, out_of_order_ = 0;
  double last_ = -INFINITY;
};

class OptionalSink final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Has an optional input.")
        .input<Scalar>("in", "anything", InputOptions{.required = false});
  }
  void configure() override { in_ = input<Scalar>("in"); }
  void step(Time) override {}

 private:
  Input<Scalar> in_;
};

/// out = in, in the same step (direct feedthrough).
class Relay final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Forwards its input in the same step.")
        .input<Scalar>("in", "value")
        .output<Scalar>("out", "same value");
  }
  void configure() override {
    in_ = input<Scalar>("in");
    out_ = output<Scalar>("out");
  }
  void step(Time) override {
    if (auto m = in_.latest()) out_.publish(m);
  }

 private:
  Input<Scalar> in_;
  Output<Scalar> out_;
};

/// out = the input seen at the previous step (no feedthrough: breaks loops).
class Delay final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes the value its input had at the previous step.")
        .input<Scalar>("in", "value", InputOptions{.required = false, .feedthrough = false})
        .output<Scalar>("out", "previous value");
  }
  void configure() override {
    in_ = input<Scalar>("in");
    out_ = output<Scalar>("out");
  }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->value = prev_;
    out_.publish(std::move(m));
    if (auto x = in_.latest()) prev_ = x->value + 1.0;
  }

 private:
  Input<Scalar> in_;
  Output<Scalar> out_;
  double prev_ = 0;
};

class ImuSource final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes a constant IMU sample.").output<msgs::Imu>("imu", "sample");
  }
  void configure() override { out_ = output<msgs::Imu>("imu"); }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->linear_acceleration = {0, 0, 9.81};
    out_.publish(std::move(m));
  }

 private:
  Output<msgs::Imu> out_;
};

class StateSink final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Needs a base state.").input<msgs::BaseState>("state", "state");
  }
  void configure() override { in_ = input<msgs::BaseState>("state"); }
  void step(Time) override {}

 private:
  Input<msgs::BaseState> in_;
};

/// Publishes a command every step; the one at step `nan_at_step` has NaN force.
class NanCommand final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes whole-body commands, one of them non-finite.")
        .output<msgs::WholeBodyCommand>("command", "command");
    s.param("nan_at_step", 5, "index of the step whose command is NaN").min(0);
  }
  void configure() override {
    out_ = output<msgs::WholeBodyCommand>("command");
    bad_ = param<int>("nan_at_step");
  }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->f = {1.0, 0.0, 0.0};
    m->q_ref.assign(4, 0.1);
    if (k_++ == bad_) m->f.y() = std::numeric_limits<double>::quiet_NaN();
    out_.publish(std::move(m));
  }

 private:
  Output<msgs::WholeBodyCommand> out_;
  std::int64_t bad_ = 5, k_ = 0;
};

class CommandSink final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Counts commands and non-finite values among them.")
        .input<msgs::WholeBodyCommand>("command", "command");
  }
  void configure() override { in_ = input<msgs::WholeBodyCommand>("command"); }
  void step(Time) override {
    if (!in_.updated()) return;
    const auto m = in_.latest();
    ++count_;
    if (!m->f.allFinite() || !m->tau.allFinite()) ++nonfinite_;
  }
  void stop() override {
    set_metric(name() + ".count", static_cast<double>(count_));
    set_metric(name() + ".nonfinite", static_cast<double>(nonfinite_));
  }

 private:
  Input<msgs::WholeBodyCommand> in_;
  std::uint64_t count_ = 0, nonfinite_ = 0;
};

/// Publishes a count; throws at step `throw_at_step` (and after, if `keep_throwing`).
class Thrower final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Throws from step() on purpose.")
        .output<Scalar>("out", "count (not published by failing steps)");
    s.param("throw_at_step", 3, "first failing step").min(0);
    s.param("keep_throwing", false, "fail every step from then on");
  }
  void configure() override {
    out_ = output<Scalar>("out");
    at_ = param<int>("throw_at_step");
    keep_ = param<bool>("keep_throwing");
  }
  void step(Time now) override {
    const std::int64_t k = k_++;
    auto m = out_.loan();
    m->stamp = now;
    m->value = static_cast<double>(k);
    out_.publish(std::move(m));  // held by the engine: discarded if we throw
    if (k == at_ || (keep_ && k > at_))
      throw std::runtime_error("deliberate failure at step " + std::to_string(k));
  }

 private:
  Output<Scalar> out_;
  std::int64_t at_ = 3, k_ = 0;
  bool keep_ = false;
};

/// Spins for `busy_seconds` of wall time each step.
class Busy final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Burns wall time in step().").output<Scalar>("out", "count");
    s.param("busy_seconds", 0.01, "wall time per step").unit("s").min(0.0);
  }
  void configure() override {
    out_ = output<Scalar>("out");
    busy_ = param<double>("busy_seconds");
  }
  void step(Time now) override {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(busy_);
    while (std::chrono::steady_clock::now() < until) {
    }
    auto m = out_.loan();
    m->stamp = now;
    m->value = static_cast<double>(k_++);
    out_.publish(std::move(m));
  }

 private:
  Output<Scalar> out_;
  double busy_ = 0.01;
  std::int64_t k_ = 0;
};

/// Measures how the wall clock follows sim time at its own steps: the lag
/// (wall - wall at the first step) - (t - t at the first step), averaged over
/// the first and the last fifth of its steps, and the largest wall gap
/// between two of its steps (a stall of the loop that runs it).
class ClockProbe final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Metrics <name>.lag_first, .lag_last, .max_lag, .max_gap (s), .steps.");
    s.param("expected_steps", 100, "steps the run will have (for the fifths)").min(5);
  }
  void configure() override {
    expected_ = param<int>("expected_steps");
    lags_.reserve(static_cast<std::size_t>(expected_));
  }
  void step(Time now) override {
    const auto w = std::chrono::steady_clock::now();
    if (lags_.empty()) {
      w0_ = w;
      t0_ = now;
    } else {
      max_gap_ = std::max(max_gap_, std::chrono::duration<double>(w - last_).count());
    }
    last_ = w;
    lags_.push_back(std::chrono::duration<double>(w - w0_).count() - (now - t0_).seconds());
  }
  void stop() override {
    const std::size_t n = lags_.size(), fifth = std::max<std::size_t>(1, n / 5);
    double first = 0, last = 0, mx = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i < fifth) first += lags_[i];
      if (i >= n - fifth) last += lags_[i];
      mx = std::max(mx, lags_[i]);
    }
    set_metric(name() + ".lag_first", n ? first / static_cast<double>(fifth) : 0.0);
    set_metric(name() + ".lag_last", n ? last / static_cast<double>(fifth) : 0.0);
    set_metric(name() + ".max_lag", mx);
    set_metric(name() + ".max_gap", max_gap_);
    set_metric(name() + ".steps", static_cast<double>(n));
  }

 private:
  int expected_ = 100;
  std::vector<double> lags_;
  std::chrono::steady_clock::time_point w0_, last_;
  Time t0_;
  double max_gap_ = 0.0;
};

class ConfigFail final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Rejects its configuration when asked to.").default_rate(10);
    s.param("fail", false, "throw a ConfigError from configure()");
  }
  void configure() override {
    if (param<bool>("fail")) throw ConfigError("fail", "this node was told to fail (fail: true)");
  }
  void step(Time) override {}
};

/// Reports where Context::resolve_path finds its `file` parameter, as its
/// configure error (for the path resolution tests); with `fail: false` it
/// only names a file (for the provenance tests).
class PathProbe final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Fails configure() with the resolved path of `file`.").default_rate(1);
    s.param("file", "", "a relative path");
    s.param("fail", true, "fail configure() with the resolved path (false: do nothing)");
  }
  void configure() override {
    if (param<bool>("fail"))
      throw ConfigError("file", "resolved to '" + context().resolve_path("file") + "'");
  }
  void step(Time) override {}
};

/// The command `amflow testkit-echo ARGS...`: prints its argv; exits with 3
/// if one argument is "--fail", and throws if one is "--throw".
int echo_command(int argc, char** argv) {
  std::printf("testkit-echo: argc=%d argv0='%s'", argc, argv[0]);
  int status = 0;
  for (int i = 1; i < argc; ++i) {
    std::printf(" [%s]", argv[i]);
    if (std::strcmp(argv[i], "--fail") == 0) status = 3;
    if (std::strcmp(argv[i], "--throw") == 0) throw std::runtime_error("told to throw");
  }
  std::printf("\n");
  return status;
}

}  // namespace amflow::testkit

AMFLOW_PLUGIN_COMMANDS(amflow::command("testkit-echo", "Print the arguments (a test command)",
                                       &amflow::testkit::echo_command));

AMFLOW_PLUGIN(testkit, "1.0.0", amflow::node_type<amflow::testkit::Counter>("counter"),
              amflow::node_type<amflow::testkit::Noise>("noise"),
              amflow::node_type<amflow::testkit::Sink>("sink"),
              amflow::node_type<amflow::testkit::QueueSink>("queue_sink"),
              amflow::node_type<amflow::testkit::OptionalSink>("optional_sink"),
              amflow::node_type<amflow::testkit::Relay>("relay"),
              amflow::node_type<amflow::testkit::Delay>("delay"),
              amflow::node_type<amflow::testkit::ImuSource>("imu_source"),
              amflow::node_type<amflow::testkit::StateSink>("state_sink"),
              amflow::node_type<amflow::testkit::NanCommand>("nan_command"),
              amflow::node_type<amflow::testkit::CommandSink>("command_sink"),
              amflow::node_type<amflow::testkit::Thrower>("thrower"),
              amflow::node_type<amflow::testkit::Busy>("busy"),
              amflow::node_type<amflow::testkit::ConfigFail>("config_fail"),
              amflow::node_type<amflow::testkit::ClockProbe>("clock_probe"),
              amflow::node_type<amflow::testkit::PathProbe>("path_probe"));
