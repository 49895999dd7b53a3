// FrameSource over OpenCV's VideoCapture: V4L2 for cameras, FFmpeg for files.
#include "amflow/camera/frame_source.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

namespace amflow::camera {
namespace fs = std::filesystem;

namespace {

bool all_digits(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

std::string fourcc_text(double v) {
  const auto c = static_cast<std::uint32_t>(v);
  if (c == 0) return "";
  std::string s;
  for (int i = 0; i < 4; ++i) s += static_cast<char>((c >> (8 * i)) & 0xff);
  return s;
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string fps_text(double f) {
  std::ostringstream o;
  o << f;
  return o.str();
}

/// The /dev/video* devices of this machine, for messages.
std::string video_devices() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/dev", ec))
    if (e.path().filename().string().rfind("video", 0) == 0) names.push_back(e.path().string());
  std::sort(names.begin(), names.end());
  if (names.empty()) return "this machine has no /dev/video* device";
  std::string s = "this machine's video devices: ";
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

}  // namespace

void fit_bgr_frame(const std::uint8_t* src, int src_w, int src_h, std::size_t src_step, Crop crop,
                   int dst_w, int dst_h, std::vector<std::uint8_t>& out) {
  const cv::Mat in(src_h, src_w, CV_8UC3, const_cast<std::uint8_t*>(src), src_step);
  cv::Mat roi = in;
  if (crop == Crop::center) {
    const CropRect r = center_crop(src_w, src_h, dst_w, dst_h);
    roi = in(cv::Rect(r.x, r.y, r.width, r.height));
  }
  out.resize(static_cast<std::size_t>(dst_w) * static_cast<std::size_t>(dst_h) * 3);
  cv::Mat dst(dst_h, dst_w, CV_8UC3, out.data());
  // Resize while still BGR, then swap the channels of the small image (in place).
  if (roi.cols == dst_w && roi.rows == dst_h) {
    cv::cvtColor(roi, dst, cv::COLOR_BGR2RGB);
    return;
  }
  cv::resize(roi, dst, cv::Size(dst_w, dst_h), 0, 0, cv::INTER_AREA);
  cv::cvtColor(dst, dst, cv::COLOR_BGR2RGB);
}

struct FrameSource::Impl {
  SourceOptions opt;
  cv::VideoCapture cap;
  cv::Mat bgr;
  bool file = false;
  std::string path;  // the file or device opened
  std::string desc;
  double fps = 0;
  std::int64_t count_hint = 0;
  std::int64_t next_index = 0;
  bool have_first = false;  // `bgr` holds the first frame, decoded at open, not yet handed out

  void open_camera() {
    const std::string& s = opt.source;
    if (all_digits(s)) {
      const int index = std::stoi(s);
      path = "/dev/video" + s;
      desc = "camera " + s + " (" + path + ")";
      if (!fs::exists(path))
        throw SourceError("source", "camera index " + s + ": " + path + " does not exist (" +
                                        video_devices() + ")");
      cap.open(index, cv::CAP_V4L2);
    } else {
      path = s;
      desc = "camera '" + s + "'";
      if (!fs::exists(path))
        throw SourceError("source",
                          "camera device '" + s + "' does not exist (" + video_devices() + ")");
      cap.open(path, cv::CAP_V4L2);
    }
    if (!cap.isOpened())
      throw SourceError("source", "cannot open " + desc +
                                      " through V4L2: not a capture device, busy in another "
                                      "process, or no permission (group video)");
    // Format first, then size, then rate: V4L2 drivers pick the rate per mode.
    if (!opt.fourcc.empty()) {
      const std::string& f = opt.fourcc;
      cap.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]));
    }
    if (opt.capture_width > 0) cap.set(cv::CAP_PROP_FRAME_WIDTH, opt.capture_width);
    if (opt.capture_height > 0) cap.set(cv::CAP_PROP_FRAME_HEIGHT, opt.capture_height);
    if (opt.capture_fps > 0) cap.set(cv::CAP_PROP_FPS, opt.capture_fps);
  }

  void open_file() {
    path = opt.source;
    desc = "file '" + path + "'";
    if (!fs::exists(path)) throw SourceError("source", "video file '" + path + "' does not exist");
    if (fs::is_directory(path))
      throw SourceError("source", "video file '" + path + "' is a folder");
    const char* cam_opt = opt.capture_width > 0    ? "capture_width"
                          : opt.capture_height > 0 ? "capture_height"
                          : opt.capture_fps > 0    ? "capture_fps"
                          : !opt.fourcc.empty()    ? "fourcc"
                                                   : nullptr;
    if (cam_opt)
      throw SourceError(cam_opt, std::string(cam_opt) +
                                     " applies to cameras only; a file's frames come at its own "
                                     "size and rate (" +
                                     desc + "), and are fitted to width x height");
    cap.open(path, cv::CAP_FFMPEG);
    if (!cap.isOpened())
      throw SourceError("source", "OpenCV (FFmpeg) cannot open " + desc +
                                      " as a video: not a video file, truncated, or a codec this "
                                      "FFmpeg lacks");
    fps = cap.get(cv::CAP_PROP_FPS);
    count_hint = static_cast<std::int64_t>(std::max(0.0, cap.get(cv::CAP_PROP_FRAME_COUNT)));
    if (!(fps > 0 && std::isfinite(fps)) || fps > 10000)
      throw SourceError("source",
                        desc + " announces no usable frame rate (" + fps_text(fps) + " fps)");
  }

