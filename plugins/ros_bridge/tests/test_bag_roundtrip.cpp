// amflow message -> plain mirror -> ROS message -> bag -> ROS message ->
// plain mirror -> amflow message, for every converted type: exact equality
// where the mapping is lossless, and the documented losses checked as such.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "amflow/ros_bridge/amflow_adapter.hpp"
#include "amflow/ros_bridge/bag.hpp"

namespace amflow::ros_bridge {
namespace {

namespace fs = std::filesystem;

fs::path temp_bag(const std::string& name) {
  return fs::temp_directory_path() / ("amflow_ros_" + std::to_string(::getpid()) + "_" + name);
}

msgs::PointCloud make_cloud(std::int64_t stamp_ns, int n) {
  msgs::PointCloud c;
  c.stamp = Time{stamp_ns};
  for (int i = 0; i < n; ++i) {
    msgs::Point p;
    p.x = 0.001f * static_cast<float>(i) - 3.0f;
    p.y = std::sin(0.01f * static_cast<float>(i));
    p.z = -1.5f + 1e-4f * static_cast<float>(i);
    p.intensity = static_cast<float>(i % 200) * 0.5f;
    // On a 1 us grid: a uint32-ns time field carries these exactly.
    p.time_offset = static_cast<float>(i * 1e-6);
    p.line = static_cast<std::uint8_t>(i % 32);
    c.points.push_back(p);
  }
  c.duration = c.points.back().time_offset;
  return c;
}

void expect_same_cloud(const msgs::PointCloud& a, const msgs::PointCloud& b) {
  EXPECT_EQ(a.stamp, b.stamp);
  EXPECT_EQ(a.duration, b.duration);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    const auto& p = a.points[i];
    const auto& q = b.points[i];
    ASSERT_EQ(p.x, q.x) << i;
    ASSERT_EQ(p.y, q.y) << i;
    ASSERT_EQ(p.z, q.z) << i;
    ASSERT_EQ(p.intensity, q.intensity) << i;
    ASSERT_EQ(p.time_offset, q.time_offset) << i;
    ASSERT_EQ(p.line, q.line) << i;
  }
}

TEST(RosBagRoundTrip, EveryTypeThroughABag) {
  const fs::path path = temp_bag("roundtrip.bag");
  msgs::Imu imu;
  imu.stamp = Time{0};  // sim time 0: recorded at rosbag's TIME_MIN, header keeps 0
  imu.angular_velocity = {0.1, -0.2, 0.3};
  imu.linear_acceleration = {0.01, 0.02, 9.81};
  const msgs::PointCloud cloud = make_cloud(100000000, 20000);
  msgs::Image image;
  image.stamp = Time{100000000};
  image.width = 96;
  image.height = 64;
  for (int k = 0; k < 96 * 64 * 3; ++k) image.data.push_back(static_cast<std::uint8_t>(k * 31));
  msgs::Image mono = image;
  mono.channels = 1;
  mono.data.resize(96 * 64);
  msgs::JointState js;
  js.stamp = Time{20000000};
  js.position = {0.1, -0.2, 0.3, 1.4};
  js.velocity = {0.0, 1e-9, -3.0, 2.5};
  js.reference = {0.11, -0.21, 0.31, 1.41};
  msgs::Pose pose;
  pose.stamp = Time{30000000};
  pose.position = {1.25, -2.5, 0.75};
  pose.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  msgs::BaseState base;
  base.stamp = Time{40000000};
  base.p = {3, 2, 1};
  base.v = {0.5, -0.25, 0.125};
  base.eta = {0.1, -0.2, 2.5};
  base.omega = {0.01, 0.02, -0.3};
  base.flags = msgs::BaseState::kDegenerate;
  msgs::EePlan plan;
  plan.stamp = Time{50000000};
  for (int i = 0; i < 16; ++i) {
    msgs::EeWaypoint w;
    w.t = Time{50000000 + i * 20000000LL};
    w.position = {0.5 + 0.01 * i, 0.0, 1.2};
    w.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d::UnitZ()));
    w.gripper_width = 0.03;
    plan.waypoints.push_back(w);
  }
  msgs::WholeBodyCommand cmd;
  cmd.stamp = Time{60000000};
  cmd.f = {1.5, -0.5, 30.0};
  cmd.tau = {0.01, -0.02, 0.03};
  cmd.q_ref = {0.2, 0.4, -0.6, 0.8};
  cmd.gripper_width = 0.035;

  {
    ConvertOptions o;
    o.cloud_time_field = "t";
    BagWriter w(path.string(), o);
    w.write("/imu", to_plain(imu));
    w.write("/points", to_plain(cloud));
    w.write("/image", to_plain(image));
    w.write("/mono", to_plain(mono));
    w.write_compressed("/image/compressed", to_plain(image));
    w.write("/joints", to_plain(js), "/joints/reference");
    w.write("/pose", to_plain(pose));
    w.write("/odom", to_plain(base));
    w.write("/plan", to_plain(plan));
    w.write("/cmd/wrench", "/cmd/joints", to_plain(cmd));
    w.close();
  }
  std::printf("round-trip bag (20k-point cloud, 96x64 image, JPEG): %ju bytes\n",
              static_cast<std::uintmax_t>(fs::file_size(path)));

  BagReader r(path.string());
  const msgs::Imu imu2 = from_plain(r.read<ImuData>("/imu").at(0));
  EXPECT_EQ(imu2.stamp, imu.stamp);
  EXPECT_EQ(imu2.angular_velocity, imu.angular_velocity);
  EXPECT_EQ(imu2.linear_acceleration, imu.linear_acceleration);

  const CloudData cd = r.read<CloudData>("/points").at(0);
  EXPECT_EQ(cd.time_field, "t");
  expect_same_cloud(from_plain(cd), cloud);

  const msgs::Image image2 = from_plain(r.read<ImageData>("/image").at(0));
  EXPECT_EQ(image2.stamp, image.stamp);
  EXPECT_EQ(image2.width, 96);
  EXPECT_EQ(image2.height, 64);
  EXPECT_EQ(image2.channels, 3);
  EXPECT_EQ(image2.data, image.data);
  const msgs::Image mono2 = from_plain(r.read<ImageData>("/mono").at(0));
  EXPECT_EQ(mono2.channels, 1);
  EXPECT_EQ(mono2.data, mono.data);
  // JPEG is lossy (test_convert checks its pixels on a smooth image): size and stamp here.
  const msgs::Image jpeg = from_plain(r.read<ImageData>("/image/compressed").at(0));
  ASSERT_EQ(jpeg.data.size(), image.data.size());
  EXPECT_EQ(jpeg.stamp, image.stamp);

  const auto states = r.read_joint_states("/joints", "/joints/reference");
  ASSERT_EQ(states.size(), 1u);
  const msgs::JointState js2 = from_plain(states[0]);
  EXPECT_EQ(js2.stamp, js.stamp);
  EXPECT_EQ(js2.position, js.position);
  EXPECT_EQ(js2.velocity, js.velocity);
  EXPECT_EQ(js2.reference, js.reference);

  const msgs::Pose pose2 = from_plain(r.read<PoseData>("/pose").at(0));
  EXPECT_EQ(pose2.stamp, pose.stamp);
  EXPECT_EQ(pose2.position, pose.position);
  EXPECT_EQ(pose2.orientation.coeffs(), pose.orientation.coeffs());

  // Euler -> quaternion -> Euler and R^T v -> R (R^T v) round in the last bits.
  const msgs::BaseState base2 = from_plain(r.read<BaseStateData>("/odom").at(0));
  EXPECT_EQ(base2.stamp, base.stamp);
  EXPECT_EQ(base2.p, base.p);
  EXPECT_TRUE(base2.v.isApprox(base.v, 1e-14)) << base2.v.transpose();
  EXPECT_TRUE(base2.eta.isApprox(base.eta, 1e-14)) << base2.eta.transpose();
  EXPECT_EQ(base2.omega, base.omega);
  EXPECT_EQ(base2.flags, 0u) << "flags have no Odometry field: documented as not carried";

  const msgs::EePlan plan2 = from_plain(r.read<EePlanData>("/plan").at(0));
  EXPECT_EQ(plan2.stamp, plan.stamp);
  ASSERT_EQ(plan2.waypoints.size(), plan.waypoints.size());
  for (std::size_t i = 0; i < plan.waypoints.size(); ++i) {
    EXPECT_EQ(plan2.waypoints[i].t, plan.waypoints[i].t);
    EXPECT_EQ(plan2.waypoints[i].position, plan.waypoints[i].position);
    EXPECT_EQ(plan2.waypoints[i].orientation.coeffs(), plan.waypoints[i].orientation.coeffs());
    EXPECT_EQ(plan2.waypoints[i].gripper_width, 0.0) << "nav_msgs/Path has no gripper width";
  }

  const auto cmds = r.read_whole_body_commands("/cmd/wrench", "/cmd/joints");
  ASSERT_EQ(cmds.size(), 1u);
  const msgs::WholeBodyCommand cmd2 = from_plain(cmds[0]);
  EXPECT_EQ(cmd2.stamp, cmd.stamp);
  EXPECT_EQ(cmd2.f, cmd.f);
  EXPECT_EQ(cmd2.tau, cmd.tau);
  EXPECT_EQ(cmd2.q_ref, cmd.q_ref);
  EXPECT_EQ(cmd2.gripper_width, cmd.gripper_width);
  fs::remove(path);
}

