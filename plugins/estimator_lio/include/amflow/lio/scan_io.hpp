#pragma once
/// @file
/// Reading LiDAR scans from files (the real scans of the tests and
/// benchmarks, and whatever a user hands us): binary little-endian PLY.

#include <Eigen/Core>
#include <filesystem>
#include <vector>

namespace amflow::lio {

/// Reads the vertices of a binary little-endian PLY whose vertex properties
/// are all `float`, the first three being x y z (further float properties,
/// intensity say, are skipped). Units as in the file (m for our scans).
/// @throws std::runtime_error naming the file and what is wrong.
std::vector<Eigen::Vector3f> read_ply(const std::filesystem::path& path);

}  // namespace amflow::lio
