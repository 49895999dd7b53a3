#pragma once
/// @file
/// The episode video (`amflow run --video`): the image outputs a pipeline's
/// `video:` section names, side by side, with the task's time, phase and
/// success overlaid, written as an MP4 through OpenCV's VideoWriter.
///
/// Frames sit on a fixed grid of sim time (`fps`): each one shows the latest
/// image of every view at that time, so views of different rates stay in
/// step and the video plays at real time. Taps receive the messages on the
/// publishing node's thread and only keep references; a writer thread
/// composes and encodes. In sim mode a full queue makes the publisher wait
/// (every frame is kept, sim time does not care); in realtime mode the
/// frame is dropped and counted instead.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/ports_impl.hpp"

namespace amflow {

struct VideoStats {
  std::uint64_t frames = 0;   ///< written
  std::uint64_t dropped = 0;  ///< realtime mode: the writer was behind
  int width = 0, height = 0;  ///< of a frame, px
  std::string codec;          ///< "avc1" (H.264) or "mp4v" (MPEG-4 part 2)
  double encode_seconds = 0;  ///< on the writer thread (composition + encoding)
};

/// The phase shown for a task status: "approach" (the tool tip more than
/// 10 cm in front of the target's face), "aligning", "inserting" (past the
/// face), "inserted" (success latched).
const char* task_phase(bool success, double progress);

class VideoRecorder {
 public:
  /// `file` is written as `file`.part and renamed when finish() succeeds, so
  /// that a run killed mid-way leaves no unplayable file under the final
  /// name. `caption`: the bottom line (pipeline, seed).
  VideoRecorder(const ResolvedVideo& spec, std::filesystem::path file, std::string caption,
                bool realtime);
  ~VideoRecorder();
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;

  /// The input to connect to view `i` of the spec (an Image output).
  InputPortImpl& view_input(std::size_t i);
  /// The input for the overlay's TaskStatus output.
  InputPortImpl& status_input();
  /// Emits the frames due up to `end` (the run's end time), flushes the
  /// writer and closes the file. @throws std::runtime_error if no encoder
  /// could open the file or writing failed (the .part file is removed).
  VideoStats finish(Time end);

  /// "" if this machine's OpenCV can write MP4 (tries a tiny file in
  /// `dir`), otherwise why not.
  static std::string check_encoder(const std::filesystem::path& dir);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amflow
