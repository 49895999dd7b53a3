#include "amflow/lio/imu_gate.hpp"

#include <stdexcept>

namespace amflow::lio {

ImuGate::ImuGate(const ImuGateOptions& o) : o_(o) {
  if (!(o.max_gyro_jump > 0) || !(o.max_accel_jump > 0))
    throw std::invalid_argument("ImuGateOptions: max_gyro_jump and max_accel_jump must be > 0");
  if (o.max_held < 1) throw std::invalid_argument("ImuGateOptions.max_held: must be >= 1");
}

ImuSample ImuGate::filter(const ImuSample& s) {
  if (!o_.enabled) return s;
  if (!have_ || s.t - last_.t > o_.reset_gap) {
    have_ = true;
    held_ = 0;
    last_ = s;
    return s;
  }
  const bool shock = (s.gyro - last_.gyro).norm() > o_.max_gyro_jump ||
                     (s.accel - last_.accel).norm() > o_.max_accel_jump;
  if (shock && held_ < o_.max_held) {
    ++held_;
    ++rejected_;
    ImuSample h = last_;
    h.t = s.t;
    last_.t = s.t;  // the hold is the stream's newest sample: gaps count from here
    return h;
  }
  if (shock) ++believed_;
  held_ = 0;
  last_ = s;
  return s;
}

}  // namespace amflow::lio
