#pragma once
/// @file
/// UMI's demonstrations in: a zarr replay buffer (a directory or its zip),
/// as the Universal Manipulation Interface releases its datasets, read into
/// amflow's demonstrations (dataset.hpp).
///
/// The store (zarr format 2):
///   data/camera0_rgb               uint8 [N, H, W, 3], one JPEG-XL image per chunk
///                                  (codec id "imagecodecs_jpegxl"), or uncompressed / Blosc
///   data/robot0_eef_pos            [N, 3]  m, UMI's world (SLAM map) frame
///   data/robot0_eef_rot_axis_angle [N, 3]  the EE orientation as a rotation vector, rad
///   data/robot0_gripper_width      [N, 1]  m
///   meta/episode_ends              [E]     int, exclusive end index of each episode
/// Arrays: any of float32/64, int8-64, uint8-64 (little endian), C order,
/// compressed with Blosc (any of its codecs), zlib or not at all.
///
/// UMI's conventions kept: its samples are at `source_rate_hz` (60 Hz); the
/// action of a sample is the EE pose and gripper width at that sample (UMI's
/// policy predicts the future poses; the relative representation is made
/// when training, as for amflow's own data); every `every`-th sample is
/// kept (6: 60 Hz to the policy's 10 Hz). Images are resized by area
/// averaging (OpenCV's INTER_AREA, as UMI resizes) to `height` x `width`.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "amflow/policy/dataset.hpp"

namespace amflow::policy {

struct UmiImportOptions {
  double source_rate_hz = 60.0;  ///< UMI's replay buffers are at 60 Hz
  int every = 6;                 ///< keep every N-th sample (60 Hz -> 10 Hz)
  int height = 96, width = 96;   ///< image size written (the policy's input)
  std::string camera = "camera0_rgb";
  int max_episodes = 0;  ///< 0: all
};

/// Reads the store's episodes one at a time and hands each to `sink` as an
/// amflow Demo (seed = the episode's index). @throws std::runtime_error
/// naming the store and the array, chunk or episode: a missing array, arrays
/// of different lengths, episode ends that do not increase or pass the
/// arrays' end, an unsupported dtype or codec, a chunk that does not decode.
/// Returns the file-level info (rates after `every`).
DatasetInfo read_umi_store(const std::string& store, const UmiImportOptions& opts,
                           const std::function<void(Demo&&)>& sink);

/// Imports a store into a new HDF5 dataset at `out` (written under a
/// temporary name and renamed when every episode is in: nothing
/// half-written). Returns the number of demonstrations. @throws
/// std::runtime_error as read_umi_store, or if `out` exists.
std::size_t import_umi(const std::string& store, const std::string& out,
                       const UmiImportOptions& opts);

/// Area-averaging resize of an RGB8 image (each output pixel the mean of the
/// source area it covers, fractional pixels weighted).
std::vector<std::uint8_t> resize_area(const std::uint8_t* src, int h, int w, int out_h,
                                      int out_w);

}  // namespace amflow::policy
