// amflow-bag-writer: the process that writes `amflow run --bag`'s ROS 1 bag.
// It reads the record stream of amflow/ros_bridge/wire.hpp on its stdin and
// writes each message with BagWriter (rosbag's C++ API) into PATH.active,
// renamed to PATH once the bag is closed. It closes the bag on the end
// record, on EOF (amflow crashed or was killed: the messages up to then stay
// in a valid, indexed bag) and on SIGTERM; SIGINT is ignored (a Ctrl-C
// reaches the whole process group; amflow stops its run and sends the end).
//
// Replies on stdout, one JSON line each (wire.hpp): {"ready": true} or
// {"error"} once the bag is open; at the end {"messages", "bytes",
// "topics", "seconds" (converting, writing and closing, not waiting),
// "unfinished", "skipped" (messages that did not convert), "skip_reason"}
// or {"error"}. Errors also go to stderr.
// Exit status 0, or 1 on an error (the bag written so far is kept).

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "amflow/ros_bridge/bag.hpp"
#include "amflow/ros_bridge/convert.hpp"
#include "amflow/ros_bridge/wire.hpp"

namespace {

namespace fs = std::filesystem;
namespace wire = amflow::ros_bridge::wire;
using namespace amflow::ros_bridge;

volatile std::sig_atomic_t g_term = 0;
void on_term(int) { g_term = 1; }

// One JSON line on stdout (amflow may be gone: SIGPIPE is ignored).
void reply(const nlohmann::json& j) {
  const std::string s = j.dump() + "\n";
  if (::write(STDOUT_FILENO, s.data(), s.size()) < 0) {
    // amflow is gone; the bag is what matters.
  }
}

enum class ReadResult { kOk, kEof, kTerm };

// Reads exactly n bytes. kEof: the stream ended (at its start: *got == 0).
ReadResult read_exact(void* p, std::size_t n, std::size_t* got) {
  auto* c = static_cast<char*>(p);
  *got = 0;
  while (*got < n) {
    if (g_term) return ReadResult::kTerm;
    const ssize_t k = ::read(STDIN_FILENO, c + *got, n - *got);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return ReadResult::kEof;
    *got += static_cast<std::size_t>(k);
  }
  return ReadResult::kOk;
}

struct Topic {
  wire::TopicRecord rec;
  std::uint64_t count = 0;
};

class Session {
 public:
  Session(const wire::OpenRecord& open)
      : final_(open.path),
        active_(open.path + ".active"),
        options_(resolve_options(ConvertOptions{})),
        bag_(active_.string(), ConvertOptions{},
             open.compression == 1   ? BagCompression::kLz4
             : open.compression == 2 ? BagCompression::kBz2
                                     : BagCompression::kNone) {}

  void topic(const wire::TopicRecord& t) {
    if (topics_.count(t.id))
      throw wire::Error("topic id " + std::to_string(t.id) + " declared twice");
    if (t.topic.empty() || t.topic[0] != '/')
      throw wire::Error("topic id " + std::to_string(t.id) + ": name '" + t.topic +
                        "' does not start with '/'");
    topics_[t.id] = {t, 0};
  }

  void message(wire::Reader& r) {
    const auto id = r.get<std::uint32_t>("topic id");
    const auto it = topics_.find(id);
    if (it == topics_.end())
      throw wire::Error(r.what() + ": undeclared topic id " + std::to_string(id));
    Topic& t = it->second;
    const std::string& name = t.rec.topic;
    // A record that does not decode is a broken stream (fatal); a message
    // that does not convert (an image whose bytes do not match its size) is
    // skipped and counted: one bad message does not end the recording.
    try {
      write(t, name, r);
    } catch (const wire::Error&) {
      throw;
    } catch (const std::exception& e) {
      ++skipped_;
      if (skip_reason_.empty()) skip_reason_ = e.what();
      return;
    }
    ++t.count;
    ++messages_;
  }

  void write(const Topic& t, const std::string& name, wire::Reader& r) {
    switch (t.rec.payload) {
      case wire::Payload::kImu:
        bag_.write(name, decoded<ImuData>(r));
        break;
      case wire::Payload::kCloud:
        bag_.write(name, decoded<CloudData>(r));
        break;
      case wire::Payload::kImage:
        bag_.write(name, decoded<ImageData>(r));
        break;
      case wire::Payload::kJointState:
        bag_.write(name, decoded<JointStateData>(r), t.rec.topic2);
        break;
      case wire::Payload::kPose:
        bag_.write(name, decoded<PoseData>(r));
        break;
      case wire::Payload::kBaseState: {
        const auto m = decoded<BaseStateData>(r);
        bag_.write(name, m);
        if (!t.rec.tf_child.empty()) {
          TfData tf;
          TransformData x;
          std::string why;
          if (!base_transform(m, options_, &x, &why)) throw std::runtime_error(name + ": " + why);
          x.child_frame = t.rec.tf_child;
          tf.transforms.push_back(x);
          bag_.write("/tf", tf, m.stamp_ns);
        }
        break;
      }
      case wire::Payload::kEePlan:
        bag_.write(name, decoded<EePlanData>(r));
        break;
      case wire::Payload::kCommand:
        bag_.write(name, t.rec.topic2, decoded<WholeBodyCommandData>(r));
        break;
    }
  }

