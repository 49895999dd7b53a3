// The HDF5 demonstration dataset: round trip, counters, located errors.
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "amflow/math/rotation.hpp"
#include "amflow/policy/dataset.hpp"

using namespace amflow::policy;
namespace math = amflow::math;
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
    const auto r6 = math::rotation_to_rot6d(
        math::so3_exp(Eigen::Vector3d(0.1 * k, -0.2, 0.05 * static_cast<double>(seed))));
    for (int i = 0; i < 6; ++i) d.eef_rot6d.push_back(static_cast<float>(r6(i)));
    d.gripper_width.push_back(0.02f + 0.0001f * k);
    d.timestamp.push_back(0.1 * k);
    const auto a6 = math::rotation_to_rot6d(math::so3_exp(Eigen::Vector3d(0.3, 0.1 * k, -0.4)));
    for (int i = 0; i < 3; ++i) d.actions.push_back(0.5f * k + 0.25f * i);
    for (int i = 0; i < 6; ++i) d.actions.push_back(static_cast<float>(a6(i)));
    d.actions.push_back(0.03f + 0.001f * k);
  }
  return d;
}

// Equal within float rounding (rotations pass through a rotation vector).
void expect_near(const std::vector<float>& got, const std::vector<float>& want, const char* what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i)
    ASSERT_NEAR(got[i], want[i], 1e-6) << what << "[" << i << "]";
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
    expect_near(got.eef_rot6d, want.eef_rot6d, "eef_rot6d");
    EXPECT_EQ(got.gripper_width, want.gripper_width);
    EXPECT_EQ(got.timestamp, want.timestamp);
    expect_near(got.actions, want.actions, "actions");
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
  EXPECT_EQ(dims[1], 7u);  // position, rotation vector, width
  for (const char* k : {"robot0_eef_pos", "robot0_eef_rot_axis_angle"}) {
    f.openDataSet(std::string("/data/demo_1/obs/") + k).getSpace().getSimpleExtentDims(dims);
    EXPECT_EQ(dims[1], 3u) << k;
  }
  f.openDataSet("/data/demo_1/obs/robot0_gripper_width").getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[1], 1u);
  for (const char* k : {"rewards", "dones"}) {
    const H5::DataSpace sp = f.openDataSet(std::string("/data/demo_1/") + k).getSpace();
    EXPECT_EQ(sp.getSimpleExtentNdims(), 1) << k;
  }
  EXPECT_TRUE(data.attrExists("env_args"));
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
    f.unlink("/data/demo_0/obs/robot0_eef_pos");
  }
  try {
    read_demos(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(
        e.what(), std::regex("dataset '.*broken.h5': missing dataset /data/demo_0/obs/robot0_eef_pos "
                             "\\(the EE position; any of: robot0_eef_pos, eef_pos\\)")))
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
    f.unlink("/data/demo_0/obs/robot0_gripper_width");
    const hsize_t dims[2] = {hsize_t{1} << 40, 1};
    const hsize_t chunk[2] = {1024, 1};
    H5::DSetCreatPropList plist;
    plist.setChunk(2, chunk);
    f.openGroup("/data/demo_0/obs")
        .createDataSet("robot0_gripper_width", H5::PredType::NATIVE_FLOAT, H5::DataSpace(2, dims),
                       plist);
  }
  EXPECT_TRUE(std::regex_search(
      read_error(path),
      std::regex("dataset /data/demo_0/obs/robot0_gripper_width declares \\[1099511627776, 1\\] "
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

namespace {
// /usr/bin/python3 with h5py (python3-h5py, scripts/install_deps.sh): the
// independent reader and writer of the robomimic layout.
int run_layout_script(const std::string& args) {
  const std::string script =
      std::string(AMFLOW_SOURCE_DIR) + "/plugins/policy_diffusion/tests/robomimic_layout.py";
  return std::system(("/usr/bin/python3 " + script + " " + args).c_str());
}
}  // namespace

// robomimic's and Diffusion Policy's loaders open amflow's file: checked by
// h5py, the accesses they make (robomimic_layout.py check).
TEST(DemoDataset, RobomimicLoadersOpenAmflowsFileCheckedWithH5py) {
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null"), 0)
      << "python3-h5py is missing: run scripts/install_deps.sh";
  const auto path = temp("for_robomimic.h5").string();
  append_demo(path, make_demo(4, 6, 5, 1));
  append_demo(path, make_demo(3, 6, 5, 2));
  EXPECT_EQ(run_layout_script("check " + path), 0);
  // The check can fail: a file without rewards is refused.
  {
    H5::H5File f(path, H5F_ACC_RDWR);
    f.unlink("/data/demo_1/rewards");
  }
  EXPECT_NE(run_layout_script("check " + path), 0);
}

// A robosuite-style file written by h5py (images under another name, the
// orientation as an x y z w quaternion, the gripper as two finger joints,
// the rate in env_args, demos 0, 2, 10): amflow reads it, and every value
// equals what the script computed, rotations in amflow's rot6d within 1e-6.
TEST(DemoDataset, ARobomimicFileWrittenByH5pyReadsWithItsValues) {
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null"), 0)
      << "python3-h5py is missing: run scripts/install_deps.sh";
  const auto path = temp("robosuite_style.h5").string();
  const auto json_path = temp("robosuite_style.json").string();
  ASSERT_EQ(run_layout_script("write " + path + " " + json_path), 0);
  std::ifstream jf(json_path);
  const auto want = nlohmann::json::parse(jf);
  DatasetInfo info;
  const auto demos = read_demos(path, &info);
  EXPECT_DOUBLE_EQ(info.obs_rate_hz, 20.0);
  EXPECT_EQ(info.env, "Lift");
  ASSERT_EQ(demos.size(), want["demos"].size());
  for (std::size_t i = 0; i < demos.size(); ++i) {
    const auto& w = want["demos"][i];
    const Demo& d = demos[i];
    SCOPED_TRACE(w["name"].get<std::string>());
    ASSERT_EQ(d.size(), w["samples"].get<std::size_t>());
    EXPECT_EQ(d.height, 12);
    EXPECT_EQ(d.width, 10);
    EXPECT_EQ(d.rgb, w["rgb"].get<std::vector<std::uint8_t>>());
    expect_near(d.eef_pos, w["eef_pos"].get<std::vector<float>>(), "eef_pos");
    std::vector<float> r6, act;
    for (const auto& row : w["eef_rot6d"])
      for (double v : row) r6.push_back(static_cast<float>(v));
    for (const auto& row : w["actions"])
      for (double v : row) act.push_back(static_cast<float>(v));
    expect_near(d.eef_rot6d, r6, "eef_rot6d");
    expect_near(d.actions, act, "actions");
    expect_near(d.gripper_width, w["gripper_width"].get<std::vector<float>>(), "gripper_width");
    const auto ts = w["timestamp"].get<std::vector<double>>();
    ASSERT_EQ(d.timestamp.size(), ts.size());
    for (std::size_t t = 0; t < ts.size(); ++t) EXPECT_DOUBLE_EQ(d.timestamp[t], ts[t]);
    EXPECT_NO_THROW(d.check());
  }
}

// A foreign file with two cameras needs to be told which one.
TEST(DemoDataset, TwoCamerasInAForeignFileNeedTheImageKey) {
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null"), 0);
  const auto path = temp("two_cameras.h5").string();
  const auto json_path = temp("two_cameras.json").string();
  ASSERT_EQ(run_layout_script("write " + path + " " + json_path), 0);
  {
    H5::H5File f(path, H5F_ACC_RDWR);
    for (const char* demo : {"demo_0", "demo_2", "demo_10"}) {
      H5::Group obs = f.openGroup(std::string("/data/") + demo + "/obs");
      H5Lcreate_hard(obs.getId(), "agentview_image", obs.getId(), "robot0_eye_in_hand_image",
                     H5P_DEFAULT, H5P_DEFAULT);
    }
  }
  const std::string msg = read_error(path);
  EXPECT_TRUE(std::regex_search(
      msg, std::regex("missing dataset /data/demo_0/obs/camera0_rgb, and several \\[T, H, W, 3\\] "
                      "images \\(agentview_image, robot0_eye_in_hand_image\\): name the camera")))
      << msg;
  ReadOptions opts;
  opts.image_key = "robot0_eye_in_hand_image";
  EXPECT_EQ(read_demos(path, nullptr, opts).size(), 3u);
}

// A file of format_version 1 (amflow before the robomimic names: eef_pos,
// eef_rot6d, gripper_width, actions [T, 10] in amflow's rot6d), written
// here with the plain HDF5 API, still reads; appending to it is refused.
TEST(DemoDataset, FormatVersionOneStillReads) {
  const auto path = temp("v1.h5").string();
  const Demo want = make_demo(3, 4, 2, 5);
  {
    H5::H5File f(path, H5F_ACC_TRUNC);
    H5::Group data = f.createGroup("data");
    auto str_attr = [](H5::H5Object& o, const char* k, const std::string& v) {
      const H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
      o.createAttribute(k, t, H5::DataSpace(H5S_SCALAR)).write(t, v);
    };
    auto int_attr = [](H5::H5Object& o, const char* k, std::int64_t v) {
      o.createAttribute(k, H5::PredType::NATIVE_INT64, H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_INT64, &v);
    };
    auto dbl_attr = [](H5::H5Object& o, const char* k, double v) {
      o.createAttribute(k, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_DOUBLE, &v);
    };
    str_attr(data, "format", "amflow.demos");
    int_attr(data, "format_version", 1);
    str_attr(data, "env", "v1 env");
    dbl_attr(data, "obs_rate_hz", 10);
    dbl_attr(data, "action_rate_hz", 10);
    int_attr(data, "num_demos", 1);
    int_attr(data, "total", 3);
    H5::Group g = data.createGroup("demo_0");
    H5::Group obs = g.createGroup("obs");
    auto arr = [](H5::Group& grp, const char* k, const H5::PredType& t, const void* v,
                  std::vector<hsize_t> dims) {
      grp.createDataSet(k, t, H5::DataSpace(static_cast<int>(dims.size()), dims.data()))
          .write(v, t);
    };
    arr(obs, "camera0_rgb", H5::PredType::NATIVE_UINT8, want.rgb.data(), {3, 4, 2, 3});
    arr(obs, "eef_pos", H5::PredType::NATIVE_FLOAT, want.eef_pos.data(), {3, 3});
    arr(obs, "eef_rot6d", H5::PredType::NATIVE_FLOAT, want.eef_rot6d.data(), {3, 6});
    arr(obs, "gripper_width", H5::PredType::NATIVE_FLOAT, want.gripper_width.data(), {3, 1});
    arr(obs, "timestamp", H5::PredType::NATIVE_DOUBLE, want.timestamp.data(), {3});
    arr(g, "actions", H5::PredType::NATIVE_FLOAT, want.actions.data(), {3, 10});
    int_attr(g, "num_samples", 3);
  }
  DatasetInfo info;
  const auto demos = read_demos(path, &info);
  ASSERT_EQ(demos.size(), 1u);
  EXPECT_EQ(info.env, "v1 env");
  EXPECT_EQ(demos[0].eef_rot6d, want.eef_rot6d);  // exactly: no conversion
  EXPECT_EQ(demos[0].actions, want.actions);
  EXPECT_EQ(demos[0].rgb, want.rgb);
  try {
    append_demo(path, want);
    ADD_FAILURE() << "appended to a version 1 file";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("format_version 1\\): appending would mix")))
        << e.what();
  }
  EXPECT_EQ(read_demos(path).size(), 1u);  // and the failed append left it as it was
}
