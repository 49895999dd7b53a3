#pragma once
// Video files of known content for the camera tests, written by ffmpeg (an
// independent encoder: the reader is not checked against OpenCV's writer).
// scripts/install_deps.sh all installs it.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

namespace amflow::camera::test_media {

inline std::filesystem::path dir() {
  const auto d = std::filesystem::temp_directory_path() / "amflow-tests" / "camera_media";
  std::filesystem::create_directories(d);
  return d;
}

/// Runs ffmpeg with `args` to make `name` in dir() (once: the file's name
/// carries a hash of the arguments). @throws std::runtime_error if ffmpeg is
/// missing or fails.
inline std::string make(const std::string& name, const std::string& args) {
  const auto p = dir() / (std::to_string(std::hash<std::string>{}(args) % 1000000) + "_" + name);
  if (std::filesystem::exists(p)) return p.string();
  // Tests run in parallel: each process writes its own part and renames it.
  const auto part = dir() / ("part." + std::to_string(::getpid()) + "." + p.filename().string());
  const std::string cmd = "ffmpeg -nostdin -loglevel error -y " + args + " " + part.string();
  if (std::system(cmd.c_str()) != 0 || !std::filesystem::exists(part))
    throw std::runtime_error("ffmpeg failed (scripts/install_deps.sh all installs it): " + cmd);
  std::filesystem::rename(part, p);
  return p.string();
}

/// 320x240, 10 fps, H.264 (yuv420p): 1 s pure red, 1 s pure green, 1 s pure
/// blue, 30 frames in all.
inline std::string colors_mp4() {
  return make("colors.mp4",
              "-f lavfi -i color=c=0xFF0000:s=320x240:r=10:d=1 "
              "-f lavfi -i color=c=0x00FF00:s=320x240:r=10:d=1 "
              "-f lavfi -i color=c=0x0000FF:s=320x240:r=10:d=1 "
              "-filter_complex [0][1][2]concat=n=3:v=1:a=0 -c:v libx264 -pix_fmt yuv420p");
}

/// 352x240, 10 fps, 1 s, MJPEG in AVI (a UVC camera's format): green, with a
/// red band over x < 48 and a blue band over x >= 304 (edges on JPEG's 16 px
/// blocks), so that a centre crop to a square (x from 56 to 296) keeps only
/// the green.
inline std::string bands_avi() {
  return make("bands.avi",
              "-f lavfi -i color=c=0x00FF00:s=352x240:r=10:d=1,"
              "drawbox=x=0:y=0:w=48:h=240:color=0xFF0000:t=fill,"
              "drawbox=x=304:y=0:w=48:h=240:color=0x0000FF:t=fill "
              "-c:v mjpeg -q:v 2");
}

/// 640x480, 30 fps, 2 s of ffmpeg's test pattern, H.264: the benchmark's input.
inline std::string testsrc_640_mp4() {
  return make("testsrc640.mp4",
              "-f lavfi -i testsrc=size=640x480:rate=30 -t 2 -c:v libx264 -pix_fmt yuv420p");
}

/// A uniform grey (128) 10 fps 1 s clip, 160x120, for pipelines that probe pixel values.
inline std::string grey_mp4() {
  return make("grey.mp4",
              "-f lavfi -i color=c=0x808080:s=160x120:r=10:d=1 -c:v libx264 -pix_fmt yuv444p "
              "-qp 0");
}

}  // namespace amflow::camera::test_media
