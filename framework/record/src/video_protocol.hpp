#pragma once
// The stream from amflow's VideoRecorder to its writer process
// (amflow-video-writer, framework/video/). OpenCV lives only in that process:
// libopencv_core needs libGLX, and libGLX in a process makes MuJoCo's GL
// loader take GLX's entry points instead of OSMesa's, so the simulator's
// cameras could no longer render.
//
// Over a Unix stream socket (the writer's stdin), native byte order (both ends
// are the same build):
//   "AMFV1\n", then one JSON line: {file, fps, height, labels: [...], caption}
//   per frame: u32 kFrame, f64 t, u8 has_status [, u8 success, f64 progress,
//              f64 lateral_error], u32 views, per view: i32 width, i32 height,
//              i32 channels (0: no image yet), then width*height*channels bytes
//   u32 kEnd
// The writer answers on its stdout with one JSON line, {frames, width,
// height, codec, encode_seconds} or {error}, and exits 0 (or 1).
#include <cstdint>

namespace amflow::video_protocol {
inline constexpr char kMagic[] = "AMFV1\n";
inline constexpr std::uint32_t kFrame = 0x4d524646;  // "FFRM"
inline constexpr std::uint32_t kEnd = 0x444e4546;    // "FEND"

/// The phase shown for a task status (amflow::task_phase).
inline const char* phase(bool success, double progress) {
  if (success) return "inserted";
  if (progress >= 0.0) return "inserting";
  if (progress >= -0.10) return "aligning";
  return "approach";
}
}  // namespace amflow::video_protocol
