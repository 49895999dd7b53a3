#pragma once
// What the tests of bags cut off mid-recording share (test_bag_truncated.cpp,
// test_bag_player.cpp): a bag of many chunks as a robot records it, a copy of
// its first bytes, and bag_layout.py's independent account of what such a
// copy keeps (python3-rosbag's index of the whole bag, `rosbag reindex` of
// the copy).

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "amflow/ros_bridge/bag.hpp"
#include "test_support.hpp"

namespace amflow::ros_bridge::test {

/// The first stamp of recording(): a robot's clock, ROS time in ns.
constexpr std::int64_t kRecordingStart = 1700000000123456789LL;

/// Writes samples k = 0 .. n-1 of the recording: the IMU's k (at 200 Hz
/// from kRecordingStart; its angular velocity x is k, so that each sample is
/// told apart) and, every 20th, a scan of 10000 points (10 Hz).
inline void write_samples(BagWriter& w, int n) {
  CloudData scan;
  scan.points.resize(10000);
  for (std::size_t i = 0; i < scan.points.size(); ++i)
    scan.points[i] = {static_cast<float>(i) * 1e-3f,
                      1.0f,
                      2.0f,
                      static_cast<float>(i % 97),
                      static_cast<float>(i) * 1e-5f,
                      static_cast<std::uint8_t>(i % 16)};
  for (int k = 0; k < n; ++k) {
    const std::int64_t t = kRecordingStart + k * 5000000LL;
    w.write("/imu", ImuData{t, {static_cast<double>(k), 0.0, 0.0}, {0.0, 0.0, 9.81}});
    if (k % 20 == 0) {
      scan.stamp_ns = t;
      w.write("/lidar", scan);
    }
  }
}

/// The recording: /imu (800 samples) and /lidar (40 scans) over 4 s, about
/// 10 MB in 11 chunks (rosbag closes a chunk once it holds 768 KiB).
inline void write_recording(const std::filesystem::path& path,
                            BagCompression compression = BagCompression::kNone) {
  BagWriter w(path.string(), {}, compression);
  write_samples(w, 800);
  w.close();
}

/// Copies the first `bytes` of `from` to `to`.
inline void copy_head(const std::filesystem::path& from, const std::filesystem::path& to,
                      std::uintmax_t bytes) {
  std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(to, bytes);
}

/// bag_layout.py's JSON for `whole` cut at `cut` bytes (null on failure,
/// with the output in `why`).
inline nlohmann::json bag_layout(const std::filesystem::path& whole, std::uintmax_t cut,
                                 std::string* why) {
  const Result r = sh(std::string("/usr/bin/python3 ") + AMFLOW_ROS_TEST_DIR + "/bag_layout.py " +
                      whole.string() + " " + std::to_string(cut));
  *why = r.output;
  if (r.rc != 0) return nullptr;
  return nlohmann::json::parse(r.output, nullptr, false);
}

/// A cut of `whole` at about `fraction` of its bytes that falls inside a
/// chunk's data (moved into the next chunk's if it falls in the index
/// records between two), and bag_layout.py's account of it in `layout`
/// (null on failure, with why in `why`).
inline std::uintmax_t cut_inside_a_chunk(const std::filesystem::path& whole, double fraction,
                                         nlohmann::json* layout, std::string* why) {
  auto cut = static_cast<std::uintmax_t>(static_cast<double>(std::filesystem::file_size(whole)) *
                                         fraction);
  *layout = bag_layout(whole, cut, why);
  if (!layout->is_object() || layout->at("cut_chunk").is_number()) return cut;
  for (const auto& c : layout->at("chunks"))
    if (c["data_pos"].get<std::uintmax_t>() > cut) {
      cut = c["data_pos"].get<std::uintmax_t>() + c["data_size"].get<std::uintmax_t>() / 2;
      break;
    }
  *layout = bag_layout(whole, cut, why);
  return cut;
}

/// python3-rosbag and `rosbag` are there ("" if so, else why not).
inline std::string python_rosbag_missing() {
  const Result r =
      sh("/usr/bin/python3 -c 'import rosbag, sensor_msgs.msg' && rosbag help >/dev/null");
  return r.rc == 0 ? "" : r.output;
}

}  // namespace amflow::ros_bridge::test