  void check_first_frame() {
    if (!cap.read(bgr) || bgr.empty())
      throw SourceError("source", "cannot decode the first frame of " + desc +
                                      (file ? " (corrupt, or no video stream)" : ""));
    if (bgr.type() != CV_8UC3)
      throw SourceError("source", desc + " gives frames of OpenCV type " +
                                      std::to_string(bgr.type()) + ", not 8-bit BGR");
    have_first = true;
  }

  void check_camera_settings() {
    const int w = bgr.cols, h = bgr.rows;
    const std::string modes =
        "; list the modes it offers with `v4l2-ctl -d " + path + " --list-formats-ext`";
    if ((opt.capture_width > 0 && w != opt.capture_width) ||
        (opt.capture_height > 0 && h != opt.capture_height))
      throw SourceError(
          opt.capture_width > 0 && w != opt.capture_width ? "capture_width" : "capture_height",
          desc + " gives " + size_text(w, h) + " frames where capture_width x " +
              "capture_height asked " +
              size_text(opt.capture_width > 0 ? opt.capture_width : w,
                        opt.capture_height > 0 ? opt.capture_height : h) +
              modes);
    if (!opt.fourcc.empty()) {
      const std::string got = fourcc_text(cap.get(cv::CAP_PROP_FOURCC));
      if (got != opt.fourcc)
        throw SourceError("fourcc", desc + " gives pixel format '" + got +
                                        "' where fourcc asked '" + opt.fourcc + "'" + modes);
    }
    fps = cap.get(cv::CAP_PROP_FPS);
    if (opt.capture_fps > 0 && !(std::abs(fps - opt.capture_fps) <= 0.01 * opt.capture_fps))
      throw SourceError("capture_fps", desc + " runs at " + fps_text(fps) +
                                           " fps where capture_fps asked " +
                                           fps_text(opt.capture_fps) + modes);
  }
};

FrameSource::FrameSource(const SourceOptions& o) : impl_(std::make_unique<Impl>()) {
  // OpenCV's own warnings (a failed open, FFmpeg's complaints) would repeat
  // what the SourceError says; keep its errors.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  Impl& m = *impl_;
  m.opt = o;
  if (o.source.empty()) throw SourceError("source", "source is empty: give a device or a file");
  if (o.width < 1 || o.height < 1)
    throw SourceError("width", "the output size " + size_text(o.width, o.height) + " is empty");
  if (!o.fourcc.empty() && o.fourcc.size() != 4)
    throw SourceError("fourcc",
                      "fourcc '" + o.fourcc + "' is not four characters (e.g. MJPG, YUYV)");
  m.file = !(all_digits(o.source) || o.source.rfind("/dev/", 0) == 0);
  if (m.file)
    m.open_file();
  else
    m.open_camera();
  m.check_first_frame();
  if (!m.file) m.check_camera_settings();
}

FrameSource::~FrameSource() = default;

bool FrameSource::is_file() const { return impl_->file; }
int FrameSource::native_width() const { return impl_->bgr.cols; }
int FrameSource::native_height() const { return impl_->bgr.rows; }
double FrameSource::fps() const { return impl_->fps; }
std::int64_t FrameSource::frame_count_hint() const { return impl_->count_hint; }
std::string FrameSource::backend() const { return impl_->cap.getBackendName(); }
std::string FrameSource::fourcc() const {
  return impl_->file ? "" : fourcc_text(impl_->cap.get(cv::CAP_PROP_FOURCC));
}
const std::string& FrameSource::description() const { return impl_->desc; }

bool FrameSource::read(Frame& out) {
  Impl& m = *impl_;
  if (m.have_first) {
    m.have_first = false;
  } else if (!m.cap.read(m.bgr) || m.bgr.empty()) {
    return false;
  }
  if (m.bgr.type() != CV_8UC3) return false;
  out.index = m.next_index++;
  if (m.file) {
    // FFmpeg's presentation time of the frame just decoded, from the stream's
    // start; the frame number over the rate where the container has none.
    const double ms = m.cap.get(cv::CAP_PROP_POS_MSEC);
    const double by_index = static_cast<double>(out.index) / m.fps;
    out.pts = (std::isfinite(ms) && ms >= 0 && (ms > 0 || out.index == 0)) ? ms / 1000.0 : by_index;
  } else {
    out.pts = 0;
  }
  fit_bgr_frame(m.bgr.data, m.bgr.cols, m.bgr.rows, m.bgr.step, m.opt.crop, m.opt.width,
                m.opt.height, out.rgb);
  return true;
}

bool FrameSource::rewind() {
  Impl& m = *impl_;
  if (!m.file) return false;
  m.have_first = false;
  m.cap.release();
  if (!m.cap.open(m.path, cv::CAP_FFMPEG)) return false;
  m.next_index = 0;
  return true;
}

}  // namespace amflow::camera
