// amflow-video-writer: composes and encodes the frames amflow's
// VideoRecorder streams to it (framework/record/src/video_protocol.hpp) into an MP4
// with OpenCV's VideoWriter. A process of its own: see video_protocol.hpp.
//   amflow-video-writer              read the stream on stdin
//   amflow-video-writer --check DIR  exit 0 if an MP4 can be written in DIR
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "../record/src/video_protocol.hpp"

namespace fs = std::filesystem;
namespace vp = amflow::video_protocol;

namespace {

// H.264 where this OpenCV's FFmpeg has an encoder for it (browsers and every
// player), else MPEG-4 part 2.
constexpr const char* kCodecs[] = {"avc1", "mp4v"};

bool open_writer(cv::VideoWriter& w, const fs::path& file, double fps, cv::Size size,
                 std::string& codec) {
  for (const char* c : kCodecs) {
    if (w.open(file.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]),
               fps, size) &&
        w.isOpened()) {
      codec = c;
      return true;
    }
  }
  return false;
}

void read_exact(void* p, std::size_t n) {
  if (n && std::fread(p, 1, n, stdin) != n)
    throw std::runtime_error("the frame stream ended early (amflow stopped?)");
}
template <class T>
T get() {
  T v;
  read_exact(&v, sizeof v);
  return v;
}

