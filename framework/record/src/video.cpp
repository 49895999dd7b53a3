#include "amflow/framework/video.hpp"

#include <sys/wait.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

#include "amflow/msgs/image.hpp"
#include "amflow/msgs/task_status.hpp"
#include "video_protocol.hpp"
#include "amflow/internal/writer_process.hpp"

namespace amflow {

namespace fs = std::filesystem;
namespace vp = video_protocol;

const char* task_phase(bool success, double progress) { return vp::phase(success, progress); }

namespace {

// One frame to draw: the latest message of every view and of the status at
// the frame's time.
struct Job {
  double t = 0;
  std::vector<std::shared_ptr<const msgs::Image>> views;
  std::shared_ptr<const msgs::TaskStatus> status;
};

// "video.mp4" -> "video.part.mp4": FFmpeg picks the container from the
// extension, so the temporary name keeps it.
fs::path part_name(const fs::path& file) {
  fs::path p = file;
  p.replace_filename(file.stem().string() + ".part" + file.extension().string());
  return p;
}

// The writer process (writer_process.hpp), found beside amflow.
struct Child : detail::WriterProcess {
  void start(const std::vector<std::string>& args) {
    detail::WriterProcess::start(detail::writer_exe("AMFLOW_VIDEO_WRITER", "amflow-video-writer"),
                                 args, "the video writer", "build the amflow_video_writer target");
  }
};

}  // namespace

struct VideoRecorder::Impl {
  class Tap final : public InputPortImpl {
   public:
    Tap(Impl& impl, int index, const std::string& topic, const MessageType& type)
        : InputPortImpl("video:" + topic, type, InputOptions{false, false, 0}),
          impl_(impl),
          index_(index) {}
    void deliver(std::shared_ptr<const void>&& msg) override {
      impl_.on_message(index_, std::move(msg));
    }

   private:
    Impl& impl_;
    int index_;  // view index, or -1 for the status
  };

  ResolvedVideo spec;
  fs::path file, part;
  bool realtime = false;
  std::vector<std::unique_ptr<Tap>> view_taps;
  std::unique_ptr<Tap> status_tap;
  Child child;

  // Shared between the taps (publishers' threads) and the sender thread.
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::shared_ptr<const msgs::Image>> latest;
  std::shared_ptr<const msgs::TaskStatus> status;
  std::int64_t next_frame = 0;  // index of the next frame to emit: t = k / fps
  std::deque<Job> queue;
  bool closing = false;
  std::string error;
  std::uint64_t dropped = 0;
  static constexpr std::size_t kQueue = 32;
  std::thread sender;
  std::vector<std::uint8_t> buf;  // sender thread only

  double frame_time(std::int64_t k) const { return static_cast<double>(k) / spec.fps; }

  // Emits the frames whose time is before the message's (a message stamped
  // t belongs to later frames) with what is known now, then keeps it.
  void on_message(int index, std::shared_ptr<const void>&& msg) {
    std::unique_lock lock(m);
    const double t = index >= 0 ? static_cast<const msgs::Image*>(msg.get())->stamp.seconds()
                                : static_cast<const msgs::TaskStatus*>(msg.get())->stamp.seconds();
    emit_before(t, lock);
    if (index >= 0)
      latest[static_cast<std::size_t>(index)] =
          std::static_pointer_cast<const msgs::Image>(std::move(msg));
    else
      status = std::static_pointer_cast<const msgs::TaskStatus>(std::move(msg));
  }

  void emit_before(double t, std::unique_lock<std::mutex>& lock) {
    while (frame_time(next_frame) < t - 1e-9) {
      if (!error.empty()) return;  // the writer failed: finish() says so
      if (queue.size() >= kQueue) {
        if (realtime) {
          ++dropped;
          ++next_frame;
          continue;
        }
        cv.wait(lock, [&] { return queue.size() < kQueue || !error.empty(); });
        if (!error.empty()) return;
      }
      queue.push_back({frame_time(next_frame), latest, status});
      ++next_frame;
      cv.notify_all();
    }
  }

  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    buf.insert(buf.end(), p, p + sizeof v);
  }

  void send(const Job& j) {
    buf.clear();
    put(vp::kFrame);
    put(j.t);
    put(static_cast<std::uint8_t>(j.status ? 1 : 0));
    if (j.status) {
      put(static_cast<std::uint8_t>(j.status->success ? 1 : 0));
      put(j.status->progress);
      put(j.status->lateral_error);
    }
    put(static_cast<std::uint32_t>(j.views.size()));
    for (const auto& v : j.views) {
      // An image whose size does not match its bytes is shown as none.
      const bool ok = v && v->width > 0 && v->height > 0 &&
                      (v->channels == 1 || v->channels == 3) &&
                      v->data.size() == static_cast<std::size_t>(v->width) * v->height * v->channels;
      put(static_cast<std::int32_t>(ok ? v->width : 0));
      put(static_cast<std::int32_t>(ok ? v->height : 0));
      put(static_cast<std::int32_t>(ok ? v->channels : 0));
      if (!child.send_all(buf.data(), buf.size()))
        throw std::runtime_error("the video writer process stopped reading");
      buf.clear();
      if (ok && !child.send_all(v->data.data(), v->data.size()))
        throw std::runtime_error("the video writer process stopped reading");
    }
    if (!buf.empty() && !child.send_all(buf.data(), buf.size()))
      throw std::runtime_error("the video writer process stopped reading");
  }

