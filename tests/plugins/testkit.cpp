// Nodes for engine tests: deterministic sources, sinks that report what
// they saw as metrics, feedthrough and non-feedthrough relays, a node that
// publishes a non-finite command, and nodes that fail on purpose; and a
// command contributed to the CLI (`amflow testkit-echo`) and a sink (`--count-taps`).
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "amflow/command.hpp"
#include "amflow/sdk.hpp"
#include "amflow/sink.hpp"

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

/// Writes one line naming itself to the file its `file` parameter names,
/// when the run stops (the `${run_dir}` tests: a node's output in the run
/// folder).
class FileWriter final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Writes a line to `file` at stop().").default_rate(1);
    s.required_param<std::string>("file", "the file written (relative: to the pipeline's folder)");
  }
  void configure() override { path_ = context().resolve_path("file"); }
  void step(Time) override {}
  void stop() override {
    std::ofstream(path_) << "written by " << name() << "\n";
    set_metric(name() + ".written", 1.0);
  }

 private:
  std::string path_;
};

/// Records every message it sees (up to `max_samples`) as metrics:
/// <name>.t[i] (sim time it was seen), <name>.stamp[i], <name>.value[i]; and
/// <name>.count and <name>.nonfinite. Triggered by its input, it sees each
/// message when it arrives (the fault tests' probe).
class Probe final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Records arrival time, stamp and value of each message.").input<Scalar>("in", "any");
    s.param("max_samples", 5000, "messages recorded one by one").min(0);
  }
  void configure() override {
    in_ = input<Scalar>("in");
    max_ = param<int>("max_samples");
  }
  void step(Time now) override {
    if (!in_.updated()) return;
    const auto m = in_.latest();
    if (count_ < max_) {
      const std::string i = "[" + std::to_string(count_) + "]";
      set_metric(name() + ".t" + i, now.seconds());
      set_metric(name() + ".stamp" + i, m->stamp.seconds());
      set_metric(name() + ".value" + i, m->value);
    }
    ++count_;
    if (!std::isfinite(m->value)) ++nonfinite_;
  }
  void stop() override {
    set_metric(name() + ".count", static_cast<double>(count_));
    set_metric(name() + ".nonfinite", static_cast<double>(nonfinite_));
  }

 private:
  Input<Scalar> in_;
  std::int64_t count_ = 0, max_ = 5000, nonfinite_ = 0;
};

/// Compares each IMU sample with imu_source's constant one: <name>.count,
/// .deviant (samples with a component off), .deviant_components, .max_dev
/// and .min_dev (of the components off), .nonfinite (samples), and the
/// standard deviation of every component about the clean value, .std.
class ImuProbe final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Measures how IMU samples differ from imu_source's.").input<msgs::Imu>("imu", "samples");
  }
  void configure() override { in_ = input<msgs::Imu>("imu"); }
  void step(Time) override {
    if (!in_.updated()) return;
    const auto m = in_.latest();
    ++count_;
    const double clean[6] = {0, 0, 0, 0, 0, 9.81};
    const double got[6] = {m->angular_velocity.x(),    m->angular_velocity.y(),
                           m->angular_velocity.z(),    m->linear_acceleration.x(),
                           m->linear_acceleration.y(), m->linear_acceleration.z()};
    bool off = false, bad = false;
    for (int k = 0; k < 6; ++k) {
      if (!std::isfinite(got[k])) {
        bad = true;
        continue;
      }
      const double d = got[k] - clean[k];
      sum_sq_ += d * d;
      ++n_;
      if (std::abs(d) > 1e-12) {
        off = true;
        ++deviant_components_;
        max_dev_ = std::max(max_dev_, std::abs(d));
        min_dev_ = std::min(min_dev_, std::abs(d));
      }
    }
    deviant_ += off;
    nonfinite_ += bad;
  }
  void stop() override {
    set_metric(name() + ".count", static_cast<double>(count_));
    set_metric(name() + ".deviant", static_cast<double>(deviant_));
    set_metric(name() + ".deviant_components", static_cast<double>(deviant_components_));
    set_metric(name() + ".max_dev", max_dev_);
    set_metric(name() + ".min_dev", deviant_components_ ? min_dev_ : 0.0);
    set_metric(name() + ".nonfinite", static_cast<double>(nonfinite_));
    set_metric(name() + ".std", n_ ? std::sqrt(sum_sq_ / static_cast<double>(n_)) : 0.0);
  }

 private:
  Input<msgs::Imu> in_;
  std::uint64_t count_ = 0, deviant_ = 0, deviant_components_ = 0, nonfinite_ = 0, n_ = 0;
  double sum_sq_ = 0, max_dev_ = 0, min_dev_ = INFINITY;
};

