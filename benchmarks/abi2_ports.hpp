#pragma once
// The frozen baseline of bench_engine's BM_EdgeDelivery* pairs: the port
// classes as they were inline in sdk/include/amflow/ports.hpp at SDK ABI 2
// (compiled into every plugin), unchanged but for the namespace. Do not
// edit: the pairs measure today's ports against exactly this code
// (docs/benchmarks.md).
#include <cassert>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "amflow/message.hpp"
#include "amflow/ports.hpp"

// The delivery code as it was inline in sdk/include/amflow/ports.hpp at SDK
// ABI 2 (compiled into every plugin), unchanged but for the namespace: the
// baseline of the BM_EdgeDelivery* pairs.
namespace legacy {
using amflow::InputOptions;
using amflow::MessageType;
namespace detail = amflow::detail;

/// An input port (engine-owned). Keeps the latest message and, optionally, a
/// bounded queue. @note deliver() and the readers are real-time safe: no
/// allocation once constructed.
class InputBase {
 public:
  InputBase(std::string name, const MessageType& type, InputOptions opts)
      : name_(std::move(name)), type_(&type), opts_(opts), ring_(opts.queue) {}
  InputBase(const InputBase&) = delete;
  InputBase& operator=(const InputBase&) = delete;
  virtual ~InputBase() = default;

  const std::string& name() const { return name_; }
  const MessageType& type() const { return *type_; }
  const InputOptions& options() const { return opts_; }

  /// Stores a message (called by the connected output).
  void deliver(const std::shared_ptr<const void>& msg) {
    deliver(std::shared_ptr<const void>(msg));
  }
  /// Stores a message, taking over the caller's reference.
  virtual void deliver(std::shared_ptr<const void>&& msg) {
    std::unique_lock lock = maybe_lock();
    if (!ring_.empty()) push_queue(msg);
    latest_ = std::move(msg);
    ++seq_;
  }

 private:
  void push_queue(const std::shared_ptr<const void>& msg) {
    if (count_ == ring_.size()) {
      head_ = (head_ + 1) % ring_.size();
      --count_;
      ++dropped_;
    }
    ring_[(head_ + count_) % ring_.size()] = msg;
    ++count_;
  }

 public:
  /// Latest message, or null if none arrived yet.
  std::shared_ptr<const void> latest_erased() const {
    std::unique_lock lock = maybe_lock();
    return latest_;
  }
  /// Oldest queued message (queue mode), or null if the queue is empty.
  std::shared_ptr<const void> pop_erased() {
    std::unique_lock lock = maybe_lock();
    if (count_ == 0) return nullptr;
    std::shared_ptr<const void> m = std::move(ring_[head_]);
    head_ = (head_ + 1) % ring_.size();
    --count_;
    return m;
  }
  /// Number of queued messages (queue mode).
  std::size_t queued() const {
    std::unique_lock lock = maybe_lock();
    return count_;
  }
  /// True if a message arrived since the node's previous step.
  bool updated() const { return seq_ != seen_; }
  /// Messages received so far.
  std::uint64_t received() const { return seq_; }
  /// Messages dropped from a full queue.
  std::uint64_t dropped() const { return dropped_; }
  /// Whether an edge feeds this input.
  bool connected() const { return connected_; }

  // Engine interface.
  void set_connected(bool c) { connected_ = c; }
  void mark_seen() { seen_ = seq_; }
  /// Guards the port with a mutex (inputs of nodes running on worker threads).
  void enable_locking() { mutex_ = std::make_unique<std::mutex>(); }

 private:
  std::unique_lock<std::mutex> maybe_lock() const {
    return mutex_ ? std::unique_lock<std::mutex>(*mutex_) : std::unique_lock<std::mutex>();
  }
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

/// An output port (engine-owned): fans a message out to the connected inputs.
class OutputBase {
 public:
  OutputBase(std::string name, const MessageType& type) : name_(std::move(name)), type_(&type) {}
  OutputBase(const OutputBase&) = delete;
  OutputBase& operator=(const OutputBase&) = delete;
  virtual ~OutputBase() = default;

  const std::string& name() const { return name_; }
  const MessageType& type() const { return *type_; }

