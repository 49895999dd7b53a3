// Bags checked against an independent implementation: Debian's python3-rosbag
// (under /usr/bin/python3, not the python3 on PATH) reads what BagWriter
// wrote (check_bag.py) and writes what BagReader reads (write_bag.py), as
// other ROS tools and drivers would.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "test_support.hpp"
#include "amflow/ros_bridge/bag.hpp"
#include "error_of.hpp"

namespace amflow::ros_bridge {
namespace {

using RunResult = test::Result;
inline RunResult run(const std::string& cmd) { return test::sh(cmd); }

namespace fs = std::filesystem;
constexpr const char* kPython = "/usr/bin/python3";



bool python_has_rosbag(std::string* why) {
  const RunResult r = run(std::string(kPython) +
                          " -c 'import rosbag, sensor_msgs.msg, nav_msgs.msg, geometry_msgs.msg, "
                          "tf2_msgs.msg, rosgraph_msgs.msg'");
  *why = r.output;
  return r.rc == 0;
}

fs::path temp_bag(const std::string& name) {
  return fs::temp_directory_path() / ("amflow_ros_" + std::to_string(::getpid()) + "_" + name);
}

TEST(RosBagPython, WritesBagThatPythonRosbagReads) {
  std::string why;
  if (!python_has_rosbag(&why))
    GTEST_SKIP() << kPython << " cannot import rosbag (apt install python3-rosbag "
                 << "python3-sensor-msgs ...): " << why;
  const fs::path path = temp_bag("for_python.bag");
  {
    ConvertOptions o;
    o.joint_names = {"shoulder", "elbow", "wrist", "roll"};
    o.imu_gyro_variance = 1e-4;
    o.imu_accel_variance = 4e-2;
    o.compressed_format = "png";
    BagWriter w(path.string(), o);
    for (int k = 0; k < 5; ++k)
      w.write("/imu", ImuData{k * 5000000LL, {0.1 * k, 0.2, -0.3}, {0.0, 0.0, 9.81}});
    CloudData c;
    c.stamp_ns = 100000000;
    for (int i = 0; i < 1000; ++i)
      c.points.push_back({0.25f * i, -0.125f * i, 0.25f, static_cast<float>(i % 256),
                          static_cast<float>(i * 1e-4), static_cast<std::uint8_t>(i % 16)});
    w.write("/lidar", c);
    ImageData img{100000000, 4, 3, 3, {}};
    for (int k = 0; k < 36; ++k) img.data.push_back(static_cast<std::uint8_t>((k * 7) % 256));
    w.write("/camera", img);
    w.write_compressed("/camera/compressed", img);
    w.write("/joints",
            JointStateData{100000000, {0.1, 0.2, 0.3, 0.4}, {1, 2, 3, 4}, {0.15, 0.25, 0.35, 0.45}},
            "/joints/reference");
    w.write("/pose", PoseData{100000000, {1, 2, 3}, {std::cos(0.25), 0, 0, std::sin(0.25)}});
    w.write("/odom",
            BaseStateData{100000000, {0, 0, 1}, {1, 0, 0.5}, {0, 0, M_PI / 2}, {0, 0, 0.2}, 0});
    EePlanData plan{150000000, {}};
    for (int i = 0; i < 3; ++i)
      plan.waypoints.push_back({200000000LL + i * 100000000LL, {0.5 * i, 0, 1}, {}, 0.02});
    w.write("/plan", plan);
    w.write(
        "/cmd/wrench", "/cmd/joints",
        WholeBodyCommandData{100000000, {1, -2, 3}, {0.1, 0.2, -0.3}, {0.5, 0.6, 0.7, 0.8}, 0.04});
    w.write("/tf", TfData{{{100000000, "map", "base_link", {1, 2, 3}, {}}}}, 100000000);
    w.write_clock("/clock", 300000000);
    w.close();
  }
  std::printf("bag for python: %s, %ju bytes\n", path.c_str(),
              static_cast<std::uintmax_t>(fs::file_size(path)));
  const RunResult r =
      run(std::string(kPython) + " " + AMFLOW_ROS_TEST_DIR + "/check_bag.py " + path.string());
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(r.output, "OK\n");
  fs::remove(path);
}

class RosBagFromPython : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string why;
    if (!python_has_rosbag(&why)) {
      skip_ = "/usr/bin/python3 cannot import rosbag: " + why;
      return;
    }
    path_ = temp_bag("from_python.bag");
    const RunResult r =
        run(std::string(kPython) + " " + AMFLOW_ROS_TEST_DIR + "/write_bag.py " + path_.string());
    ASSERT_EQ(r.rc, 0) << r.output;
  }
  static void TearDownTestSuite() {
    if (!path_.empty()) fs::remove(path_);
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
  }
  static inline std::string skip_;
  static inline fs::path path_;
  static constexpr std::int64_t kStamp = 5000000500;  // write_bag.py's rospy.Time(5, 500)
};

