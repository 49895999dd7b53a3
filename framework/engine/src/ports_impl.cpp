#include "amflow/framework/ports_impl.hpp"

namespace amflow {

// ------------------------------------------------------------ input

InputPortImpl::InputPortImpl(std::string name, const MessageType& type, InputOptions opts)
    : name_(std::move(name)), type_(&type), opts_(opts), ring_(opts.queue) {}

void InputPortImpl::deliver(std::shared_ptr<const void>&& msg) {
  std::unique_lock lock = maybe_lock();
  if (!ring_.empty()) push_queue(msg);
  latest_ = std::move(msg);
  ++seq_;
}

void InputPortImpl::push_queue(const std::shared_ptr<const void>& msg) {
  if (count_ == ring_.size()) {
    head_ = (head_ + 1) % ring_.size();
    --count_;
    ++dropped_;
  }
  ring_[(head_ + count_) % ring_.size()] = msg;
  ++count_;
}

std::shared_ptr<const void> InputPortImpl::pop() {
  std::unique_lock lock = maybe_lock();
  if (count_ == 0) return nullptr;
  std::shared_ptr<const void> m = std::move(ring_[head_]);
  head_ = (head_ + 1) % ring_.size();
  --count_;
  return m;
}

std::size_t InputPortImpl::queued() const {
  std::unique_lock lock = maybe_lock();
  return count_;
}

// ------------------------------------------------------------ output

OutputPortImpl::OutputPortImpl(std::string name, const MessageType& type)
    : name_(std::move(name)), type_(&type) {}

bool OutputPortImpl::passes_guard(const void* msg) {
  detail::FiniteCheck check;
  type_->visit(msg, check);
  if (check.ok) return true;
  ++rejected_;
  rejected_field_ = check.bad_field;
  rejected_index_ = check.bad_index;
  return false;
}

bool OutputPortImpl::publish(std::shared_ptr<const void> msg) {
  if (type_->guard_finite && !passes_guard(msg.get())) return false;
  ++published_;
  if (deferred_) {
    std::unique_lock lock(pending_mutex_, std::defer_lock);
    if (locking_) lock.lock();
    pending_.push_back(std::move(msg));
    return true;
  }
  if (subscribers_.empty()) return true;
  // The last subscriber takes over the caller's reference: one reference
  // count round trip less per delivery.
  const std::size_t last = subscribers_.size() - 1;
  for (std::size_t i = 0; i < last; ++i) subscribers_[i]->deliver(msg);
  subscribers_[last]->deliver(std::move(msg));
  return true;
}

void OutputPortImpl::set_deferred(bool d) {
  deferred_ = d;
  pending_.reserve(16);
}

void OutputPortImpl::flush(bool deliver) {
  std::unique_lock lock(pending_mutex_, std::defer_lock);
  if (locking_) lock.lock();
  if (deliver && !subscribers_.empty()) {
    const std::size_t last = subscribers_.size() - 1;
    for (auto& m : pending_) {
      for (std::size_t i = 0; i < last; ++i) subscribers_[i]->deliver(m);
      subscribers_[last]->deliver(std::move(m));  // saves a reference-count round trip
    }
  }
  pending_.clear();
}

}  // namespace amflow
