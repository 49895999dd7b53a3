#pragma once
// The camera node's side of the capture process (capture_protocol.hpp): the
// same interface as FrameSource, with OpenCV in amflow-camera-capture.
#include <sys/types.h>

#include <string>

#include "amflow/camera/frame_source.hpp"

namespace amflow::camera {

/// A FrameSource in its own process.
class CaptureProcess {
 public:
  /// Starts `executable` on `o` and reads its answer. @throws SourceError
  /// (the process's, naming the option) or std::runtime_error if the process
  /// cannot start or dies before answering.
  CaptureProcess(const std::string& executable, const SourceOptions& o);
  ~CaptureProcess();
  CaptureProcess(const CaptureProcess&) = delete;
  CaptureProcess& operator=(const CaptureProcess&) = delete;

  bool is_file() const { return is_file_; }
  int native_width() const { return native_w_; }
  int native_height() const { return native_h_; }
  double fps() const { return fps_; }
  const std::string& backend() const { return backend_; }
  const std::string& fourcc() const { return fourcc_; }
  const std::string& description() const { return description_; }
  /// The next frame; false at a file's end, when a camera gives none, or when
  /// the process is gone (died, or shutdown() was called).
  bool read(Frame& out);
  /// Files: back to the first frame.
  bool rewind();
  /// Unblocks a read() waiting in another thread (it returns false) and ends the process.
  void shutdown();

 private:
  bool recv_all(void* p, std::size_t n);
  template <class T>
  bool get(T& v) {
    return recv_all(&v, sizeof v);
  }
  bool get_str(std::string& s);
  bool send_byte(char c);

  int fd_ = -1;
  pid_t pid_ = -1;
  bool is_file_ = false;
  int native_w_ = 0, native_h_ = 0;
  double fps_ = 0;
  std::string backend_, fourcc_, description_;
};

}  // namespace amflow::camera
