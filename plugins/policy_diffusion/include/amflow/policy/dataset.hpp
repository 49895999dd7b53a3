#pragma once
/// @file
/// Demonstration datasets in HDF5 with a robomimic-like layout (documented in
/// docs/policy.md, readable from Python with h5py):
///
///   /data                       attrs: format ("amflow.demos"), format_version (1),
///                                      num_demos, total (samples), env, obs_rate_hz,
///                                      action_rate_hz, frames, action_layout
///   /data/demo_<i>              attrs: num_samples, seed, success, hole_center (3)
///   /data/demo_<i>/obs/camera0_rgb    uint8   [T, H, W, 3]  top row first
///   /data/demo_<i>/obs/eef_pos        float32 [T, 3]   world_p_ee, m
///   /data/demo_<i>/obs/eef_rot6d      float32 [T, 6]   first two columns of world_R_ee
///   /data/demo_<i>/obs/gripper_width  float32 [T, 1]   m
///   /data/demo_<i>/obs/timestamp      float64 [T]      s since the start of the demo
///   /data/demo_<i>/actions            float32 [T, 10]  commanded world_T_ee at the same
///                                                     instants: pos (3), rot6d (6), width (1)
///
/// Everything is absolute (world frame); the UMI relative representation is
/// computed when training (amflow/policy/representation.hpp).

#include <cstdint>
#include <string>
#include <vector>

namespace amflow::policy {

/// One demonstration, T samples at the dataset's rate.
struct Demo {
  int height = 0, width = 0;         ///< image size, pixels
  std::vector<std::uint8_t> rgb;     ///< T * height * width * 3
  std::vector<float> eef_pos;        ///< T * 3
  std::vector<float> eef_rot6d;      ///< T * 6
  std::vector<float> gripper_width;  ///< T
  std::vector<double> timestamp;     ///< T
  std::vector<float> actions;        ///< T * 10
  std::uint64_t seed = 0;            ///< run seed that produced it
  bool success = false;
  double hole_center[3] = {0, 0, 0};  ///< world, m (for analysis only; never an input)
  std::size_t size() const { return gripper_width.size(); }
  /// Throws std::invalid_argument naming the first inconsistent array.
  void check() const;
};

/// File-level attributes.
struct DatasetInfo {
  std::string env = "amflow handheld UMI, world indoor";
  double obs_rate_hz = 10.0;
  double action_rate_hz = 10.0;
};

inline constexpr int kActionDim = 10;

/// How to read a file that is not amflow's (robomimic's layout).
struct ReadOptions {
  /// The camera's dataset under obs/; empty: camera0_rgb, else the one
  /// [T, H, W, 3] dataset there (several: an error naming them).
  std::string image_key;
};  ///< pos (3), rot6d (6), gripper width (1)

/// Appends `demo` to the HDF5 file at `path` as the next /data/demo_<i>
/// (creates the file if needed) and updates /data's counters; returns the
/// group's name. Crash safe: a process killed during the append leaves an
/// undo journal (PATH.undo) with which the next append_demo or read_demos
/// restores the file as it was before (docs/policy.md). @throws
/// std::runtime_error naming the file (and the object) on an HDF5 error, if
/// `info`'s rates differ from the file's, or if another process is appending.
std::string append_demo(const std::string& path, const Demo& demo, const DatasetInfo& info = {});

/// Reads every demo of the file, in index order, after rolling back an
/// interrupted append. The file is read first in a child process, since
/// libhdf5 1.10 can crash on a corrupt file. @throws std::runtime_error
/// naming the file and the missing or malformed object, or the crash.
std::vector<Demo> read_demos(const std::string& path, DatasetInfo* info = nullptr,
                             const ReadOptions& opts = {});

}  // namespace amflow::policy
