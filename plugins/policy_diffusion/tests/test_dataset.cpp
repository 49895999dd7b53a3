// The HDF5 demonstration dataset: round trip, counters, located errors.
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <regex>

#include "amflow/policy/dataset.hpp"

using namespace amflow::policy;
namespace fs = std::filesystem;

namespace {
fs::path temp(const std::string& name) {
  const auto d = fs::temp_directory_path() / "amflow-tests" / "policy_dataset";
  fs::create_directories(d);
  const auto p = d / name;
  fs::remove(p);
  return p;
}

Demo make_demo(int T, int h, int w, std::uint64_t seed) {
  Demo d;
  d.height = h;
  d.width = w;
  d.seed = seed;
  d.success = seed % 2 == 0;
  d.hole_center[0] = 1.2;
  d.hole_center[1] = 0.1 * static_cast<double>(seed);
  for (int k = 0; k < T * h * w * 3; ++k)
    d.rgb.push_back(static_cast<std::uint8_t>((k * 7 + seed) % 251));
  for (int k = 0; k < T; ++k) {
    for (int i = 0; i < 3; ++i) d.eef_pos.push_back(0.1f * k + i);
    for (int i = 0; i < 6; ++i) d.eef_rot6d.push_back(0.01f * k - i);
    d.gripper_width.push_back(0.02f + 0.0001f * k);
    d.timestamp.push_back(0.1 * k);
    for (int i = 0; i < kActionDim; ++i) d.actions.push_back(0.5f * k + 0.25f * i);
  }
  return d;
}
}  // namespace

TEST(DemoDataset, AppendThenReadGivesTheSameDemos) {
  const auto path = temp("roundtrip.h5").string();
  const Demo a = make_demo(7, 6, 5, 3), b = make_demo(4, 6, 5, 4);
  EXPECT_EQ(append_demo(path, a), "demo_0");
  EXPECT_EQ(append_demo(path, b), "demo_1");
  DatasetInfo info;
  const auto demos = read_demos(path, &info);
  ASSERT_EQ(demos.size(), 2u);
  EXPECT_DOUBLE_EQ(info.obs_rate_hz, 10.0);
  for (std::size_t i = 0; i < 2; ++i) {
    const Demo& want = i == 0 ? a : b;
    const Demo& got = demos[i];
    EXPECT_EQ(got.height, 6);
    EXPECT_EQ(got.width, 5);
    EXPECT_EQ(got.rgb, want.rgb);
    EXPECT_EQ(got.eef_pos, want.eef_pos);
    EXPECT_EQ(got.eef_rot6d, want.eef_rot6d);
    EXPECT_EQ(got.gripper_width, want.gripper_width);
    EXPECT_EQ(got.timestamp, want.timestamp);
    EXPECT_EQ(got.actions, want.actions);
    EXPECT_EQ(got.seed, want.seed);
    EXPECT_EQ(got.success, want.success);
    EXPECT_DOUBLE_EQ(got.hole_center[1], want.hole_center[1]);
  }
}

TEST(DemoDataset, LayoutIsRobomimicLike) {
  // Read with the plain HDF5 API, as h5py would: the paths and shapes of docs/policy.md.
  const auto path = temp("layout.h5").string();
  append_demo(path, make_demo(3, 4, 4, 1));
  append_demo(path, make_demo(2, 4, 4, 2));
  H5::H5File f(path, H5F_ACC_RDONLY);
  const H5::Group data = f.openGroup("data");
  std::int64_t total = 0, n = 0;
  data.openAttribute("total").read(H5::PredType::NATIVE_INT64, &total);
  data.openAttribute("num_demos").read(H5::PredType::NATIVE_INT64, &n);
  EXPECT_EQ(total, 5);
  EXPECT_EQ(n, 2);
  hsize_t dims[4];
  f.openDataSet("/data/demo_0/obs/camera0_rgb").getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 3u);
  EXPECT_EQ(dims[3], 3u);
  f.openDataSet("/data/demo_1/actions").getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 2u);
  EXPECT_EQ(dims[1], 10u);
  f.openDataSet("/data/demo_1/obs/eef_pos").getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[1], 3u);
  f.openDataSet("/data/demo_1/obs/gripper_width").getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[1], 1u);
  f.openDataSet("/data/demo_1/obs/eef_rot6d").getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[1], 6u);
}

TEST(DemoDataset, MissingFileIsNamed) {
  try {
    read_demos("/nonexistent/demos.h5");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(
        std::regex_search(e.what(), std::regex("dataset '/nonexistent/demos.h5' does not exist")))
        << e.what();
  }
}

TEST(DemoDataset, MissingArrayIsNamedWithItsPath) {
  const auto path = temp("broken.h5").string();
  append_demo(path, make_demo(3, 4, 4, 1));
  {
    H5::H5File f(path, H5F_ACC_RDWR);
    f.unlink("/data/demo_0/obs/eef_pos");
  }
  try {
    read_demos(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(
        e.what(), std::regex("dataset '.*broken.h5': missing dataset /data/demo_0/obs/eef_pos")))
        << e.what();
  }
}

TEST(DemoDataset, InconsistentDemoIsRejectedBeforeWriting) {
  Demo d = make_demo(3, 4, 4, 1);
  d.actions.pop_back();
  const auto path = temp("never.h5");
  EXPECT_THROW(append_demo(path.string(), d), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path));
}

