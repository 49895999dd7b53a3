// Small general-purpose nodes: signal sources, a PID controller, a 1-D mass
// plant and tracking metrics. They make the engine usable on its own, serve
// as the example pipeline until the simulator exists, and as trivial nodes
// for the engine benchmarks.
#include <algorithm>
#include <cmath>
#include <limits>

#include "amflow/sdk.hpp"

namespace amflow::basic {

using msgs::Scalar;

/// A waveform at its rate, with optional seeded Gaussian noise.
class SignalGenerator final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Publishes a waveform: offset + amplitude * shape(2 pi frequency t), plus seeded Gaussian "
         "noise.")
        .default_rate(100.0)
        .output<Scalar>("signal", "the waveform value");
    s.param("waveform", "sine", "shape of the signal")
        .choices({"sine", "square", "step", "constant"});
    s.param("amplitude", 1.0, "peak amplitude");
    s.param("frequency", 0.5, "frequency (sine, square)").unit("Hz").min(0.0);
    s.param("offset", 0.0, "constant added to the waveform");
    s.param("step_time", 1.0, "time of the step (step)").unit("s").min(0.0);
    s.param("noise_std", 0.0, "standard deviation of additive white noise").min(0.0);
  }
  void configure() override {
    out_ = output<Scalar>("signal");
    const std::string w = param<std::string>("waveform");
    shape_ = w == "sine" ? 0 : w == "square" ? 1 : w == "step" ? 2 : 3;
    amplitude_ = param<double>("amplitude");
    frequency_ = param<double>("frequency");
    offset_ = param<double>("offset");
    step_time_ = param<double>("step_time");
    noise_ = param<double>("noise_std");
  }
  void step(Time now) override {
    const double t = now.seconds();
    const double phase = 2.0 * M_PI * frequency_ * t;
    double v = 0.0;
    switch (shape_) {
      case 0:
        v = std::sin(phase);
        break;
      case 1:
        v = std::sin(phase) >= 0 ? 1.0 : -1.0;
        break;
      case 2:
        v = t >= step_time_ ? 1.0 : 0.0;
        break;
      default:
        v = 1.0;
        break;
    }
    auto m = out_.loan();
    m->stamp = now;
    m->value = offset_ + amplitude_ * v + (noise_ > 0 ? rng().normal(0.0, noise_) : 0.0);
    out_.publish(std::move(m));
  }

 private:
  Output<Scalar> out_;
  int shape_ = 0;
  double amplitude_ = 1, frequency_ = 0.5, offset_ = 0, step_time_ = 1, noise_ = 0;
};

/// A PID controller on a scalar error, with output saturation and
/// conditional-integration anti-windup.
class Pid final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "PID controller: command = kp e + ki int(e) + kd de/dt with e = reference - measurement; "
         "saturated to +-output_limit, integration paused while saturated.")
        .default_rate(200.0)
        .input<Scalar>("reference", "desired value")
        .input<Scalar>("measurement", "measured value")
        .output<Scalar>("command", "control command");
    s.param("kp", 1.0, "proportional gain").min(0.0);
    s.param("ki", 0.0, "integral gain").min(0.0);
    s.param("kd", 0.0, "derivative gain").min(0.0);
    s.param("output_limit", 1e9, "saturation of the command").min(0.0);
  }
  void configure() override {
    ref_ = input<Scalar>("reference");
    meas_ = input<Scalar>("measurement");
    out_ = output<Scalar>("command");
    kp_ = param<double>("kp");
    ki_ = param<double>("ki");
    kd_ = param<double>("kd");
    limit_ = param<double>("output_limit");
  }
  void step(Time now) override {
    const auto r = ref_.latest();
    const auto y = meas_.latest();
    if (!r || !y) return;  // nothing to control yet
    const double e = r->value - y->value;
    const double dt = has_prev_ ? (now - prev_t_).seconds() : 0.0;
    const double de = dt > 0 ? (e - prev_e_) / dt : 0.0;
    double u = kp_ * e + ki_ * integral_ + kd_ * de;
    const double sat = std::clamp(u, -limit_, limit_);
    if (sat == u) integral_ += e * dt;  // anti-windup: integrate only when not saturated
    prev_e_ = e;
    prev_t_ = now;
    has_prev_ = true;
    auto m = out_.loan();
    m->stamp = now;
    m->value = sat;
    out_.publish(std::move(m));
  }

 private:
  Input<Scalar> ref_, meas_;
  Output<Scalar> out_;
  double kp_ = 1, ki_ = 0, kd_ = 0, limit_ = 1e9;
  double integral_ = 0, prev_e_ = 0;
  Time prev_t_;
  bool has_prev_ = false;
};

