// Value faults on the standard messages. The floating fields a fault
// changes are the ones the message's fields() mark as recorded (what a
// recorder records: vectors, scalars, quaternions; not flags or counts),
// visited on a private copy; a point cloud's points and an image's pixels,
// which are not recorded, have kinds of their own.
#include "amflow/framework/fault_values.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "amflow/msgs/all.hpp"

namespace amflow::detail {

namespace {

/// Receives the mutable floating components of a copied message.
class MutSink {
 public:
  virtual ~MutSink() = default;
  /// `n` doubles at `x`, components of field `name`.
  virtual void field(std::string_view name, double* x, std::size_t n) = 0;
};

/// Adapts a message's visit_fields() (it hands out const references) to a
/// MutSink. The message is our own non-const copy, so writing through the
/// references is well-defined.
struct MutVisitor {
  MutSink& sink;
  void operator()(std::string_view n, const double& x, const FieldMeta&) {
    sink.field(n, const_cast<double*>(&x), 1);
  }
  void operator()(std::string_view n, const Eigen::Vector3d& x, const FieldMeta&) {
    sink.field(n, const_cast<double*>(x.data()), 3);
  }
  void operator()(std::string_view n, const Eigen::VectorXd& x, const FieldMeta&) {
    sink.field(n, const_cast<double*>(x.data()), static_cast<std::size_t>(x.size()));
  }
  void operator()(std::string_view n, const std::vector<double>& x, const FieldMeta&) {
    sink.field(n, const_cast<double*>(x.data()), x.size());
  }
  void operator()(std::string_view n, const Eigen::Quaterniond& q, const FieldMeta&) {
    auto& m = const_cast<Eigen::Quaterniond&>(q);
    sink.field(n, m.coeffs().data(), 4);  // x, y, z, w (Eigen's storage order)
    // A noisy orientation is still a rotation; a non-finite one stays broken.
    if (m.coeffs().allFinite() && m.norm() > 0) m.normalize();
  }
  // Integers, flags, counts (often temporaries) and times are left alone.
  template <class I>
  requires std::is_arithmetic_v<I> &&(!std::is_same_v<I, double>)void operator()(std::string_view,
                                                                                 I,
                                                                                 const FieldMeta&) {
  }
  void operator()(std::string_view, const Time&, const FieldMeta&) {}
};

struct TypeOps {
  std::string_view name;
  std::uint64_t fingerprint;
  std::shared_ptr<void> (*copy)(const void*);
  void (*visit_mut)(void*, MutSink&);
  void (*set_stamp)(void*, Time);
};

template <class T>
TypeOps ops() {
  return {T::kTypeName, layout_fingerprint<T>(),
          [](const void* m) -> std::shared_ptr<void> {
            return std::make_shared<T>(*static_cast<const T*>(m));
          },
          [](void* m, MutSink& s) {
            MutVisitor v{s};
            visit_fields(*static_cast<const T*>(m), v);
          },
          [](void* m, Time t) { static_cast<T*>(m)->stamp = t; }};
}

const TypeOps* find_ops(const MessageType& type) {
  static const std::vector<TypeOps> table = {
      ops<msgs::BaseState>(),  ops<msgs::EePlan>(),
      ops<msgs::Image>(),      ops<msgs::Imu>(),
      ops<msgs::JointState>(), ops<msgs::PointCloud>(),
      ops<msgs::Pose>(),       ops<msgs::Scalar>(),
      ops<msgs::TaskStatus>(), ops<msgs::WholeBodyCommand>()};
  for (const auto& o : table)
    if (o.name == type.name && o.fingerprint == type.fingerprint) return &o;
  return nullptr;
}

bool is_cloud(const MessageType& t) { return t.name == msgs::PointCloud::kTypeName; }
bool is_image(const MessageType& t) { return t.name == msgs::Image::kTypeName; }

std::string signed_num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%+g", v);
  return b;
}

// ------------------------------------------------------------ sinks

struct NoiseSink final : MutSink {
  Rng& rng;
  double sigma;
  NoiseSink(Rng& r, double s) : rng(r), sigma(s) {}
  void field(std::string_view, double* x, std::size_t n) override {
    for (std::size_t i = 0; i < n; ++i) x[i] += rng.normal(0.0, sigma);
  }
};

struct CountSink final : MutSink {
  std::size_t n = 0;
  void field(std::string_view, double*, std::size_t k) override { n += k; }
};

struct SpikeSink final : MutSink {
  std::size_t target, seen = 0;
  double delta;
  std::string hit;
  SpikeSink(std::size_t t, double d) : target(t), delta(d) {}
  void field(std::string_view name, double* x, std::size_t n) override {
    if (target >= seen && target < seen + n) {
      x[target - seen] += delta;
      hit = std::string(name) + (n > 1 ? "[" + std::to_string(target - seen) + "]" : "");
    }
    seen += n;
  }
};

struct FillSink final : MutSink {
  double value;
  explicit FillSink(double v) : value(v) {}
  void field(std::string_view, double* x, std::size_t n) override { std::fill(x, x + n, value); }
};

// ------------------------------------------------------------ clouds, images

/// Moves a point along its ray by `dr` (a range error, as a LiDAR makes).
void shift_range(msgs::Point& p, double dr) {
  const double r = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
  if (r <= 0) return;
  const double s = (r + dr) / r;
  p.x = static_cast<float>(p.x * s);
  p.y = static_cast<float>(p.y * s);
  p.z = static_cast<float>(p.z * s);
}

void cloud_fault(const FaultConfig& f, msgs::PointCloud& c, Rng& rng, std::string& action) {
  auto& pts = c.points;
  switch (f.kind) {
    case FaultKind::kNoise:
      for (auto& p : pts) shift_range(p, rng.normal(0.0, f.sigma));
      action = "noise";
      break;
    case FaultKind::kSpike: {
      if (pts.empty()) {
        action = "spike (no points)";
        break;
      }
      const auto i = static_cast<std::size_t>(rng.uniform_int(0, std::int64_t(pts.size()) - 1));
      const double d = rng.uniform() < 0.5 ? -f.magnitude : f.magnitude;
      shift_range(pts[i], d);
      action = "spike points[" + std::to_string(i) + "].range " + signed_num(d);
      break;
    }
    case FaultKind::kNonfinite: {
      const float v =
          f.inf ? std::numeric_limits<float>::infinity() : std::numeric_limits<float>::quiet_NaN();
      for (auto& p : pts) p.x = p.y = p.z = v;
      action = f.inf ? "nonfinite inf" : "nonfinite nan";
      break;
    }
    case FaultKind::kDegrade: {
      // Selection sampling (Knuth's algorithm S): exactly round(keep * n)
      // points survive, in their order, each subset equally likely.
      const std::size_t n = pts.size();
      std::size_t want = static_cast<std::size_t>(std::lround(f.keep * double(n)));
      std::size_t out = 0;
      for (std::size_t i = 0; i < n && want > 0; ++i) {
        if (rng.uniform() * double(n - i) < double(want)) {
          pts[out++] = pts[i];
          --want;
        }
      }
      pts.resize(out);
      action = "degrade " + std::to_string(out) + "/" + std::to_string(n) + " points";
      break;
    }
    default:
      break;
  }
}

void image_fault(const FaultConfig& f, msgs::Image& im, Rng& rng, std::string& action) {
  auto clamp = [](double v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l));
  };
  switch (f.kind) {
    case FaultKind::kNoise:
      for (auto& px : im.data) px = clamp(px + rng.normal(0.0, f.sigma));
      action = "noise";
      break;
    case FaultKind::kSpike: {
      if (im.data.empty()) {
        action = "spike (no pixels)";
        break;
      }
      const auto i = static_cast<std::size_t>(rng.uniform_int(0, std::int64_t(im.data.size()) - 1));
      const double d = rng.uniform() < 0.5 ? -f.magnitude : f.magnitude;
      im.data[i] = clamp(im.data[i] + d);
      action = "spike data[" + std::to_string(i) + "] " + signed_num(d);
      break;
    }
    case FaultKind::kBlack:
      std::fill(im.data.begin(), im.data.end(), std::uint8_t{0});
      action = "black";
      break;
    default:
      break;
  }
}

}  // namespace

