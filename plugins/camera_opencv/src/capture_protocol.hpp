#pragma once
// The stream between the camera node (plugin, no OpenCV) and its capture
// process, amflow-camera-capture (capture_main.cpp, OpenCV). OpenCV stays
// out of the node's process: its libraries pull in libGLX, and with libGLX
// loaded before the simulator's libraries MuJoCo's gladLoadGL fails and the
// OSMesa cameras cannot render (framework/record/src/video_protocol.hpp; measured
// for this plugin in docs/ros.md, "Camera driver").
//
// The process gets the options on its command line:
//   amflow-camera-capture SOURCE WIDTH HEIGHT CROP(center|none) CAPTURE_WIDTH
//                         CAPTURE_HEIGHT CAPTURE_FPS FOURCC(- for none)
// and one Unix stream socket as its stdin and stdout. Native byte order (both
// ends are the same build). It answers first with
//   u8 1, u8 is_file, i32 native_width, i32 native_height, f64 fps,
//   i64 frame_count_hint, str backend, str fourcc, str description
// or u8 0, str option, str message (a SourceError) and exits 1; str is u32
// length + bytes. Then, per request byte:
//   'N' (next frame) -> u8 ok [, f64 pts, i64 index, u32 bytes, RGB8 bytes]
//   'R' (rewind)     -> u8 ok
// It exits 0 when the socket closes.
#include <cstdint>

namespace amflow::camera::protocol {
inline constexpr char kNext = 'N';
inline constexpr char kRewind = 'R';
/// The executable's file name, beside the plugins' folder (lib/amflow/).
inline constexpr char kExecutable[] = "amflow-camera-capture";
}  // namespace amflow::camera::protocol