// The other time fields carry the offsets too: float32 `time` bit for bit,
// float64 absolute `timestamp` and uint32 `offset_time` on the us grid.
TEST(RosBagRoundTrip, CloudTimeFieldsOfEveryDriver) {
  const msgs::PointCloud cloud = make_cloud(2000000000, 2000);
  for (const char* field : {"t", "offset_time", "timestamp", "time"}) {
    const fs::path path = temp_bag(std::string("cloud_") + field + ".bag");
    ConvertOptions o;
    o.cloud_time_field = field;
    o.epoch_ns = 1700000000000000000;  // a wall-clock epoch: absolute timestamps are large
    {
      BagWriter w(path.string(), o);
      w.write("/points", to_plain(cloud));
    }
    BagReader r(path.string(), o);
    const CloudData cd = r.read<CloudData>("/points").at(0);
    EXPECT_EQ(cd.time_field, field);
    if (std::string(field) == "timestamp") {
      // float64 ns at 1.7e18 holds steps of 256 ns: offsets within that.
      const msgs::PointCloud back = from_plain(cd);
      for (std::size_t i = 0; i < cloud.points.size(); ++i)
        ASSERT_NEAR(back.points[i].time_offset, cloud.points[i].time_offset, 256e-9) << i;
    } else {
      SCOPED_TRACE(field);
      expect_same_cloud(from_plain(cd), cloud);
    }
    fs::remove(path);
  }
}

