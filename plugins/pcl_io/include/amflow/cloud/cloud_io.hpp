#pragma once
/// @file
/// Point cloud files through PCL: PCD (ASCII, binary, binary_compressed)
/// and PLY (ASCII, binary little and big endian), read and written. The
/// header needs no PCL: only cloud_io.cpp includes it.

#include <Eigen/Core>
#include <filesystem>
#include <vector>

namespace amflow::cloud {

/// A point cloud as amflow uses one: positions, and an intensity per point
/// when the file has one.
struct Cloud {
  std::vector<Eigen::Vector3f> points;  ///< x y z, in the file's units (m for ours)
  std::vector<float> intensity;         ///< empty, or one value per point
};

/// Reads a `.pcd` or `.ply` file (by its extension, case-insensitive). Its
/// x, y and z fields (or PLY vertex properties) become the points, of
/// whatever numeric type they are stored as; a field named `intensity`
/// (PLY also `scalar_intensity`, CloudCompare's name) the intensities. Other
/// fields are ignored. Points with a non-finite coordinate are kept (a
/// caller filters them if it must).
///
/// PCL's parsers trust the sizes in a file, so the parse runs in a child
/// process: a corrupt file that crashes PCL or keeps it reading longer than
/// the time limit (60 s plus 1 s per 10 MB) is an error here, not a crash.
/// @throws std::runtime_error naming the file and what is wrong (missing,
/// unknown extension, PCL's own message, missing x/y/z fields, a crash).
Cloud read_cloud(const std::filesystem::path& path);

/// Writes `cloud` as `.pcd` or `.ply` (by the extension) with float32 x y z
/// and, if `cloud.intensity` is not empty, intensity; `binary` chooses the
/// binary encoding (PCD `binary`, PLY `binary_little_endian`) over ASCII.
/// Atomic: written to a temporary file beside `path`, flushed to disk, then
/// renamed over it, so a reader or a crash never sees half a file.
/// @throws std::runtime_error naming the file and what is wrong (unknown
/// extension, intensity of the wrong length, PCL or the file system failing).
void write_cloud(const std::filesystem::path& path, const Cloud& cloud, bool binary = true);

}  // namespace amflow::cloud
