#pragma once
/// @file
/// The framework's port objects: the delivery policy behind the SDK's
/// InputPort / OutputPort interfaces. Plugins never see these classes, so the
/// policy (latest value, bounded ring queue, held outputs, locking, the
/// finite guard) can change without rebuilding a plugin.

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "amflow/message.hpp"
#include "amflow/ports.hpp"

namespace amflow {

/// An input port. Keeps the latest message and, optionally, a bounded queue.
/// @note deliver() and the readers are real-time safe: no allocation once
/// constructed; no locking unless enable_locking() was called.
class InputPortImpl : public InputPort {
 public:
  InputPortImpl(std::string name, const MessageType& type, InputOptions opts);
  virtual ~InputPortImpl() = default;

  const std::string& name() const final { return name_; }
  const MessageType& type() const final { return *type_; }
  const InputOptions& options() const final { return opts_; }
  std::shared_ptr<const void> latest() const final {
    std::unique_lock lock = maybe_lock();
    return latest_;
  }
  std::shared_ptr<const void> pop() final;
  std::size_t queued() const final;
  bool updated() const final { return seq_ != seen_; }
  std::uint64_t received() const final { return seq_; }
  std::uint64_t dropped() const final { return dropped_; }
  bool connected() const final { return connected_; }

  /// Stores a message (called by the connected output).
  void deliver(const std::shared_ptr<const void>& msg) {
    deliver(std::shared_ptr<const void>(msg));
  }
  /// Stores a message, taking over the caller's reference. Overridden by
  /// the recorder's taps.
  virtual void deliver(std::shared_ptr<const void>&& msg);

  /// Calls f(msg) on each message that arrived since `mark` (a count of
  /// received(), then set to it) and that the node can still read: the
  /// latest one, or in queue mode each one still queued, oldest first. The
  /// engine's message ages (realtime mode) use it: every message once.
  template <class F>
  void for_each_new(std::uint64_t& mark, F&& f) const {
    std::unique_lock lock = maybe_lock();
    const std::uint64_t fresh = seq_ - mark;
    if (fresh == 0) return;
    mark = seq_;
    if (ring_.empty()) {
      f(latest_.get());
      return;
    }
    const std::size_t n = fresh < count_ ? static_cast<std::size_t>(fresh) : count_;
    for (std::size_t i = count_ - n; i < count_; ++i) f(ring_[(head_ + i) % ring_.size()].get());
  }

  void set_connected(bool c) { connected_ = c; }
  /// The node's step has seen every message so far (updated() is false).
  void mark_seen() { seen_ = seq_; }
  /// Guards the port with a mutex (inputs of nodes running on worker threads).
  void enable_locking() { mutex_ = std::make_unique<std::mutex>(); }

 private:
  std::unique_lock<std::mutex> maybe_lock() const {
    return mutex_ ? std::unique_lock<std::mutex>(*mutex_) : std::unique_lock<std::mutex>();
  }
  void push_queue(const std::shared_ptr<const void>& msg);

  std::string name_;
  const MessageType* type_;
  InputOptions opts_;
  std::shared_ptr<const void> latest_;
  std::vector<std::shared_ptr<const void>> ring_;
  std::size_t head_ = 0, count_ = 0;
  std::uint64_t seq_ = 0, seen_ = 0, dropped_ = 0;
  bool connected_ = false;
  mutable std::unique_ptr<std::mutex> mutex_;
};

/// An output port: fans a message out to the connected inputs, or holds it
/// until the engine releases it (asynchronous nodes, fault policies that keep
/// a node running after a faulted step).
class OutputPortImpl final : public OutputPort {
 public:
  OutputPortImpl(std::string name, const MessageType& type);
  ~OutputPortImpl() = default;

  const std::string& name() const override { return name_; }
  const MessageType& type() const override { return *type_; }
  bool publish(std::shared_ptr<const void> msg) override;
  bool connected() const override { return !subscribers_.empty(); }

  /// Delivers to the connected inputs immediately.
  void deliver_now(const std::shared_ptr<const void>& msg) {
    for (InputPortImpl* in : subscribers_) in->deliver(msg);
  }

  std::uint64_t published() const { return published_; }
  std::uint64_t rejected() const { return rejected_; }
  /// The field (and component) of the last message the finite guard refused.
  std::string_view rejected_field() const { return rejected_field_; }
  std::size_t rejected_index() const { return rejected_index_; }
  void clear_rejected() { rejected_field_ = {}; }

  void connect(InputPortImpl* in) { subscribers_.push_back(in); }
  const std::vector<InputPortImpl*>& subscribers() const { return subscribers_; }
  /// Holds published messages until take_pending() or flush().
  void set_deferred(bool d);
  /// Guards the held messages with a mutex (outputs of nodes that run on a
  /// worker thread).
  void enable_locking() { locking_ = true; }
  /// Moves held messages into `out` (appends).
  void take_pending(std::vector<std::shared_ptr<const void>>& out) {
    std::unique_lock lock(pending_mutex_, std::defer_lock);
    if (locking_) lock.lock();
    for (auto& m : pending_) out.push_back(std::move(m));
    pending_.clear();
  }
  /// Delivers (or, if `deliver` is false, drops) the held messages.
  void flush(bool deliver);

 private:
  bool passes_guard(const void* msg);

  std::string name_;
  const MessageType* type_;
  std::vector<InputPortImpl*> subscribers_;
  bool deferred_ = false;
  bool locking_ = false;
  std::mutex pending_mutex_;
  std::vector<std::shared_ptr<const void>> pending_;
  std::uint64_t published_ = 0, rejected_ = 0;
  std::string_view rejected_field_;
  std::size_t rejected_index_ = 0;
};

}  // namespace amflow