  void run_sender() {
    for (;;) {
      Job job;
      {
        std::unique_lock lock(m);
        cv.wait(lock, [&] { return !queue.empty() || closing; });
        if (queue.empty()) break;
        job = std::move(queue.front());
        queue.pop_front();
        cv.notify_all();
      }
      try {
        send(job);
      } catch (const std::exception& e) {
        std::lock_guard lock(m);
        error = e.what();
        queue.clear();
        cv.notify_all();
        return;
      }
    }
  }
};

VideoRecorder::VideoRecorder(const ResolvedVideo& spec, fs::path file, std::string caption,
                             bool realtime)
    : impl_(std::make_unique<Impl>()) {
  Impl& i = *impl_;
  i.spec = spec;
  i.file = std::move(file);
  i.part = part_name(i.file);
  i.realtime = realtime;
  i.latest.resize(spec.views.size());
  std::vector<std::string> labels;
  for (std::size_t k = 0; k < spec.views.size(); ++k) {
    labels.push_back(spec.views[k].topic);
    i.view_taps.push_back(std::make_unique<Impl::Tap>(i, static_cast<int>(k), spec.views[k].topic,
                                                      message_type<msgs::Image>()));
  }
  i.status_tap = std::make_unique<Impl::Tap>(i, -1, spec.has_status ? spec.status.topic : "status",
                                             message_type<msgs::TaskStatus>());
  std::error_code ec;
  fs::remove(i.part, ec);
  i.child.start({});
  const nlohmann::json header = {{"file", fs::absolute(i.part).string()},
                                 {"fps", spec.fps},
                                 {"height", spec.height},
                                 {"labels", labels},
                                 {"caption", caption}};
  const std::string h = std::string(vp::kMagic) + header.dump() + "\n";
  if (!i.child.send_all(h.data(), h.size()))
    throw std::runtime_error("the video writer process did not start reading");
  i.sender = std::thread([&i] { i.run_sender(); });
}

VideoRecorder::~VideoRecorder() {
  if (!impl_) return;
  {
    std::lock_guard lock(impl_->m);
    impl_->closing = true;
    impl_->cv.notify_all();
  }
  if (impl_->sender.joinable()) impl_->sender.join();
  // Not finished: the writer is killed and its file goes.
  impl_->child.abort();
  std::error_code ec;
  fs::remove(impl_->part, ec);
}

InputPortImpl& VideoRecorder::view_input(std::size_t i) { return *impl_->view_taps.at(i); }
InputPortImpl& VideoRecorder::status_input() { return *impl_->status_tap; }

VideoStats VideoRecorder::finish(Time end) {
  Impl& i = *impl_;
  {
    std::unique_lock lock(i.m);
    // The frame at the end time itself is included.
    i.emit_before(end.seconds() + 0.5 / i.spec.fps, lock);
    i.closing = true;
    i.cv.notify_all();
  }
  if (i.sender.joinable()) i.sender.join();
  std::error_code ec;
  auto fail = [&](const std::string& why) {
    fs::remove(i.part, ec);
    return std::runtime_error("video " + i.file.string() + ": " + why);
  };
  if (i.error.empty() && !i.child.send_all(&vp::kEnd, sizeof vp::kEnd))
    i.error = "the video writer process stopped reading";
  int st = 0;
  const std::string reply = i.child.wait(&st);
  const auto r = nlohmann::json::parse(reply, nullptr, false);
  if (r.is_object() && r.contains("error")) throw fail(r["error"].get<std::string>());
  if (!i.error.empty()) throw fail(i.error);
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0 || !r.is_object() || !r.contains("frames"))
    throw fail("the video writer process failed (" + detail::child_status(st) + ")");
  VideoStats s;
  s.frames = r["frames"].get<std::uint64_t>();
  s.width = r["width"].get<int>();
  s.height = r["height"].get<int>();
  s.codec = r["codec"].get<std::string>();
  s.encode_seconds = r["encode_seconds"].get<double>();
  s.dropped = i.dropped;
  if (s.frames == 0) throw fail("no frame (the run ended at t = 0)");
  fs::rename(i.part, i.file, ec);
  if (ec)
    throw std::runtime_error("video: cannot rename " + i.part.string() + " to " +
                             i.file.string() + ": " + ec.message());
  return s;
}

std::string VideoRecorder::check_encoder(const fs::path& dir) {
  Child c;
  try {
    c.start({"--check", fs::absolute(dir).string()});
  } catch (const std::exception& e) {
    return e.what();
  }
  int st = 0;
  std::string out = c.wait(&st);
  while (!out.empty() && out.back() == '\n') out.pop_back();
  if (WIFEXITED(st) && WEXITSTATUS(st) == 0) return "";
  return out.empty() ? "the video writer process failed its check" : out;
}

}  // namespace amflow