/// A scan of `points` points, all at range `range`, spread over a sphere.
class CloudSource final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes a point cloud at a constant range.").output<msgs::PointCloud>("cloud", "scan");
    s.param("points", 1000, "points per scan").min(0);
    s.param("range", 10.0, "range of every point").unit("m").min(0.1);
  }
  void configure() override {
    out_ = output<msgs::PointCloud>("cloud");
    n_ = param<int>("points");
    r_ = param<double>("range");
  }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->points.resize(static_cast<std::size_t>(n_));
    for (std::int64_t i = 0; i < n_; ++i) {
      // A Fibonacci sphere: distinct directions, exact range r.
      const double z = 1.0 - 2.0 * (static_cast<double>(i) + 0.5) / static_cast<double>(n_);
      const double rho = std::sqrt(1.0 - z * z), phi = 2.399963229728653 * static_cast<double>(i);
      auto& p = m->points[static_cast<std::size_t>(i)];
      p.x = static_cast<float>(r_ * rho * std::cos(phi));
      p.y = static_cast<float>(r_ * rho * std::sin(phi));
      p.z = static_cast<float>(r_ * z);
    }
    out_.publish(std::move(m));
  }

 private:
  Output<msgs::PointCloud> out_;
  std::int64_t n_ = 1000;
  double r_ = 10.0;
};

/// <name>.count, .points[i] (points of scan i, up to 1000 scans),
/// .total_points, .nonfinite (points), .range_std (about `range`, finite
/// points), .max_range_dev.
class CloudProbe final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Measures point clouds.").input<msgs::PointCloud>("cloud", "scans");
    s.param("range", 10.0, "the clean range").unit("m");
  }
  void configure() override {
    in_ = input<msgs::PointCloud>("cloud");
    r_ = param<double>("range");
  }
  void step(Time) override {
    if (!in_.updated()) return;
    const auto m = in_.latest();
    if (count_ < 1000)
      set_metric(name() + ".points[" + std::to_string(count_) + "]",
                 static_cast<double>(m->points.size()));
    ++count_;
    for (const auto& p : m->points) {
      ++total_;
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        ++nonfinite_;
        continue;
      }
      const double d = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z) - r_;
      sum_sq_ += d * d;
      ++n_;
      max_dev_ = std::max(max_dev_, std::abs(d));
    }
  }
  void stop() override {
    set_metric(name() + ".count", static_cast<double>(count_));
    set_metric(name() + ".total_points", static_cast<double>(total_));
    set_metric(name() + ".nonfinite", static_cast<double>(nonfinite_));
    set_metric(name() + ".range_std", n_ ? std::sqrt(sum_sq_ / static_cast<double>(n_)) : 0.0);
    set_metric(name() + ".max_range_dev", max_dev_);
  }

 private:
  Input<msgs::PointCloud> in_;
  double r_ = 10.0, sum_sq_ = 0, max_dev_ = 0;
  std::uint64_t count_ = 0, total_ = 0, nonfinite_ = 0, n_ = 0;
};

/// A `width` x `height` RGB image, every byte `value`.
class ImageSource final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes a uniform image.").output<msgs::Image>("image", "frame");
    s.param("width", 16, "pixels").min(1);
    s.param("height", 12, "pixels").min(1);
    s.param("value", 128, "every byte").min(0).max(255);
  }
  void configure() override {
    out_ = output<msgs::Image>("image");
    w_ = param<int>("width");
    h_ = param<int>("height");
    v_ = param<int>("value");
  }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->width = static_cast<int>(w_);
    m->height = static_cast<int>(h_);
    m->channels = 3;
    m->data.assign(static_cast<std::size_t>(w_ * h_ * 3), static_cast<std::uint8_t>(v_));
    out_.publish(std::move(m));
  }

 private:
  Output<msgs::Image> out_;
  std::int64_t w_ = 16, h_ = 12, v_ = 128;
};

/// <name>.count, .black (frames all zero), .pixel_std (of every byte about
/// `value`).
class ImageProbe final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Measures images.").input<msgs::Image>("image", "frames");
    s.param("value", 128, "the clean byte value");
  }
  void configure() override {
    in_ = input<msgs::Image>("image");
    v_ = static_cast<double>(param<int>("value"));
  }
  void step(Time) override {
    if (!in_.updated()) return;
    const auto m = in_.latest();
    ++count_;
    bool zero = !m->data.empty();
    for (const auto b : m->data) {
      zero = zero && b == 0;
      const double d = static_cast<double>(b) - v_;
      sum_sq_ += d * d;
      ++n_;
    }
    black_ += zero;
  }
  void stop() override {
    set_metric(name() + ".count", static_cast<double>(count_));
    set_metric(name() + ".black", static_cast<double>(black_));
    set_metric(name() + ".pixel_std", n_ ? std::sqrt(sum_sq_ / static_cast<double>(n_)) : 0.0);
  }

 private:
  Input<msgs::Image> in_;
  double v_ = 128, sum_sq_ = 0;
  std::uint64_t count_ = 0, black_ = 0, n_ = 0;
};

/// A constant pose: position (1, 2, 3), identity orientation.
class PoseSource final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Publishes a constant pose.").output<msgs::Pose>("pose", "pose");
  }
  void configure() override { out_ = output<msgs::Pose>("pose"); }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    m->position = {1, 2, 3};
    m->orientation = Eigen::Quaterniond::Identity();
    out_.publish(std::move(m));
  }

 private:
  Output<msgs::Pose> out_;
};