  /// Sends a message to every connected input (or holds it, for a node whose
  /// outputs the engine delays to model compute latency). A message of a
  /// guarded type (commands) with a non-finite field is not sent: it is
  /// counted, remembered for the engine's fault report, and false returned.
  bool publish_erased(std::shared_ptr<const void> msg) {
    if (type_->guard_finite) {
      detail::FiniteCheck check;
      type_->visit(msg.get(), check);
      if (!check.ok) {
        ++rejected_;
        rejected_field_ = check.bad_field;
        rejected_index_ = check.bad_index;
        return false;
      }
    }
    ++published_;
    if (deferred_) {
      if (locking_) {
        std::lock_guard lock(pending_mutex_);
        pending_.push_back(std::move(msg));
      } else {
        pending_.push_back(std::move(msg));
      }
      return true;
    }
    deliver_now(msg);
    return true;
  }

  /// Delivers to the connected inputs immediately (engine use).
  void deliver_now(const std::shared_ptr<const void>& msg) {
    for (InputBase* in : subscribers_) in->deliver(msg);
  }

  std::uint64_t published() const { return published_; }
  std::uint64_t rejected() const { return rejected_; }
  std::string_view rejected_field() const { return rejected_field_; }
  std::size_t rejected_index() const { return rejected_index_; }

  // Engine interface.
  void connect(InputBase* in) { subscribers_.push_back(in); }
  const std::vector<InputBase*>& subscribers() const { return subscribers_; }
  void set_deferred(bool d) {
    deferred_ = d;
    pending_.reserve(16);
  }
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
  void flush(bool deliver) {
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
  void clear_rejected() { rejected_field_ = {}; }

 private:
  std::string name_;
  const MessageType* type_;
  std::vector<InputBase*> subscribers_;
  bool deferred_ = false;
  bool locking_ = false;
  std::mutex pending_mutex_;
  std::vector<std::shared_ptr<const void>> pending_;
  std::uint64_t published_ = 0, rejected_ = 0;
  std::string_view rejected_field_;
  std::size_t rejected_index_ = 0;
};

/// A node's typed handle on one of its inputs.
template <class T>
class Input {
 public:
  Input() = default;
  explicit Input(InputBase* base) : base_(base) {}
  /// Latest message, or null if none arrived yet. @note real-time safe.
  std::shared_ptr<const T> latest() const {
    return std::static_pointer_cast<const T>(base().latest_erased());
  }
  /// Oldest queued message (needs InputOptions::queue > 0), or null.
  std::shared_ptr<const T> pop() { return std::static_pointer_cast<const T>(base().pop_erased()); }
  std::size_t queued() const { return base().queued(); }
  /// True if a message arrived since this node's previous step.
  bool updated() const { return base().updated(); }
  bool connected() const { return base().connected(); }
  std::uint64_t received() const { return base().received(); }
  std::uint64_t dropped() const { return base().dropped(); }
  bool valid() const { return base_ != nullptr; }

 private:
  InputBase& base() const {
    assert(base_ && "Input used before configure() bound it");
    return *base_;
  }
  InputBase* base_ = nullptr;
};

/// A node's typed handle on one of its outputs, with a small pool of messages
/// so that a steady publisher does not allocate: loan() hands out a message no
/// one else holds any more.
template <class T>
class Output {
 public:
  static constexpr std::size_t kPoolSize = 16;
  Output() = default;
  explicit Output(OutputBase* base) : base_(base) { pool_.reserve(kPoolSize); }

  /// A message to fill and publish. Its fields hold whatever the previous use
  /// left (capacity of vectors included): overwrite all of them.
  /// @note real-time safe after the first kPoolSize loans in flight.
  std::shared_ptr<T> loan() {
    for (auto& m : pool_)
      if (m.use_count() == 1) return m;
    if (pool_.size() < kPoolSize) {
      pool_.push_back(std::make_shared<T>());
      return pool_.back();
    }
    return std::make_shared<T>();
  }
  /// Publishes a message. Returns false if it was refused (non-finite command).
  bool publish(std::shared_ptr<const T> msg) {
    assert(base_ && "Output used before configure() bound it");
    return base_->publish_erased(std::static_pointer_cast<const void>(std::move(msg)));
  }
  /// Copies `msg` into a loaned message and publishes it.
  bool publish(const T& msg) {
    auto m = loan();
    *m = msg;
    return publish(std::shared_ptr<const T>(std::move(m)));
  }
  bool connected() const { return base_ && !base_->subscribers().empty(); }
  bool valid() const { return base_ != nullptr; }

 private:
  OutputBase* base_ = nullptr;
  std::vector<std::shared_ptr<T>> pool_;
};

}  // namespace legacy
