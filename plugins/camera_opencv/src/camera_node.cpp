// The camera_opencv plugin: the `camera` node, a V4L2/UVC camera or a video
// file through OpenCV's VideoCapture, cropped and resized to the policy's
// input and published as RGB8 msgs::Image. OpenCV runs in the capture
// process (capture_main.cpp, capture_protocol.hpp says why): this plugin
// does not link it.
#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>

#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "capture_process.hpp"
#include "capture_protocol.hpp"

namespace amflow::camera {

namespace {
/// The capture process: $AMFLOW_CAMERA_CAPTURE, else beside the plugins'
/// folder (lib/amflow/amflow-camera-capture, in the build tree as installed).
std::string capture_executable() {
  if (const char* e = std::getenv("AMFLOW_CAMERA_CAPTURE"); e && *e) return e;
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&capture_executable), &info) == 0 || !info.dli_fname)
    return protocol::kExecutable;
  return (std::filesystem::path(info.dli_fname).parent_path().parent_path() / protocol::kExecutable)
      .string();
}
}  // namespace

/// A camera or video file as an image source. Two timings: `file` (the
/// frame whose timestamp is the node's time, deterministic in sim mode) and
/// `live` (the newest frame of a capture thread, stamped with its capture
/// time).
class CameraNode final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "A V4L2/UVC camera (a device path /dev/videoN or an index N) or a video file through "
         "OpenCV's VideoCapture, centre-cropped to the output's aspect and resized with "
         "INTER_AREA (crop: center), or resized whole (crop: none), published as RGB8. File "
         "timing: at the node's time t, the frame whose timestamp is t - start_time (frames "
         "skipped or held as the node's rate asks; loop or stop at the end). Live timing: the "
         "newest frame of a capture thread, stamped with the time the frame arrived, never "
         "published twice; a camera that stops is reported and counted, not published.")
        .default_rate(10.0)
        .output<msgs::Image>("image", "RGB8 frame, width x height, stamped with its capture time")
        .output<msgs::Scalar>("frame_age", "node time minus the published frame's stamp, s",
                              {.unit = "s"});
    s.required_param<std::string>("source",
                                  "a V4L2 device path (/dev/video0), a device index (0), or a "
                                  "video file (relative to the pipeline's folder)");
    s.param("width", 96, "output width").unit("px").range(8, 4096);
    s.param("height", 96, "output height").unit("px").range(8, 4096);
    s.param("crop", "center",
            "center: crop the middle to the output's aspect, then resize; none: resize the "
            "whole frame")
        .choices({"center", "none"});
    s.param("capture_width", 0, "cameras: requested capture width (0: the camera's default)")
        .unit("px")
        .range(0, 8192);
    s.param("capture_height", 0, "cameras: requested capture height (0: the camera's default)")
        .unit("px")
        .range(0, 8192);
    s.param("capture_fps", 0.0, "cameras: requested frame rate (0: the camera's default)")
        .unit("Hz")
        .range(0.0, 1000.0);
    s.param("fourcc", "",
            "cameras: requested pixel format, four characters (MJPG for UVC cameras at full "
            "rate, YUYV); empty: the camera's default");
    s.param("timing", "auto",
            "file: the frame at the node's time from the file's timestamps; live: the newest "
            "frame of a capture thread (a file is then paced at its rate on the wall clock); "
            "auto: file for files, live for cameras")
        .choices({"auto", "file", "live"});
    s.param("loop", false, "files: start again at the end (else publishing stops there)");
    s.param("start_time", 0.0, "file timing: the node time of the file's first frame")
        .unit("s")
        .range(0.0, 1e9);
    s.param("at_end", "stop",
            "at the end of a file that does not loop: stop publishing, or end the run "
            "(completed)")
        .choices({"stop", "end_run"});
    s.param("stall_timeout", 1.0,
            "live timing: no new frame for this long counts a stall (reported once per stall)")
        .unit("s")
        .range(0.01, 3600.0);
  }

  void configure() override {
    image_ = output<msgs::Image>("image");
    age_ = output<msgs::Scalar>("frame_age");
    SourceOptions o;
    o.source = param<std::string>("source");
    const bool device =
        !o.source.empty() && (o.source.rfind("/dev/", 0) == 0 ||
                              o.source.find_first_not_of("0123456789") == std::string::npos);
    if (!device) o.source = context().resolve_path("source");
    o.width = param<int>("width");
    o.height = param<int>("height");
    o.crop = param<std::string>("crop") == "none" ? Crop::none : Crop::center;
    o.capture_width = param<int>("capture_width");
    o.capture_height = param<int>("capture_height");
    o.capture_fps = param<double>("capture_fps");
    o.fourcc = param<std::string>("fourcc");
    const std::string exe = capture_executable();
    if (!std::filesystem::exists(exe))
      throw ConfigError("", "the capture process " + exe +
                                " is missing (build the target amflow_camera_capture, or set "
                                "AMFLOW_CAMERA_CAPTURE)");
    try {
      src_ = std::make_unique<CaptureProcess>(exe, o);
    } catch (const SourceError& e) {
      throw ConfigError(e.option(), e.what());
    } catch (const std::exception& e) {
      throw ConfigError("source", e.what());
    }
    const std::string timing = param<std::string>("timing");
    live_ = timing == "live" || (timing == "auto" && !src_->is_file());
    if (!live_ && !src_->is_file())
      throw ConfigError("timing", "timing: file needs a video file; " + src_->description() +
                                      " is a camera (use live or auto)");
    loop_ = param<bool>("loop");
    if (loop_ && !src_->is_file())
      throw ConfigError("loop", "loop applies to files; " + src_->description() + " is a camera");
    end_run_ = param<std::string>("at_end") == "end_run";
    start_ = Time::from_seconds(param<double>("start_time"));
    stall_ = std::chrono::duration<double>(param<double>("stall_timeout"));
    width_ = o.width;
    height_ = o.height;
    const CropRect r =
        o.crop == Crop::center
            ? center_crop(src_->native_width(), src_->native_height(), o.width, o.height)
            : CropRect{0, 0, src_->native_width(), src_->native_height()};
    log().info(src_->description(), ": ", src_->native_width(), "x", src_->native_height(), " at ",
               src_->fps(), " fps (", src_->backend(), src_->is_file() ? "" : ", " + src_->fourcc(),
               "), ", o.crop == Crop::center ? "centre crop " : "whole frame ", r.width, "x",
               r.height, " -> ", o.width, "x", o.height, " RGB8, ", live_ ? "live" : "file",
               " timing");
    if (!live_) have_next_ = src_->read(next_);  // the first frame, decoded at open
  }

  void start() override {
    if (live_) capture_ = std::thread([this] { capture_loop(); });
  }

  void step(Time now) override {
    if (live_)
      step_live(now);
    else
      step_file(now);
  }

  void stop() override {
    quit_ = true;
    if (capture_.joinable()) {
      src_->shutdown();  // a read() waiting for the camera returns
      capture_.join();
    }
    const std::string p = name() + ".";
    set_metric(p + "frames", static_cast<double>(published_));
    set_metric(p + "frames_skipped", static_cast<double>(skipped_));
    set_metric(p + "loops", static_cast<double>(loops_));
    set_metric(p + "end_of_file", ended_ ? 1.0 : 0.0);
    set_metric(p + "read_failures", static_cast<double>(read_failures_.load()));
    set_metric(p + "stopped", stopped_.load() ? 1.0 : 0.0);
    set_metric(p + "stalls", static_cast<double>(stalls_));
    set_metric(p + "frame_age_mean_ms", published_
                                            ? 1e3 * age_sum_ / static_cast<double>(published_)
                                            : std::numeric_limits<double>::quiet_NaN());
    set_metric(p + "frame_age_max_ms",
               published_ ? 1e3 * age_max_ : std::numeric_limits<double>::quiet_NaN());
  }

 private:
  void publish(Time now, Time stamp, const std::vector<std::uint8_t>& rgb) {
    auto m = image_.loan();
    m->stamp = stamp;
    m->width = width_;
    m->height = height_;
    m->channels = 3;
    m->data.assign(rgb.begin(), rgb.end());
    image_.publish(std::move(m));
    const double age = (now - stamp).seconds();
    auto a = age_.loan();
    a->stamp = now;
    a->value = age;
    age_.publish(std::move(a));
    ++published_;
    age_sum_ += age;
    age_max_ = std::max(age_max_, age);
  }

  // File timing: decode forward to the frame shown at `now`; publish it once.
  void step_file(Time now) {
    if (ended_ || now < start_) return;
    const double t = (now - start_).seconds();
    for (;;) {
      while (have_next_ && offset_ + next_.pts <= t) {
        std::swap(cur_, next_);
        have_cur_ = true;
        ++serial_;
        have_next_ = src_->read(next_);
        if (!have_next_) file_end_ = cur_.pts + 1.0 / src_->fps();
      }
      if (have_next_ || t < offset_ + file_end_) break;
      if (!loop_) {
        ended_ = true;
        log().info(src_->description(), ": end of file at ", t, " s after start_time (", published_,
                   " frames published)");
        if (end_run_) end_run("camera " + name() + ": end of " + src_->description());
        return;
      }
      // Loop: the file again from its first frame, which shows at the end of the last one.
      offset_ += file_end_;
      ++loops_;
      if (!src_->rewind() || !(have_next_ = src_->read(next_))) {
        ++read_failures_;
        ended_ = true;
        log().error(src_->description(), ": cannot rewind for the loop; publishing stops");
        return;
      }
    }
    if (!have_cur_ || serial_ == published_serial_) return;
    skipped_ += serial_ - published_serial_ - 1;
    published_serial_ = serial_;
    publish(now, start_ + Time::from_seconds(offset_ + cur_.pts), cur_.rgb);
  }

  // Live timing: the capture thread's newest frame, if new.
  void step_live(Time now) {
    const auto wall = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (shared_serial_ != published_serial_) {
        skipped_ += shared_serial_ - published_serial_ - 1;
        published_serial_ = shared_serial_;
        std::swap(step_frame_, shared_frame_);
        step_captured_ = shared_captured_;
        have_step_frame_ = true;
      } else {
        have_step_frame_ = false;
      }
    }
    if (have_step_frame_) {
      // The frame's arrival on the node's clock: now minus how long ago it came.
      const auto ago = std::chrono::duration_cast<std::chrono::nanoseconds>(wall - step_captured_);
      const Time stamp{std::max<std::int64_t>(0, now.ns - ago.count())};
      publish(now, stamp, step_frame_.rgb);
      last_frame_wall_ = wall;
      in_stall_ = false;
      return;
    }
    if (stopped_ && !stop_reported_) {
      stop_reported_ = true;
      log().error(src_->description(), ": ", stop_reason(), " at t = ", now.seconds(), " s after ",
                  published_, " frames; the node publishes no more images");
      return;
    }
    if (!stopped_ && !in_stall_ && published_ > 0 && wall - last_frame_wall_ > stall_) {
      in_stall_ = true;
      ++stalls_;
      log().warn(src_->description(), ": no new frame for ", stall_.count(), " s (stall ", stalls_,
                 ")");
    }
  }

  std::string stop_reason() {
    std::lock_guard<std::mutex> lock(mutex_);
    return stop_reason_;
  }

  // Reads frames as they come (a file: paced at its timestamps on the wall
  // clock), keeping only the newest for step_live.
  void capture_loop() {
    Frame f;
    auto t0 = std::chrono::steady_clock::now();
    double offset = 0, last_pts = 0;
    int failures = 0;
    while (!quit_) {
      if (!src_->read(f)) {
        if (quit_) return;  // stop(): the process was shut down
        ++read_failures_;
        if (src_->is_file() && loop_ && src_->rewind()) {
          offset += last_pts + 1.0 / src_->fps();
          ++loops_;
          continue;
        }
        if (src_->is_file() || ++failures >= 3) {
          std::lock_guard<std::mutex> lock(mutex_);
          stop_reason_ = src_->is_file() ? "end of file (timing: live)"
                                         : "the camera stopped giving frames (unplugged, or its "
                                           "stream ended)";
          ended_ = src_->is_file();
          stopped_ = true;
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      failures = 0;
      if (src_->is_file()) {
        last_pts = f.pts;
        const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(offset + f.pts));
        while (!quit_ && std::chrono::steady_clock::now() < due)
          std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
              due - std::chrono::steady_clock::now(), std::chrono::milliseconds(20)));
      }
      const auto arrived = std::chrono::steady_clock::now();
      std::lock_guard<std::mutex> lock(mutex_);
      std::swap(shared_frame_, f);
      shared_captured_ = arrived;
      ++shared_serial_;
    }
  }

  Output<msgs::Image> image_;
  Output<msgs::Scalar> age_;
  std::unique_ptr<CaptureProcess> src_;
  bool live_ = false, loop_ = false, end_run_ = false;
  Time start_;
  int width_ = 96, height_ = 96;
  // File timing.
  Frame cur_, next_;
  bool have_cur_ = false, have_next_ = false, ended_ = false;
  double offset_ = 0, file_end_ = std::numeric_limits<double>::infinity();
  std::uint64_t serial_ = 0;
  // Live timing: the capture thread and what it shares (under mutex_).
  std::thread capture_;
  std::atomic<bool> quit_{false}, stopped_{false};
  std::atomic<std::uint64_t> read_failures_{0};
  std::mutex mutex_;
  Frame shared_frame_, step_frame_;
  std::uint64_t shared_serial_ = 0;
  std::chrono::steady_clock::time_point shared_captured_, step_captured_, last_frame_wall_;
  std::string stop_reason_;
  bool have_step_frame_ = false, stop_reported_ = false, in_stall_ = false;
  std::chrono::duration<double> stall_{1.0};
  // Both.
  std::uint64_t published_serial_ = 0, published_ = 0, skipped_ = 0, loops_ = 0, stalls_ = 0;
  double age_sum_ = 0, age_max_ = 0;
};

}  // namespace amflow::camera

AMFLOW_PLUGIN(camera_opencv, "0.1.0", amflow::node_type<amflow::camera::CameraNode>("camera"));