TEST_F(RosBagFromPython, ListsTopicsWithTypesAndCounts) {
  BagReader r(path_.string());
  const auto topics = r.topics();
  ASSERT_EQ(topics.size(), 18u);
  EXPECT_EQ(topics.front().topic, "/bad_points");
  bool saw_imu = false;
  for (const auto& t : topics)
    if (t.topic == "/imu") {
      saw_imu = true;
      EXPECT_EQ(t.type, "sensor_msgs/Imu");
      EXPECT_EQ(t.count, 3u);
    }
  EXPECT_TRUE(saw_imu);
}

TEST_F(RosBagFromPython, ReadsOusterLivoxAndVelodyneTimeFields) {
  BagReader r(path_.string());
  const auto ouster = r.read<CloudData>("/ouster/points");
  ASSERT_EQ(ouster.size(), 1u);
  const CloudData& o = ouster[0];
  EXPECT_EQ(o.stamp_ns, kStamp);
  EXPECT_EQ(o.time_field, "t");
  ASSERT_EQ(o.points.size(), 100u);
  EXPECT_EQ(o.points[10].x, 5.0f);
  EXPECT_EQ(o.points[10].intensity, 3.0f);
  EXPECT_EQ(o.points[10].time_offset, static_cast<float>(10 * 1000 * 1e-9));
  EXPECT_EQ(o.points[63].line, 63);
  EXPECT_EQ(o.duration, static_cast<double>(static_cast<float>(99 * 1000 * 1e-9)));

  const CloudData livox = r.read<CloudData>("/livox/lidar").at(0);
  EXPECT_EQ(livox.time_field, "timestamp");
  EXPECT_EQ(livox.points[50].time_offset, static_cast<float>(50 * 2000 * 1e-9));
  EXPECT_EQ(livox.points[50].y, 12.5f);
  EXPECT_EQ(livox.points[7].line, 3);  // from `line`, uint8

  const CloudData ot = r.read<CloudData>("/livox/offset").at(0);
  EXPECT_EQ(ot.time_field, "offset_time");
  EXPECT_EQ(ot.points[99].time_offset, static_cast<float>(99 * 3000 * 1e-9));

  const CloudData velo = r.read<CloudData>("/velodyne_points").at(0);
  EXPECT_EQ(velo.time_field, "time");
  EXPECT_EQ(velo.dropped_points, 1u);  // the NaN point
  ASSERT_EQ(velo.points.size(), 99u);
  EXPECT_EQ(velo.points[7].time_offset, static_cast<float>(8 * 1e-4));  // point 8 after the drop
  EXPECT_EQ(velo.points[7].line, 8);
}

TEST_F(RosBagFromPython, CloudWithoutTimeFieldReadsZeroOffsetsAndSaysSo) {
  BagReader r(path_.string());
  const CloudData c = r.read<CloudData>("/plain_points").at(0);
  EXPECT_EQ(c.time_field, "");
  ASSERT_EQ(c.points.size(), 100u);
  for (const auto& p : c.points) EXPECT_EQ(p.time_offset, 0.0f);
  EXPECT_EQ(c.points[42].z, 42.0f);
  EXPECT_EQ(c.duration, 0.0);
}

