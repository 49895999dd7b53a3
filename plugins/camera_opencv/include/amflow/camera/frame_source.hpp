#pragma once
/// @file
/// Frames from a V4L2/UVC camera or a video file through OpenCV's
/// VideoCapture, cropped and resized to a policy's input, as RGB8. OpenCV
/// stays inside frame_source.cpp (this header does not include it), so that
/// only the code that links this library sees it: the amflow-camera-capture
/// process (capture_main.cpp), never the plugin (see capture_process.hpp).
#include <algorithm>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace amflow::camera {

/// How a frame is fitted to the output size.
enum class Crop {
  center,  ///< centre crop to the output's aspect, then resize (UMI / Diffusion Policy)
  none,    ///< resize the whole frame (the aspect changes if it differs)
};

/// What to open and how the frames are fitted.
struct SourceOptions {
  std::string source;      ///< device path (/dev/video0), device index ("0") or video file
  int capture_width = 0;   ///< cameras: requested capture width (0: the camera's default)
  int capture_height = 0;  ///< cameras: requested capture height (0: the camera's default)
  double capture_fps = 0;  ///< cameras: requested frame rate (0: the camera's default)
  std::string fourcc;      ///< cameras: requested pixel format, e.g. MJPG ("": default)
  int width = 96;          ///< output width, px
  int height = 96;         ///< output height, px
  Crop crop = Crop::center;
};

/// An error about one option: `option` names it (source, capture_width, ...).
class SourceError : public std::runtime_error {
 public:
  SourceError(std::string option, const std::string& what)
      : std::runtime_error(what), option_(std::move(option)) {}
  /// The option (the node's parameter) the error is about.
  const std::string& option() const { return option_; }

 private:
  std::string option_;
};

/// One decoded, fitted frame.
struct Frame {
  double pts = 0;                 ///< seconds from the file's start (files); 0 for cameras
  std::int64_t index = 0;         ///< 0-based frame number since open (or since the last rewind)
  std::vector<std::uint8_t> rgb;  ///< height * width * 3 bytes, RGB8 row-major
};

/// A camera or a video file. Not thread-safe: one reader at a time.
class FrameSource {
 public:
  /// Opens the source and checks it: a device that does not exist or does
  /// not open, a file that is missing or that OpenCV cannot open or decode
  /// (its first frame is decoded here), a capture size, rate or format that
  /// the camera does not give (VideoCapture silently takes another), capture
  /// settings given for a file. @throws SourceError naming the option.
  explicit FrameSource(const SourceOptions& o);
  ~FrameSource();
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  /// True for a file, false for a camera.
  bool is_file() const;
  /// The frames' native size, as decoded (before crop and resize).
  int native_width() const;
  int native_height() const;
  /// Frames per second: the file's (its container's rate) or the camera's.
  double fps() const;
  /// Files: the number of frames the container announces (may be approximate; 0 if unknown).
  std::int64_t frame_count_hint() const;
  /// The capture backend's name (V4L2, FFMPEG, ...).
  std::string backend() const;
  /// The camera's pixel format as four characters ("" for files or if unknown).
  std::string fourcc() const;
  /// What was opened, for messages: "camera '/dev/video0'" or "file '/x/y.mp4'".
  const std::string& description() const;

  /// Decodes the next frame into `out` (its buffer reused). Returns false at
  /// the end of a file or when a camera gives no frame (unplugged, stopped).
  bool read(Frame& out);
  /// Files: back to the first frame (for looping). Returns false if it cannot.
  bool rewind();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Crops (`crop`) and resizes a BGR8 frame of `src_w` x `src_h` (row stride
/// `src_step` bytes) to `dst_w` x `dst_h` RGB8 with INTER_AREA, into `out`
/// (resized to dst_w * dst_h * 3). The pipeline's preprocessing, exposed for
/// tests and benchmarks.
void fit_bgr_frame(const std::uint8_t* src, int src_w, int src_h, std::size_t src_step, Crop crop,
                   int dst_w, int dst_h, std::vector<std::uint8_t>& out);

/// The centre crop of a `src_w` x `src_h` frame to the aspect of `dst_w` x
/// `dst_h`: {x, y, width, height}. Header-only (no OpenCV): the node uses it too.
struct CropRect {
  int x = 0, y = 0, width = 0, height = 0;
};
inline CropRect center_crop(int src_w, int src_h, int dst_w, int dst_h) {
  // Compare aspects exactly in integers: src_w / src_h against dst_w / dst_h.
  const auto sw = static_cast<std::int64_t>(src_w), sh = static_cast<std::int64_t>(src_h);
  const auto dw = static_cast<std::int64_t>(dst_w), dh = static_cast<std::int64_t>(dst_h);
  CropRect r{0, 0, src_w, src_h};
  if (sw * dh > dw * sh) {  // wider than the output: crop the sides
    r.width = static_cast<int>(std::max<std::int64_t>(1, (sh * dw + dh / 2) / dh));
    r.x = (src_w - r.width) / 2;
  } else if (sw * dh < dw * sh) {  // taller: crop top and bottom
    r.height = static_cast<int>(std::max<std::int64_t>(1, (sw * dh + dw / 2) / dw));
    r.y = (src_h - r.height) / 2;
  }
  return r;
}

}  // namespace amflow::camera