TEST(DemoDataset, RateMismatchWithTheFileIsAnError) {
  const auto path = temp("rates.h5").string();
  append_demo(path, make_demo(2, 4, 4, 1));
  DatasetInfo other;
  other.obs_rate_hz = other.action_rate_hz = 20.0;
  try {
    append_demo(path, make_demo(2, 4, 4, 2), other);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(
        e.what(), std::regex("obs_rate_hz is 10.0+ Hz but this demo's is 20.0+ Hz")))
        << e.what();
  }
}

namespace {
std::string read_error(const std::string& path) {
  try {
    read_demos(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

// Claims of a malformed or foreign file (what fuzz/targets/fuzz_demos.cpp
// feeds the reader): each is a located runtime_error, before any allocation
// the claim would size.
TEST(DemoDataset, NegativeOrExcessiveDemoCountIsAnError) {
  const auto path = temp("count.h5").string();
  append_demo(path, make_demo(2, 2, 2, 1));
  for (std::int64_t n : {std::int64_t{-1}, std::int64_t{1} << 40}) {
    {
      H5::H5File f(path, H5F_ACC_RDWR);
      f.openGroup("data").openAttribute("num_demos").write(H5::PredType::NATIVE_INT64, &n);
    }
    // reserve() of the count threw std::length_error before.
    EXPECT_TRUE(std::regex_search(
        read_error(path),
        std::regex("count.h5': /data has num_demos = " + std::to_string(n) + " but 1 members")))
        << read_error(path);
  }
}

TEST(DemoDataset, ExtentLargerThanTheFileCanHoldIsAnError) {
  const auto path = temp("extent.h5").string();
  append_demo(path, make_demo(2, 2, 2, 1));
  {
    // 2^40 samples, never written: a few bytes of header, 4 TB if read.
    H5::H5File f(path, H5F_ACC_RDWR);
    f.unlink("/data/demo_0/obs/gripper_width");
    const hsize_t dims[2] = {hsize_t{1} << 40, 1};
    const hsize_t chunk[2] = {1024, 1};
    H5::DSetCreatPropList plist;
    plist.setChunk(2, chunk);
    f.openGroup("/data/demo_0/obs")
        .createDataSet("gripper_width", H5::PredType::NATIVE_FLOAT, H5::DataSpace(2, dims), plist);
  }
  EXPECT_TRUE(std::regex_search(
      read_error(path),
      std::regex("dataset /data/demo_0/obs/gripper_width declares \\[1099511627776, 1\\] "
                 "elements, more than the file can hold")))
      << read_error(path);
}

TEST(DemoDataset, ImageSizeBeyondIntIsAnError) {
  const auto path = temp("image.h5").string();
  append_demo(path, make_demo(2, 2, 2, 1));
  {
    H5::H5File f(path, H5F_ACC_RDWR);
    f.unlink("/data/demo_0/obs/camera0_rgb");
    const hsize_t dims[4] = {2, hsize_t{1} << 32, 1, 3};  // int(2^32) was 0
    const hsize_t chunk[4] = {1, 1, 1, 3};
    H5::DSetCreatPropList plist;
    plist.setChunk(4, chunk);
    f.openGroup("/data/demo_0/obs")
        .createDataSet("camera0_rgb", H5::PredType::NATIVE_UINT8, H5::DataSpace(4, dims), plist);
  }
  EXPECT_TRUE(std::regex_search(read_error(path),
                                std::regex("camera0_rgb has an image size of 4294967296x1; "
                                           "expected 1 to 65535 pixels each way")))
      << read_error(path);
}

// Files on which libhdf5 1.10.8 itself misbehaves (found by fuzz_demos;
// docs/reliability.md): the read runs first in a child process, so this
// process goes on. The first makes libhdf5 copy 16 MB past a 4 KB buffer
// (a segfault): an error naming the file and the crash. The second makes it
// read 8 bytes past an attribute message, which only ASan notices (the fuzz
// build: an error there too); here the read ends either way.
TEST(DemoDataset, FilesThatCrashLibhdf5AreAnErrorNotACrash) {
  const fs::path dir = fs::path(AMFLOW_SOURCE_DIR) / "fuzz/regressions/fuzz_demos";
  const std::string heap = (dir / "hdf5_global_heap_overread.hdf5").string();
  ASSERT_TRUE(fs::exists(heap)) << heap;
  const std::string msg = read_error(heap);
  EXPECT_TRUE(std::regex_search(
      msg, std::regex("dataset '.*hdf5_global_heap_overread.hdf5': libhdf5 crashed with signal "
                      "11 \\(Segmentation fault\\) reading the file: the file is corrupt")))
      << msg;
  const std::string attr = (dir / "hdf5_attr_message_overread.hdf5").string();
  ASSERT_TRUE(fs::exists(attr)) << attr;
  std::printf("%s: %s\n", attr.c_str(), read_error(attr).c_str());
}

// A healthy file reads the same through the child's check as before, and
// the check's child leaves no process behind.
TEST(DemoDataset, TheChildCheckLeavesNoChildAndReadsTheSame) {
  const auto path = temp("child.h5").string();
  append_demo(path, make_demo(3, 4, 4, 1));
  append_demo(path, make_demo(2, 4, 4, 2));
  for (int i = 0; i < 3; ++i) {
    const auto demos = read_demos(path);
    ASSERT_EQ(demos.size(), 2u);
    EXPECT_EQ(demos[1].seed, 2u);
  }
  errno = 0;
  EXPECT_EQ(waitpid(-1, nullptr, WNOHANG), -1);  // no child, zombie or not
  EXPECT_EQ(errno, ECHILD);
}