bool value_fault_supported(FaultKind kind, bool restamp, const MessageType& type,
                           std::string& why) {
  const std::string t(type.name);
  const bool standard = find_ops(type) != nullptr;
  const std::string any = "; the kinds that work on any type: drop, delay, freeze (no restamp)";
  switch (kind) {
    case FaultKind::kDrop:
    case FaultKind::kDelay:
    case FaultKind::kThrow:
    case FaultKind::kOverrun:
      return true;
    case FaultKind::kFreeze:
      if (!restamp || standard) return true;
      why =
          "restamp needs to change the stamp of a copy, which works on the standard messages "
          "(amflow.msgs.*) only, not on " +
          t + any;
      return false;
    case FaultKind::kNoise:
    case FaultKind::kSpike:
    case FaultKind::kNonfinite:
      if (!standard) {
        why = "kind '" + std::string(to_string(kind)) +
              "' changes values, which works on the standard messages (amflow.msgs.*) only, not "
              "on " +
              t + any;
        return false;
      }
      if (kind == FaultKind::kNonfinite && is_image(type)) {
        why = "kind 'nonfinite' needs floating fields, and " + t +
              " has none (8-bit pixels); for a camera that fails try 'black' or 'freeze'";
        return false;
      }
      return true;
    case FaultKind::kDegrade:
      if (is_cloud(type)) return true;
      why = "kind 'degrade' works on amflow.msgs.PointCloud only, not on " + t;
      return false;
    case FaultKind::kBlack:
      if (is_image(type)) return true;
      why = "kind 'black' works on amflow.msgs.Image only, not on " + t;
      return false;
  }
  return false;
}

