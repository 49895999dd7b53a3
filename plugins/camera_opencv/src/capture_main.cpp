// amflow-camera-capture: the camera node's capture process. Opens the camera
// or file with FrameSource (OpenCV) and answers the node's requests on the
// socket that is its stdin and stdout (capture_protocol.hpp).
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <string>

#include "amflow/camera/frame_source.hpp"
#include "capture_protocol.hpp"

using namespace amflow::camera;

namespace {

bool write_all(const void* p, std::size_t n) {
  const auto* c = static_cast<const char*>(p);
  while (n > 0) {
    const ssize_t k = ::write(1, c, n);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    c += k;
    n -= static_cast<std::size_t>(k);
  }
  return true;
}
template <class T>
bool put(const T& v) {
  return write_all(&v, sizeof v);
}
bool put_str(const std::string& s) {
  return put(static_cast<std::uint32_t>(s.size())) && write_all(s.data(), s.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);  // the node gone: a failed write, then exit
  if (argc != 9) {
    std::fprintf(stderr,
                 "usage: %s SOURCE WIDTH HEIGHT CROP CAPTURE_WIDTH CAPTURE_HEIGHT CAPTURE_FPS "
                 "FOURCC\n(started by the camera_opencv plugin's camera node)\n",
                 argv[0]);
    return 2;
  }
  SourceOptions o;
  o.source = argv[1];
  o.width = std::atoi(argv[2]);
  o.height = std::atoi(argv[3]);
  o.crop = std::strcmp(argv[4], "none") == 0 ? Crop::none : Crop::center;
  o.capture_width = std::atoi(argv[5]);
  o.capture_height = std::atoi(argv[6]);
  o.capture_fps = std::atof(argv[7]);
  o.fourcc = std::strcmp(argv[8], "-") == 0 ? "" : argv[8];
  std::unique_ptr<FrameSource> src;
  try {
    src = std::make_unique<FrameSource>(o);
  } catch (const SourceError& e) {
    put(std::uint8_t{0});
    put_str(e.option());
    put_str(e.what());
    return 1;
  } catch (const std::exception& e) {
    put(std::uint8_t{0});
    put_str("source");
    put_str(std::string("OpenCV: ") + e.what());
    return 1;
  }
  if (!(put(std::uint8_t{1}) && put(static_cast<std::uint8_t>(src->is_file())) &&
        put(static_cast<std::int32_t>(src->native_width())) &&
        put(static_cast<std::int32_t>(src->native_height())) && put(src->fps()) &&
        put(static_cast<std::int64_t>(src->frame_count_hint())) && put_str(src->backend()) &&
        put_str(src->fourcc()) && put_str(src->description())))
    return 1;
  Frame f;
  for (;;) {
    char cmd = 0;
    const ssize_t k = ::read(0, &cmd, 1);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return 0;  // the node closed the socket
    bool ok = false;
    if (cmd == protocol::kNext) {
      try {
        ok = src->read(f);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "amflow-camera-capture: %s\n", e.what());
      }
      if (!put(static_cast<std::uint8_t>(ok))) return 1;
      if (ok &&
          !(put(f.pts) && put(static_cast<std::int64_t>(f.index)) &&
            put(static_cast<std::uint32_t>(f.rgb.size())) && write_all(f.rgb.data(), f.rgb.size())))
        return 1;
    } else if (cmd == protocol::kRewind) {
      ok = src->rewind();
      if (!put(static_cast<std::uint8_t>(ok))) return 1;
    } else {
      std::fprintf(stderr, "amflow-camera-capture: unknown request %d\n", cmd);
      return 1;
    }
  }
}
