#pragma once
/// @file
/// Typed input and output ports.
///
/// The plugin boundary: the SDK declares two small abstract interfaces,
/// InputPort and OutputPort, with only what a node uses. The framework owns
/// the port objects that implement them (the delivery policy: latest value,
/// bounded queue, held outputs, locking, the finite guard) and wires them;
/// a node holds typed handles (Input<T>, Output<T>) obtained in configure(),
/// which call through the interfaces. Changing how the framework delivers
/// messages therefore never requires rebuilding a plugin.

#include <cassert>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "amflow/message.hpp"

namespace amflow {

/// How an input behaves. Declared once in the node's describe().
struct InputOptions {
  /// A pipeline that leaves a required input unconnected is invalid.
  bool required = true;
  /// Whether the node's outputs in a step depend on this input *in the same
  /// step* (direct feedthrough). The engine orders nodes so that a
  /// feedthrough input is fresh, and rejects cycles made only of feedthrough
  /// edges (algebraic loops). A simulator's command input is the classic
  /// non-feedthrough input: it acts on the next physics step.
  bool feedthrough = true;
  /// 0: keep only the latest message. N > 0: also keep a FIFO of the last N
  /// messages for pop(); the oldest is dropped (and counted) on overflow.
  std::size_t queue = 0;
};

/// What an output declares besides its type. Declared once in the node's
/// describe().
struct OutputOptions {
  /// The unit of the fields whose unit is their port's (kUnitOfPort:
  /// msgs::Scalar's value), e.g. "s" for a solve time; "" if not known.
  /// Recording writes it to run.db's `columns` table.
  std::string unit;
};

/// An input port as a node sees it (implemented by the framework). Keeps the
/// latest message and, optionally, a bounded queue. @note the readers are
/// real-time safe: no allocation.
class InputPort {
 public:
  virtual const std::string& name() const = 0;
  virtual const MessageType& type() const = 0;
  virtual const InputOptions& options() const = 0;
  /// Latest message, or null if none arrived yet.
  virtual std::shared_ptr<const void> latest() const = 0;
  /// Oldest queued message (queue mode), or null if the queue is empty.
  virtual std::shared_ptr<const void> pop() = 0;
  /// Number of queued messages (queue mode).
  virtual std::size_t queued() const = 0;
  /// True if a message arrived since the node's previous step.
  virtual bool updated() const = 0;
  /// Messages received so far.
  virtual std::uint64_t received() const = 0;
  /// Messages dropped from a full queue.
  virtual std::uint64_t dropped() const = 0;
  /// Whether an edge feeds this input.
  virtual bool connected() const = 0;

 protected:
  InputPort() = default;
  InputPort(const InputPort&) = delete;
  InputPort& operator=(const InputPort&) = delete;
  ~InputPort() = default;  // the framework owns and destroys port objects
};

/// An output port as a node sees it (implemented by the framework).
class OutputPort {
 public:
  virtual const std::string& name() const = 0;
  virtual const MessageType& type() const = 0;
  /// Sends a message (of this port's type) to the connected inputs, or holds
  /// it for the framework to deliver later (modelled compute latency). A
  /// message of a guarded type (commands) with a non-finite field is not
  /// sent: the framework counts it, reports it as the node's fault, and
  /// false is returned. @note real-time safe.
  virtual bool publish(std::shared_ptr<const void> msg) = 0;
  /// Whether anything (an edge or the recorder) receives this output.
  virtual bool connected() const = 0;

 protected:
  OutputPort() = default;
  OutputPort(const OutputPort&) = delete;
  OutputPort& operator=(const OutputPort&) = delete;
  ~OutputPort() = default;  // the framework owns and destroys port objects
};

/// A node's typed handle on one of its inputs.
template <class T>
class Input {
 public:
  Input() = default;
  explicit Input(InputPort* port) : port_(port) {}
  /// Latest message, or null if none arrived yet. @note real-time safe.
  std::shared_ptr<const T> latest() const {
    return std::static_pointer_cast<const T>(port().latest());
  }
  /// Oldest queued message (needs InputOptions::queue > 0), or null.
  std::shared_ptr<const T> pop() { return std::static_pointer_cast<const T>(port().pop()); }
  std::size_t queued() const { return port().queued(); }
  /// True if a message arrived since this node's previous step.
  bool updated() const { return port().updated(); }
  bool connected() const { return port().connected(); }
  std::uint64_t received() const { return port().received(); }
  std::uint64_t dropped() const { return port().dropped(); }
  bool valid() const { return port_ != nullptr; }

 private:
  InputPort& port() const {
    assert(port_ && "Input used before configure() bound it");
    return *port_;
  }
  InputPort* port_ = nullptr;
};

/// A node's typed handle on one of its outputs, with a small pool of messages
/// so that a steady publisher does not allocate: loan() hands out a message no
/// one else holds any more.
template <class T>
class Output {
 public:
  static constexpr std::size_t kPoolSize = 16;
  Output() = default;
  explicit Output(OutputPort* port) : port_(port) { pool_.reserve(kPoolSize); }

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
    assert(port_ && "Output used before configure() bound it");
    return port_->publish(std::static_pointer_cast<const void>(std::move(msg)));
  }
  /// Copies `msg` into a loaned message and publishes it.
  bool publish(const T& msg) {
    auto m = loan();
    *m = msg;
    return publish(std::shared_ptr<const T>(std::move(m)));
  }
  bool connected() const { return port_ && port_->connected(); }
  bool valid() const { return port_ != nullptr; }

 private:
  OutputPort* port_ = nullptr;
  std::vector<std::shared_ptr<T>> pool_;
};

}  // namespace amflow