std::shared_ptr<const void> apply_value_fault(const FaultConfig& f, const MessageType& type,
                                              const void* msg, Rng& rng, std::string& action) {
  const TypeOps* o = find_ops(type);
  std::shared_ptr<void> copy = o->copy(msg);
  if (is_cloud(type)) {
    cloud_fault(f, *static_cast<msgs::PointCloud*>(copy.get()), rng, action);
    return copy;
  }
  if (is_image(type)) {
    image_fault(f, *static_cast<msgs::Image*>(copy.get()), rng, action);
    return copy;
  }
  switch (f.kind) {
    case FaultKind::kNoise: {
      NoiseSink s(rng, f.sigma);
      o->visit_mut(copy.get(), s);
      action = "noise";
      break;
    }
    case FaultKind::kSpike: {
      CountSink c;
      o->visit_mut(copy.get(), c);
      if (c.n == 0) {
        action = "spike (no floating field)";
        break;
      }
      const auto k = static_cast<std::size_t>(rng.uniform_int(0, std::int64_t(c.n) - 1));
      const double d = rng.uniform() < 0.5 ? -f.magnitude : f.magnitude;
      SpikeSink s(k, d);
      o->visit_mut(copy.get(), s);
      action = "spike " + s.hit + " " + signed_num(d);
      break;
    }
    case FaultKind::kNonfinite: {
      FillSink s(f.inf ? std::numeric_limits<double>::infinity()
                       : std::numeric_limits<double>::quiet_NaN());
      o->visit_mut(copy.get(), s);
      action = f.inf ? "nonfinite inf" : "nonfinite nan";
      break;
    }
    default:
      break;
  }
  return copy;
}

std::shared_ptr<const void> restamped(const MessageType& type, const void* msg, Time t) {
  const TypeOps* o = find_ops(type);
  std::shared_ptr<void> copy = o->copy(msg);
  o->set_stamp(copy.get(), t);
  return copy;
}

}  // namespace amflow::detail