TEST(RosBagRoundTrip, ForEachIsInTimeOrderAcrossTopics) {
  const fs::path path = temp_bag("order.bag");
  {
    BagWriter w(path.string(), {}, BagCompression::kLz4);
    // Written out of order on purpose: the reader orders by record time.
    for (int k = 9; k >= 0; --k) {
      w.write("/imu", ImuData{k * 10000000LL, {0, 0, static_cast<double>(k)}, {}});
      if (k % 3 == 0) w.write("/pose", PoseData{k * 10000000LL + 5, {}, {}});
    }
    w.write("/tf", TfData{{{0, "map", "base_link", {1, 2, 3}, {}}}}, 0);
  }
  BagReader r(path.string());
  std::int64_t last = -1;
  int imu = 0;
  int pose = 0;
  r.for_each({}, [&](const BagMessage& m) {
    EXPECT_GE(m.record_ns, last) << m.topic;
    last = m.record_ns;
    if (std::holds_alternative<ImuData>(m.payload)) {
      EXPECT_EQ(std::get<ImuData>(m.payload).angular_velocity[2], static_cast<double>(imu));
      ++imu;
    }
    if (m.topic == "/pose") ++pose;
  });
  EXPECT_EQ(imu, 10);
  EXPECT_EQ(pose, 4);
  r.for_each({"/pose"},
             [&](const BagMessage& m) { EXPECT_EQ(m.type, "geometry_msgs/PoseStamped"); });
  fs::remove(path);
}

}  // namespace
}  // namespace amflow::ros_bridge
