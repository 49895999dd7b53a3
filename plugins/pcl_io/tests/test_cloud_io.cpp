// The cloud reader and writer (amflow/cloud/cloud_io.hpp): files written by
// hand here (an independent source: ASCII PCD and PLY, binary PLY byte by
// byte) read as what they say; every format written and read back; and a
// clear error, never a crash, for missing, truncated and corrupt files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "amflow/cloud/cloud_io.hpp"

using amflow::cloud::Cloud;
using amflow::cloud::read_cloud;
using amflow::cloud::write_cloud;
namespace fs = std::filesystem;

namespace {

fs::path dir() {
  static const fs::path d = [] {
    const fs::path p =
        fs::temp_directory_path() / ("amflow_test_cloud_io_" + std::to_string(getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

fs::path write_text(const std::string& name, const std::string& bytes) {
  const fs::path p = dir() / name;
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << bytes;
  return p;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::string error_of(const fs::path& p) {
  try {
    read_cloud(p);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

bool matches(const std::string& text, const std::string& re) {
  return std::regex_search(text, std::regex(re));
}

Cloud sample(bool intensity) {
  Cloud c;
  c.points = {{1, 2, 3}, {-1.5f, 0, 2.25f}, {1e-7f, -3e4f, 123.456f}, {0.1f, 0.2f, 0.3f}};
  if (intensity) c.intensity = {0.5f, 255, 0, 17.25f};
  return c;
}

void expect_same(const Cloud& a, const Cloud& b) {
  ASSERT_EQ(a.points.size(), b.points.size());
  ASSERT_EQ(a.intensity.size(), b.intensity.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_EQ(a.points[i], b.points[i]) << "point " << i;
    if (!a.intensity.empty()) {
      EXPECT_EQ(a.intensity[i], b.intensity[i]) << "point " << i;
    }
  }
}

const std::string kAsciiPcd =
    "# .PCD v0.7 - Point Cloud Data file format\n"
    "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
    "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
    "1 2 3 0.5\n-1 0 2 1\n0.25 4 -2 0\n";

}  // namespace

TEST(CloudIo, ReadsAHandWrittenAsciiPcd) {
  const Cloud c = read_cloud(write_text("hand.pcd", kAsciiPcd));
  ASSERT_EQ(c.points.size(), 3u);
  ASSERT_EQ(c.intensity.size(), 3u);
  EXPECT_EQ(c.points[1], Eigen::Vector3f(-1, 0, 2));
  EXPECT_EQ(c.points[2], Eigen::Vector3f(0.25f, 4, -2));
  EXPECT_EQ(c.intensity[0], 0.5f);
}

TEST(CloudIo, ReadsDoubleCoordinatesOfAnOrganizedPcdAndNoIntensity) {
  // 2 x 2, x y z as float64, an rgb field that is not intensity, a NaN point.
  const Cloud c = read_cloud(write_text(
      "organized.PCD",
      "VERSION 0.7\nFIELDS x y z rgb\nSIZE 8 8 8 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\n"
      "HEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
      "1 2 3 255\nnan nan nan 0\n-1.5 0 2 65280\n4 5 6 16711680\n"));
  ASSERT_EQ(c.points.size(), 4u);
  EXPECT_TRUE(c.intensity.empty());
  EXPECT_EQ(c.points[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_TRUE(std::isnan(c.points[1].x()));
  EXPECT_EQ(c.points[3], Eigen::Vector3f(4, 5, 6));
}

TEST(CloudIo, ReadsHandWrittenAsciiAndBinaryPly) {
  const std::string head =
      "element vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nproperty float scalar_intensity\nend_header\n";
  const Cloud a = read_cloud(
      write_text("hand_ascii.ply", "ply\nformat ascii 1.0\n" + head + "1 2 3 4\n5 6 7 8\n"));
  const float v[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  const Cloud b = read_cloud(
      write_text("hand_binary.ply", "ply\nformat binary_little_endian 1.0\ncomment c\n" + head +
                                        std::string(reinterpret_cast<const char*>(v), sizeof v)));
  for (const Cloud* c : {&a, &b}) {
    ASSERT_EQ(c->points.size(), 2u);
    ASSERT_EQ(c->intensity.size(), 2u);  // scalar_intensity (CloudCompare's name)
    EXPECT_EQ(c->points[1], Eigen::Vector3f(5, 6, 7));
    EXPECT_EQ(c->intensity[1], 8.0f);
  }
}

TEST(CloudIo, WritesAndReadsBackEveryFormat) {
  for (const char* ext : {".pcd", ".ply"})
    for (bool binary : {true, false})
      for (bool intensity : {true, false}) {
        SCOPED_TRACE(std::string(ext) + (binary ? " binary" : " ascii") +
                     (intensity ? " with intensity" : ""));
        const fs::path p = dir() / (std::string("rt") + (binary ? "_bin" : "_ascii") + ext);
        const Cloud c = sample(intensity);
        write_cloud(p, c, binary);
        expect_same(c, read_cloud(p));
        const std::string text = read_bytes(p);
        const char* marker = std::string(ext) == ".pcd"
                                 ? (binary ? "DATA binary" : "DATA ascii")
                                 : (binary ? "format binary_little_endian" : "format ascii");
        EXPECT_NE(text.find(marker), std::string::npos);
      }
}

TEST(CloudIo, BinaryPcdIsTheLayoutOfTheSpecification) {
  // Checked against the format itself, not our reader: the header, then
  // x y z intensity as float32 little-endian, point after point.
  const fs::path p = dir() / "layout.pcd";
  const Cloud c = sample(true);
  write_cloud(p, c);
  const std::string b = read_bytes(p);
  EXPECT_NE(b.find("FIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\n"), std::string::npos);
  EXPECT_NE(b.find("POINTS 4\n"), std::string::npos);
  const auto data = b.find("DATA binary\n");
  ASSERT_NE(data, std::string::npos);
  // (PCL pads a binary PCD with zeros to whole pages; readers ignore them.)
  ASSERT_GE(b.size(), data + 12 + 4 * 16);
  float f[4];
  std::memcpy(f, b.data() + data + 12 + 2 * 16, sizeof f);
  EXPECT_EQ(Eigen::Vector3f(f[0], f[1], f[2]), c.points[2]);
  EXPECT_EQ(f[3], c.intensity[2]);
}

TEST(CloudIo, WritingReplacesTheFileWholeAndLeavesNoTemporary) {
  const fs::path p = dir() / "atomic" / "map.pcd";
  fs::create_directories(p.parent_path());
  write_cloud(p, sample(false));
  Cloud big;
  big.points.assign(10000, Eigen::Vector3f(1, 2, 3));
  write_cloud(p, big);
  EXPECT_EQ(read_cloud(p).points.size(), 10000u);
  int files = 0;
  for (const auto& e : fs::directory_iterator(p.parent_path())) {
    ++files;
    EXPECT_EQ(e.path().filename(), "map.pcd");
  }
  EXPECT_EQ(files, 1);
}

TEST(CloudIo, WriteErrorsNameTheFile) {
  try {
    write_cloud(dir() / "x.xyz", sample(false));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(matches(e.what(), "x\\.xyz.*unknown extension '\\.xyz'")) << e.what();
  }
  Cloud bad = sample(false);
  bad.intensity = {1};
  try {
    write_cloud(dir() / "bad.pcd", bad);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(matches(e.what(), "bad\\.pcd.*1 intensities for 4 points")) << e.what();
  }
  try {
    write_cloud(dir() / "no_such_folder" / "m.pcd", sample(false));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(matches(e.what(), "no_such_folder/m\\.pcd'.*PCL could not write")) << e.what();
  }
}

TEST(CloudIo, ReadErrorsNameTheFileAndTheCause) {
  EXPECT_TRUE(matches(error_of(dir() / "missing.pcd"),
                      "cloud '.*missing\\.pcd': cannot read it: No such file"));
  EXPECT_TRUE(matches(error_of(write_text("scan.las", "x")), "scan\\.las.*unknown extension"));
  // PCL 1.13's PCDReader::read dies of SIGSEGV on an empty file (found
  // here; gdb shows the crash inside it): the child's crash is the error.
  const std::string empty = error_of(write_text("empty.pcd", ""));
  EXPECT_TRUE(matches(empty, "empty\\.pcd': PCL (could not read|crashed reading) it")) << empty;
  // No x y z fields.
  const std::string e = error_of(
      write_text("normals.pcd",
                 "VERSION 0.7\nFIELDS normal_x normal_y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\n"
                 "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2\n"));
  EXPECT_TRUE(matches(e, "normals\\.pcd': no x, y and z fields \\(fields: normal_x normal_y\\)"))
      << e;
  // Not a PLY at all, and a PLY with a non-numeric count.
  EXPECT_TRUE(matches(error_of(write_text("text.ply", "hello\n")), "text\\.ply': PCL could not"));
  EXPECT_TRUE(matches(error_of(write_text("count.ply",
                                          "ply\nformat ascii 1.0\nelement vertex x3\n"
                                          "property float x\nend_header\n")),
                      "count\\.ply': PCL could not read it \\(PCL: .*invalid element"));
}

TEST(CloudIo, TruncatedAndCorruptBinaryFilesAreErrorsNotCrashes) {
  // A valid binary map, then every way of cutting it and lying in its header.
  const fs::path good = dir() / "good.pcd";
  Cloud c;
  for (int i = 0; i < 1000; ++i) c.points.emplace_back(static_cast<float>(i), 1, 2);
  write_cloud(good, c);
  const std::string b = read_bytes(good);
  const auto data = b.find("DATA binary\n") + 12;
  for (std::size_t cut : {data - 5, data, data + 100, data + 12 * 999}) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    const std::string e = error_of(write_text("cut.pcd", b.substr(0, cut)));
    EXPECT_TRUE(matches(e, "cut\\.pcd': ")) << e;
  }
  std::string lie = b;
  lie.replace(lie.find("POINTS 1000"), 11, "POINTS 9000");
  lie.replace(lie.find("WIDTH 1000"), 10, "WIDTH 9000");
  const std::string e = error_of(write_text("lie.pcd", lie));
  EXPECT_TRUE(matches(e, "lie\\.pcd': ")) << e;
  // The same for a binary PLY whose vertex count exceeds its data.
  const fs::path gp = dir() / "good.ply";
  write_cloud(gp, c);
  std::string ply = read_bytes(gp);
  ply.replace(ply.find("element vertex 1000"), 19, "element vertex 9999");
  const std::string ep = error_of(write_text("lie.ply", ply));
  EXPECT_TRUE(matches(ep, "lie\\.ply': ")) << ep;
}
