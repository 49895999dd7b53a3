#include "amflow/control/watchdog.hpp"

namespace amflow::control {

void Watchdog::observe(Time stamp, bool good) {
  if (!any_ || stamp > last_any_) last_any_ = stamp;
  any_ = true;
  if (!good) return;
  if (!armed_ || stamp > last_good_) last_good_ = stamp;
  armed_ = true;
}

bool Watchdog::update(Time now, bool force) {
  const bool was = active_;
  if (active_ && updated_ && now > last_update_) seconds_ += (now - last_update_).seconds();
  last_update_ = now;
  updated_ = true;
  age_ = armed_ ? (now - last_good_).seconds() : 0.0;
  receiving_ = any_ && now - last_any_ <= timeout_;
  active_ = armed_ && (force || now - last_good_ > timeout_);
  entered_ = active_ && !was;
  exited_ = was && !active_;
  if (entered_) ++events_;
  return active_;
}

}  // namespace amflow::control