TEST_F(RosBagFromPython, TimeFieldOfWrongTypeIsANamedError) {
  BagReader r(path_.string());
  EXPECT_THAT(error_of<std::runtime_error>([&] { r.read<CloudData>("/bad_points"); }),
              ::testing::ContainsRegex("topic '/bad_points'.*time field 't' is float32, expected "
                                       "uint32 \\(ns after the stamp\\)"));
}

TEST_F(RosBagFromPython, ReadsBgrWithRowPaddingAndMono) {
  BagReader r(path_.string());
  const ImageData bgr = r.read<ImageData>("/camera/bgr").at(0);
  EXPECT_EQ(bgr.width, 2);
  EXPECT_EQ(bgr.height, 2);
  EXPECT_EQ(bgr.channels, 3);
  EXPECT_EQ(bgr.data, (std::vector<std::uint8_t>{3, 2, 1, 6, 5, 4, 9, 8, 7, 12, 11, 10}));
  const ImageData mono = r.read<ImageData>("/camera/mono").at(0);
  EXPECT_EQ(mono.channels, 1);
  EXPECT_EQ(mono.data, (std::vector<std::uint8_t>{10, 20, 30}));
  EXPECT_THAT(error_of<std::runtime_error>([&] { r.read<ImageData>("/camera/rgba"); }),
              ::testing::HasSubstr("/camera/rgba' at 5000000500 ns: sensor_msgs/Image (frame ''): "
                                   "encoding 'rgba8' is not read (rgb8, bgr8, mono8 are)"));
}

TEST_F(RosBagFromPython, ReadsStateMessages) {
  BagReader r(path_.string());
  const auto imu = r.read<ImuData>("/imu");
  ASSERT_EQ(imu.size(), 3u);
  EXPECT_EQ(imu[2].stamp_ns, 1020000000);
  EXPECT_EQ(imu[2].angular_velocity[0], 0.02);
  EXPECT_EQ(imu[2].linear_acceleration[2], 9.8);

  const JointStateData js = r.read<JointStateData>("/joint_states").at(0);
  EXPECT_EQ(js.position, (std::vector<double>{1.5, -0.5}));
  EXPECT_TRUE(js.velocity.empty());

  const PoseData pose = r.read<PoseData>("/pose").at(0);
  EXPECT_EQ(pose.position, (Vec3{4, 5, 6}));
  EXPECT_EQ(pose.orientation.x, std::sin(0.3));

  const BaseStateData odom = r.read<BaseStateData>("/odom").at(0);
  EXPECT_NEAR(odom.eta[1], 0.4, 1e-12);  // pitch
  EXPECT_NEAR(odom.v[0], std::cos(0.4), 1e-12);
  EXPECT_NEAR(odom.v[2], -std::sin(0.4), 1e-12);
  EXPECT_EQ(odom.omega[1], 0.7);

  const EePlanData plan = r.read<EePlanData>("/plan").at(0);
  ASSERT_EQ(plan.waypoints.size(), 4u);
  EXPECT_EQ(plan.waypoints[3].t_ns, 9000000000);
  EXPECT_EQ(plan.waypoints[3].position[2], 3.0);

  const auto cmds = r.read_whole_body_commands("/cmd/wrench", "/cmd/joints");
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_EQ(cmds[0].f[2], 20.0);
  EXPECT_EQ(cmds[0].tau[0], -0.1);
  EXPECT_EQ(cmds[0].q_ref, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(cmds[0].gripper_width, 0.03);

  const TfData tf = r.read<TfData>("/tf").at(0);
  ASSERT_EQ(tf.transforms.size(), 1u);
  EXPECT_EQ(tf.transforms[0].child_frame, "base_link");
  EXPECT_EQ(tf.transforms[0].translation[1], 2.5);
}

TEST_F(RosBagFromPython, UnconvertedTypeIsANamedError) {
  BagReader r(path_.string());
  EXPECT_THAT(
      error_of<std::runtime_error>([&] { r.for_each({"/chatter"}, [](const BagMessage&) {}); }),
      ::testing::HasSubstr(
          "topic '/chatter' is std_msgs/String, which ros_bridge does not convert"));
}

}  // namespace
}  // namespace amflow::ros_bridge