/// <name>.count, .max_norm_error (of the orientation quaternion),
/// .rotated (poses whose orientation is not the identity), .position_std
/// (about pose_source's position).
class PoseProbe final : public Node {
 public:
  static void describe(NodeSpec& s) { s.doc("Measures poses.").input<msgs::Pose>("pose", "poses"); }
  void configure() override { in_ = input<msgs::Pose>("pose"); }
  void step(Time) override {
    if (!in_.updated()) return;
    const auto m = in_.latest();
    ++count_;
    max_norm_error_ = std::max(max_norm_error_, std::abs(m->orientation.norm() - 1.0));
    rotated_ += m->orientation.angularDistance(Eigen::Quaterniond::Identity()) > 1e-12;
    sum_sq_ += (m->position - Eigen::Vector3d(1, 2, 3)).squaredNorm();
  }
  void stop() override {
    set_metric(name() + ".count", static_cast<double>(count_));
    set_metric(name() + ".max_norm_error", max_norm_error_);
    set_metric(name() + ".rotated", static_cast<double>(rotated_));
    set_metric(name() + ".position_std",
               count_ ? std::sqrt(sum_sq_ / (3.0 * static_cast<double>(count_))) : 0.0);
  }

 private:
  Input<msgs::Pose> in_;
  std::uint64_t count_ = 0, rotated_ = 0;
  double max_norm_error_ = 0, sum_sq_ = 0;
};

/// A message type of this plugin's own (not amflow.msgs.*): the value
/// faults refuse it.
struct Blob {
  static constexpr std::string_view kTypeName = "testkit.Blob";
  Time stamp;
  double value = 0.0;
  template <class L>
  static void layout(L& l) {
    l("stamp", &Blob::stamp);
    l("value", &Blob::value);
  }
  template <class V>
  void visit(V& v) const {
    v("value", value);
  }
};

class BlobSource final : public Node {
 public:
  static void describe(NodeSpec& s) { s.doc("Publishes blobs.").output<Blob>("out", "blob"); }
  void configure() override { out_ = output<Blob>("out"); }
  void step(Time now) override {
    auto m = out_.loan();
    m->stamp = now;
    out_.publish(std::move(m));
  }

 private:
  Output<Blob> out_;
};

class BlobSink final : public Node {
 public:
  static void describe(NodeSpec& s) { s.doc("Takes blobs.").input<Blob>("in", "blob"); }
  void configure() override { in_ = input<Blob>("in"); }
  void step(Time) override {}

 private:
  Input<Blob> in_;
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

/// A sink (`amflow run --count-taps`) that counts the messages of the
/// outputs it taps: those of `outputs`, or the recorded ones (the sink and
/// plugin index tests').
class CountTaps final : public amflow::Sink {
 public:
  static void describe(SinkSpec& s) {
    s.doc("Count the messages of some outputs (a test sink)");
    s.option("outputs", "", "NODE.OUTPUT,... to count (default: the record: ones)");
    s.option("report", "line", "what finish() reports", {"line", "none"});
  }
  void open(SinkContext& ctx) override {
    report_ = std::get<std::string>(ctx.option("report"));
    const std::string list = "," + std::get<std::string>(ctx.option("outputs")) + ",";
    for (std::size_t i = 0; i < ctx.outputs().size(); ++i) {
      const SinkOutput& o = ctx.outputs()[i];
      if (list == ",," ? o.recorded : list.find("," + o.topic() + ",") != std::string::npos)
        ctx.tap(i);
    }
  }
  void on_message(std::size_t, std::shared_ptr<const void>) override { ++count_; }
  SinkReport finish(Time) override {
    if (report_ != "line") return {};
    return {"count-taps: " + std::to_string(count_.load()) + " messages", {}};
  }

 private:
  std::string report_;
  std::atomic<std::uint64_t> count_{0};
};

}  // namespace amflow::testkit

AMFLOW_PLUGIN_SINKS(amflow::sink<amflow::testkit::CountTaps>("count-taps"));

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
              amflow::node_type<amflow::testkit::PathProbe>("path_probe"),
              amflow::node_type<amflow::testkit::FileWriter>("file_writer"),
              amflow::node_type<amflow::testkit::Probe>("probe"),
              amflow::node_type<amflow::testkit::ImuProbe>("imu_probe"),
              amflow::node_type<amflow::testkit::CloudSource>("cloud_source"),
              amflow::node_type<amflow::testkit::CloudProbe>("cloud_probe"),
              amflow::node_type<amflow::testkit::ImageSource>("image_source"),
              amflow::node_type<amflow::testkit::ImageProbe>("image_probe"),
              amflow::node_type<amflow::testkit::PoseSource>("pose_source"),
              amflow::node_type<amflow::testkit::PoseProbe>("pose_probe"),
              amflow::node_type<amflow::testkit::BlobSource>("blob_source"),
              amflow::node_type<amflow::testkit::BlobSink>("blob_sink"));