struct View {
  int width = 0, height = 0, channels = 0;  // channels 0: no image
  std::vector<std::uint8_t> data;
};
struct Frame {
  double t = 0;
  bool has_status = false, success = false;
  double progress = 0, lateral = 0;
  std::vector<View> views;
};

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, cv::Scalar colour) {
  // A dark outline keeps labels readable over any scene.
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

class Writer {
 public:
  Writer(fs::path file, double fps, int height, std::vector<std::string> labels,
         std::string caption)
      : file_(std::move(file)),
        fps_(fps),
        H_(height),
        labels_(std::move(labels)),
        caption_(std::move(caption)) {}

  // Frames wait until every view has shown an image (the panel widths
  // follow the images' aspect), at most 10 s of them; then the file opens.
  void take(Frame&& f) {
    waiting_.push_back(std::move(f));
    if (!opened_) {
      const Frame& probe = waiting_.back();
      const bool all = std::all_of(probe.views.begin(), probe.views.end(),
                                   [](const View& v) { return v.channels != 0; });
      if (!all && waiting_.size() < static_cast<std::size_t>(10 * fps_) + 1) return;
      open(probe);
    }
    flush();
  }
  void finish() {
    if (!opened_ && !waiting_.empty()) open(waiting_.back());
    flush();
    if (out_.isOpened()) out_.release();
  }

  std::uint64_t frames = 0;
  int width = 0, height = 0;
  std::string codec;

 private:
  void flush() {
    while (!waiting_.empty()) {
      write(waiting_.front());
      waiting_.pop_front();
    }
  }

  void open(const Frame& probe) {
    widths_.clear();
    width = 0;
    for (const View& v : probe.views) {
      int w = H_;  // a view that never showed an image: square
      if (v.channels && v.height > 0)
        w = static_cast<int>(std::lround(H_ * double(v.width) / v.height));
      w += w % 2;  // H.264's 4:2:0 needs even sizes
      widths_.push_back(w);
      width += w;
    }
    bar_ = std::max(44, 2 * (H_ / 14));
    bar_ += bar_ % 2;
    height = H_ + bar_;
    if (!open_writer(out_, file_, fps_, cv::Size(width, height), codec))
      throw std::runtime_error("cannot open " + file_.string() +
                               " for writing with OpenCV's FFmpeg back end (codecs tried: avc1, "
                               "mp4v)");
    opened_ = true;
  }

  void write(const Frame& f) {
    cv::Mat frame(height, width, CV_8UC3, cv::Scalar(24, 24, 24));
    int x = 0;
    cv::Mat panel;
    for (std::size_t i = 0; i < widths_.size(); ++i) {
      cv::Mat dst = frame(cv::Rect(x, bar_, widths_[i], H_));
      const View* v = i < f.views.size() ? &f.views[i] : nullptr;
      if (v && v->channels) {
        const cv::Mat src(v->height, v->width, v->channels == 1 ? CV_8UC1 : CV_8UC3,
                          const_cast<std::uint8_t*>(v->data.data()));
        // Upscaled with visible pixels (what a 96x96 policy input really
        // is), downscaled by area.
        const int interp = dst.cols >= 2 * v->width ? cv::INTER_NEAREST : cv::INTER_AREA;
        cv::resize(src, panel, dst.size(), 0, 0, interp);
        cv::cvtColor(panel, dst, v->channels == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_RGB2BGR);
      } else {
        text(dst, "no image", cv::Point(10, H_ / 2), 0.6, cv::Scalar(160, 160, 160));
      }
      std::string label = i < labels_.size() ? labels_[i] : "";
      if (v && v->channels) label += " " + std::to_string(v->width) + "x" + std::to_string(v->height);
      text(dst, label, cv::Point(8, 20), 0.5, cv::Scalar(255, 255, 255));
      if (i > 0)
        cv::line(frame, cv::Point(x, bar_), cv::Point(x, bar_ + H_), cv::Scalar(0, 0, 0), 2);
      x += widths_[i];
    }
    // Line 1: time, phase, depth, lateral error; line 2: the caption, and
    // the verdict at the right.
    const int l1 = bar_ / 2 - 4, l2 = bar_ - 8;
    std::string line = fmt("t %.2f s", f.t);
    std::string verdict;
    cv::Scalar verdict_colour(200, 200, 200);
    if (f.has_status) {
      line += std::string("  ") + vp::phase(f.success, f.progress) +
              fmt("  depth %+.1f mm", 1e3 * f.progress) +
              fmt("  lateral %.1f mm", 1e3 * f.lateral);
      verdict = f.success ? "INSERTED" : "not inserted";
      if (f.success) verdict_colour = cv::Scalar(80, 220, 80);  // BGR green
    }
    text(frame, line, cv::Point(10, l1), 0.5, cv::Scalar(255, 255, 255));
    text(frame, caption_, cv::Point(10, l2), 0.45, cv::Scalar(180, 180, 180));
    if (!verdict.empty()) {
      int base = 0;
      const cv::Size ts = cv::getTextSize(verdict, cv::FONT_HERSHEY_SIMPLEX, 0.6, 2, &base);
      cv::putText(frame, verdict, cv::Point(width - ts.width - 12, l2), cv::FONT_HERSHEY_SIMPLEX,
                  0.6, verdict_colour, 2, cv::LINE_AA);
    }
    out_.write(frame);
    ++frames;
  }

  fs::path file_;
  double fps_;
  int H_;
  std::vector<std::string> labels_;
  std::string caption_;
  cv::VideoWriter out_;
  bool opened_ = false;
  std::vector<int> widths_;
  int bar_ = 0;
  std::deque<Frame> waiting_;
};

int check(const fs::path& dir) {
  const fs::path probe = dir / ".amflow-video-probe.mp4";
  cv::VideoWriter w;
  std::string codec;
  const bool ok = open_writer(w, probe, 10.0, cv::Size(32, 32), codec);
  if (ok) {
    w.write(cv::Mat(32, 32, CV_8UC3, cv::Scalar(0, 0, 0)));
    w.release();
  }
  std::error_code ec;
  fs::remove(probe, ec);
  if (!ok) {
    std::printf("OpenCV %s cannot write MP4 here (its FFmpeg back end opened neither avc1 nor "
                "mp4v)\n",
                CV_VERSION);
    return 1;
  }
  std::printf("%s\n", codec.c_str());
  return 0;
}

int stream() {
  char magic[sizeof vp::kMagic - 1];
  read_exact(magic, sizeof magic);
  if (std::memcmp(magic, vp::kMagic, sizeof magic) != 0)
    throw std::runtime_error("not an amflow frame stream");
  std::string header;
  for (int c; (c = std::fgetc(stdin)) != EOF && c != '\n';) header.push_back(static_cast<char>(c));
  const auto h = nlohmann::json::parse(header);
  Writer w(h.at("file").get<std::string>(), h.at("fps").get<double>(), h.at("height").get<int>(),
           h.at("labels").get<std::vector<std::string>>(), h.at("caption").get<std::string>());
  double busy = 0;
  for (;;) {
    const auto tag = get<std::uint32_t>();
    if (tag == vp::kEnd) break;
    if (tag != vp::kFrame) throw std::runtime_error("corrupt frame stream");
    Frame f;
    f.t = get<double>();
    f.has_status = get<std::uint8_t>() != 0;
    if (f.has_status) {
      f.success = get<std::uint8_t>() != 0;
      f.progress = get<double>();
      f.lateral = get<double>();
    }
    f.views.resize(get<std::uint32_t>());
    for (View& v : f.views) {
      v.width = get<std::int32_t>();
      v.height = get<std::int32_t>();
      v.channels = get<std::int32_t>();
      if (v.channels != 0 && v.channels != 1 && v.channels != 3)
        throw std::runtime_error("corrupt frame stream (channels)");
      if (v.width <= 0 || v.height <= 0 || v.width > 16384 || v.height > 16384) v.channels = 0;
      v.data.resize(v.channels ? static_cast<std::size_t>(v.width) * v.height * v.channels : 0);
      read_exact(v.data.data(), v.data.size());
    }
    const auto t0 = std::chrono::steady_clock::now();
    w.take(std::move(f));
    busy += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const auto t0 = std::chrono::steady_clock::now();
  w.finish();
  busy += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json r = {{"frames", w.frames}, {"width", w.width},         {"height", w.height},
                      {"codec", w.codec},   {"encode_seconds", busy}};
  std::printf("%s\n", r.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--check") == 0) return check(argv[2]);
  if (argc != 1) {
    std::fprintf(stderr,
                 "usage: amflow-video-writer [--check DIR]\n(started by `amflow run --video`; "
                 "reads amflow's frame stream on stdin)\n");
    return 2;
  }
  try {
    return stream();
  } catch (const std::exception& e) {
    std::printf("%s\n", nlohmann::json{{"error", e.what()}}.dump().c_str());
    return 1;
  }
}