  void static_transform(const TransformData& x) {
    TfData tf;
    tf.transforms.push_back(x);
    bag_.write("/tf_static", tf, x.stamp_ns);
  }

  // Closes the bag and gives it its final name.
  void close() {
    bag_.close();
    std::error_code ec;
    fs::rename(active_, final_, ec);
    if (ec)
      throw std::runtime_error("cannot rename " + active_.string() + " to " + final_.string() +
                               ": " + ec.message());
  }

  nlohmann::json summary(bool unfinished, double seconds) const {
    std::error_code ec;
    const auto bytes = fs::file_size(final_, ec);
    nlohmann::json counts = nlohmann::json::object();
    for (const auto& [id, t] : topics_) counts[t.rec.topic] = t.count;
    return {{"messages", messages_},      {"bytes", ec ? 0 : bytes},  {"topics", counts},
            {"seconds", seconds},         {"unfinished", unfinished}, {"skipped", skipped_},
            {"skip_reason", skip_reason_}};
  }

 private:
  template <class T>
  static T decoded(wire::Reader& r) {
    T m;
    wire::decode(r, m);
    r.finish();
    return m;
  }

  fs::path final_, active_;
  ResolvedOptions options_;
  BagWriter bag_;
  std::map<std::uint32_t, Topic> topics_;
  std::uint64_t messages_ = 0;
  std::uint64_t skipped_ = 0;  // messages that did not convert
  std::string skip_reason_;    // the first one's error
};

int fail(const std::string& why) {
  std::fprintf(stderr, "amflow-bag-writer: %s\n", why.c_str());
  reply({{"error", why}});
  return 1;
}

int run() {
  char magic[sizeof wire::kMagic];
  std::size_t got = 0;
  if (read_exact(magic, sizeof magic, &got) != ReadResult::kOk ||
      std::memcmp(magic, wire::kMagic, sizeof magic) != 0)
    return fail("the input is not an amflow bag record stream (no AMFBAG1 header)");

  std::uint64_t index = 0;
  std::vector<std::uint8_t> body;
  // Reads the next record; nullopt at the end of the stream (or SIGTERM).
  auto next = [&](bool* cut) -> std::optional<wire::Kind> {
    std::uint8_t h[wire::kHeaderSize];
    ReadResult rr = read_exact(h, sizeof h, &got);
    if (rr != ReadResult::kOk) {
      *cut = got != 0;
      return std::nullopt;
    }
    const wire::RecordHeader rh = wire::decode_header(h, index);
    body.resize(rh.length);
    rr = read_exact(body.data(), body.size(), &got);
    if (rr != ReadResult::kOk) {
      *cut = true;
      return std::nullopt;
    }
    ++index;
    return rh.kind;
  };

  bool cut = false;
  std::optional<Session> s;
  try {
    const auto k = next(&cut);
    if (!k) return fail("the stream ended before its open record");
    if (*k != wire::Kind::kOpen) return fail("record 0 is not the open record");
    wire::Reader r(body.data(), body.size(), "record 0 (open)");
    wire::OpenRecord open;
    wire::decode(r, open);
    r.finish();
    s.emplace(open);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  reply({{"ready", true}});

  // Time spent converting and writing (not waiting for records).
  double busy = 0;
  using clock = std::chrono::steady_clock;
  bool ended = false;
  std::string error;
  try {
    for (;;) {
      const auto k = next(&cut);
      if (!k) break;
      const std::string what = "record " + std::to_string(index - 1);
      wire::Reader r(body.data(), body.size(), what);
      if (*k == wire::Kind::kEnd) {
        ended = true;
        break;
      }
      if (*k == wire::Kind::kTopic) {
        wire::TopicRecord t;
        wire::decode(r, t);
        r.finish();
        s->topic(t);
      } else if (*k == wire::Kind::kStatic) {
        TransformData x;
        wire::decode(r, x);
        r.finish();
        s->static_transform(x);
      } else if (*k == wire::Kind::kMessage) {
        const auto t0 = clock::now();
        s->message(r);
        busy += std::chrono::duration<double>(clock::now() - t0).count();
      } else {
        throw wire::Error(what + ": a second open record");
      }
    }
  } catch (const std::exception& e) {
    error = e.what();
  }
  const auto t0 = clock::now();
  try {
    s->close();
  } catch (const std::exception& e) {
    if (error.empty()) error = e.what();
  }
  if (!error.empty()) return fail(error);
  busy += std::chrono::duration<double>(clock::now() - t0).count();
  nlohmann::json sum = s->summary(!ended, busy);
  if (cut) sum["cut_record"] = true;
  if (g_term) sum["signal"] = "SIGTERM";
  reply(sum);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1) {
    std::fprintf(stderr,
                 "usage: %s < stream\n(started by `amflow run --bag`; reads the record stream of "
                 "amflow/ros_bridge/wire.hpp and writes a ROS 1 bag)\n",
                 argv[0]);
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_term;  // no SA_RESTART: a blocked read() returns EINTR
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGINT, SIG_IGN);
  std::signal(SIGPIPE, SIG_IGN);
  return run();
}