/// m x'' = F - c x', integrated exactly for a force held constant over each
/// step (zero-order hold), so the result does not depend on the rate.
class MassPlant final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "A 1-D mass with viscous damping, m x'' = F - c x', integrated exactly under a zero-order "
         "hold.")
        .default_rate(1000.0)
        .input<Scalar>("force", "applied force, N",
                       InputOptions{.required = false, .feedthrough = false})
        .output<Scalar>("position", "x, m", {.unit = "m"})
        .output<Scalar>("velocity", "x', m/s", {.unit = "m/s"});
    s.param("mass", 1.0, "mass").unit("kg").min(1e-6);
    s.param("damping", 0.0, "viscous damping c").unit("N s/m").min(0.0);
    s.param("x0", 0.0, "initial position").unit("m");
    s.param("v0", 0.0, "initial velocity").unit("m/s");
  }
  void configure() override {
    force_ = input<Scalar>("force");
    pos_ = output<Scalar>("position");
    vel_ = output<Scalar>("velocity");
    m_ = param<double>("mass");
    c_ = param<double>("damping");
    x_ = param<double>("x0");
    v_ = param<double>("v0");
  }
  void step(Time now) override {
    if (started_) {
      const double h = (now - last_).seconds();
      const auto f = force_.latest();
      const double F = f ? f->value : 0.0;
      if (c_ > 0) {
        // v(h) = v_inf + (v - v_inf) e^{-a h}, a = c/m, v_inf = F/c.
        const double a = c_ / m_, vinf = F / c_, e = std::exp(-a * h);
        x_ += vinf * h + (v_ - vinf) * (1.0 - e) / a;
        v_ = vinf + (v_ - vinf) * e;
      } else {
        x_ += v_ * h + 0.5 * F / m_ * h * h;
        v_ += F / m_ * h;
      }
    }
    started_ = true;
    last_ = now;
    auto p = pos_.loan();
    p->stamp = now;
    p->value = x_;
    pos_.publish(std::move(p));
    auto v = vel_.loan();
    v->stamp = now;
    v->value = v_;
    vel_.publish(std::move(v));
  }

 private:
  Input<Scalar> force_;
  Output<Scalar> pos_, vel_;
  double m_ = 1, c_ = 0, x_ = 0, v_ = 0;
  Time last_;
  bool started_ = false;
};

/// RMS and maximum of reference - measured, sampled at its rate.
class TrackingMetrics final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Tracking error statistics written to metrics.json: <prefix>rms_error, "
         "<prefix>max_abs_error, "
         "<prefix>samples. Samples once both inputs have data and t >= start_time.")
        .default_rate(100.0)
        .input<Scalar>("reference", "desired value")
        .input<Scalar>("measured", "actual value");
    s.param("prefix", "", "prefix of the metric names");
    s.param("start_time", 0.0, "ignore samples before this time").unit("s").min(0.0);
  }
  void configure() override {
    ref_ = input<Scalar>("reference");
    meas_ = input<Scalar>("measured");
    prefix_ = param<std::string>("prefix");
    start_ = Time::from_seconds(param<double>("start_time"));
  }
  void step(Time now) override {
    const auto r = ref_.latest();
    const auto y = meas_.latest();
    if (!r || !y || now < start_) return;
    const double e = r->value - y->value;
    sum_sq_ += e * e;
    max_abs_ = std::max(max_abs_, std::abs(e));
    ++n_;
  }
  void stop() override {
    set_metric(prefix_ + "rms_error", n_ ? std::sqrt(sum_sq_ / static_cast<double>(n_))
                                         : std::numeric_limits<double>::quiet_NaN());
    set_metric(prefix_ + "max_abs_error", n_ ? max_abs_ : std::numeric_limits<double>::quiet_NaN());
    set_metric(prefix_ + "samples", static_cast<double>(n_));
  }

 private:
  Input<Scalar> ref_, meas_;
  std::string prefix_;
  Time start_;
  double sum_sq_ = 0, max_abs_ = 0;
  std::uint64_t n_ = 0;
};

/// out = k * in.
class Gain final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Multiplies its input by a constant: out = k * in (nothing published before the first "
         "input).")
        .input<Scalar>("in", "input value")
        .output<Scalar>("out", "k * in");
    s.param("k", 1.0, "gain");
  }
  void configure() override {
    in_ = input<Scalar>("in");
    out_ = output<Scalar>("out");
    k_ = param<double>("k");
  }
  void step(Time now) override {
    const auto x = in_.latest();
    if (!x) return;
    auto m = out_.loan();
    m->stamp = now;
    m->value = k_ * x->value;
    out_.publish(std::move(m));
  }

 private:
  Input<Scalar> in_;
  Output<Scalar> out_;
  double k_ = 1;
};

}  // namespace amflow::basic

AMFLOW_PLUGIN(basic, "0.1.0", amflow::node_type<amflow::basic::SignalGenerator>("signal_generator"),
              amflow::node_type<amflow::basic::Pid>("pid"),
              amflow::node_type<amflow::basic::MassPlant>("mass_plant"),
              amflow::node_type<amflow::basic::TrackingMetrics>("tracking_metrics"),
              amflow::node_type<amflow::basic::Gain>("gain"));
