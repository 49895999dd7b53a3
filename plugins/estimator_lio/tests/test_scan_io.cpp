// The PLY scan reader (amflow/lio/scan_io.hpp): the points of a file written
// here byte by byte, and a located error for each malformed header the
// fuzzer (fuzz/targets/fuzz_ply.cpp) produced or could.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "amflow/lio/scan_io.hpp"

using amflow::lio::read_ply;
namespace fs = std::filesystem;

namespace {

fs::path write(const std::string& name, const std::string& header, const std::vector<float>& v) {
  const fs::path p = fs::temp_directory_path() / ("amflow_test_scan_io_" + name + ".ply");
  std::ofstream f(p, std::ios::binary);
  f << header;
  f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
  return p;
}

bool matches(const std::string& text, const std::string& re) {
  return std::regex_search(text, std::regex(re));
}

const std::string kHead = "ply\nformat binary_little_endian 1.0\ncomment c\n";

std::string error_of(const fs::path& p) {
  try {
    read_ply(p);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(ScanIo, ReadsXyzAndSkipsFurtherFloatProperties) {
  const auto p = write("ok",
                       kHead +
                           "element vertex 2\nproperty float x\nproperty float y\n"
                           "property float z\nproperty float intensity\nend_header\n",
                       {1, 2, 3, 9, -4, 5.5f, 6, 9});
  const auto pts = read_ply(p);
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(pts[1], Eigen::Vector3f(-4, 5.5f, 6));
}

TEST(ScanIo, RejectsANonNumericVertexCountWithItsLine) {
  // The test's old reader let std::stoul's std::invalid_argument escape.
  const auto p = write("count", kHead + "element vertex 3x\nproperty float x\nend_header\n", {});
  EXPECT_PRED2(matches, error_of(p),
               (".*\\.ply:4: vertex count '3x' is not a "
                "non-negative integer"));
}

TEST(ScanIo, RejectsACountLargerThanTheFileBeforeAllocating) {
  const auto p = write("huge",
                       kHead +
                           "element vertex 18446744073709551615\nproperty float x\n"
                           "property float y\nproperty float z\nend_header\n",
                       {1, 2, 3});
  EXPECT_PRED2(matches, error_of(p),
               (".*truncated: 18446744073709551615 vertices of 12 "
                "bytes need more than the 12 bytes.*"));
}

TEST(ScanIo, RejectsOtherFormatsPropertiesAndAMissingEndHeader) {
  EXPECT_PRED2(matches, error_of(write("ascii", "ply\nformat ascii 1.0\nend_header\n", {})),
               (".*:2: format 'ascii' not supported; expected "
                "binary_little_endian"));
  EXPECT_PRED2(matches,
               error_of(write("double", kHead + "element vertex 1\nproperty double x\n", {})),
               (".*:5: property 'x' is double; only float is supported"));
  EXPECT_PRED2(matches,
               error_of(write("order", kHead + "element vertex 1\nproperty float y\n", {})),
               (".*:5: property 'y': the first three must be x y z"));
  EXPECT_PRED2(matches,
               error_of(write("noend", kHead + "element vertex 1\nproperty float x\n", {})),
               (".*: no end_header"));
  EXPECT_PRED2(matches, error_of(write("notply", "PK\x03\x04", {})),
               (".*:1: not a PLY file \\(no 'ply' first line\\)"));
}
