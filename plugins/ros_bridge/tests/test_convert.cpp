// The converters checked on the ROS messages themselves (C++17: includes
// ROS): field layouts, covariance layouts, frames, the conventions
// parameter against hand-computed values, and the option checks.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "amflow/ros_bridge/convert.hpp"

namespace amflow::ros_bridge {
namespace {

using ::testing::HasSubstr;

std::string invalid(const ConvertOptions& o) {
  std::string why;
  EXPECT_FALSE(validate_options(o, nullptr, &why));
  return why;
}

TEST(RosConvertOptions, DefaultsAreValidAndConvertNothing) {
  ResolvedOptions r;
  std::string why;
  ASSERT_TRUE(validate_options(ConvertOptions{}, &r, &why)) << why;
  EXPECT_EQ(r.world, WorldConvention::kEnu);
  EXPECT_EQ(r.body, BodyConvention::kFlu);
  EXPECT_EQ(r.cloud_time, CloudTimeField::kOusterT);
}

TEST(RosConvertOptions, RejectsWhatAConverterCannotHonourWithTheOptionsName) {
  ConvertOptions o;
  o.world_convention = "nwu";
  EXPECT_EQ(invalid(o),
            "ConvertOptions.world_convention: 'nwu' is not one of: enu (REP 103, "
            "default), ned");
  o = {};
  o.image_encoding = "bgr8";
  EXPECT_THAT(invalid(o), HasSubstr("ConvertOptions.image_encoding: 'bgr8' cannot be written"));
  o = {};
  o.lidar_frame = "/os_sensor";
  EXPECT_EQ(invalid(o),
            "ConvertOptions.lidar_frame: '/os_sensor' starts with '/', which tf2 "
            "refuses (write 'os_sensor')");
  o = {};
  o.joint_names = {"a", "b", "a"};
  EXPECT_EQ(invalid(o), "ConvertOptions.joint_names[2]: 'a' repeats joint_names[0]");
  o = {};
  o.jpeg_quality = 0;
  EXPECT_EQ(invalid(o), "ConvertOptions.jpeg_quality: 0 is not in 1..100");
  o = {};
  o.imu_gyro_variance = -1;
  EXPECT_THAT(invalid(o), HasSubstr("ConvertOptions.imu_gyro_variance: must be >= 0"));
  o = {};
  o.cloud_timestamp_unit = "us";
  EXPECT_THAT(invalid(o), HasSubstr("ConvertOptions.cloud_timestamp_unit: 'us'"));
  EXPECT_THROW(resolve_options(o), std::invalid_argument);
}

TEST(RosConvert, ImuCovarianceLayoutAndNoOrientation) {
  ConvertOptions c;
  c.imu_gyro_variance = 0.5;
  c.imu_accel_variance = 2.0;
  sensor_msgs::Imu m;
  std::string why;
  ASSERT_TRUE(to_ros(ImuData{1500000000, {1, 2, 3}, {4, 5, 6}}, resolve_options(c), &m, &why));
  EXPECT_EQ(m.header.stamp, ros::Time(1, 500000000));
  EXPECT_EQ(m.header.frame_id, "imu_link");
  EXPECT_EQ(m.orientation_covariance[0], -1.0);  // REP 145: no orientation
  const boost::array<double, 9> gyro{0.5, 0, 0, 0, 0.5, 0, 0, 0, 0.5};
  EXPECT_EQ(m.angular_velocity_covariance, gyro);
  EXPECT_EQ(m.linear_acceleration_covariance[8], 2.0);
  EXPECT_EQ(m.linear_acceleration.y, 5.0);
}

TEST(RosConvert, PointCloud2LayoutOfEachTimeField) {
  CloudData c;
  c.stamp_ns = 7000000000;
  c.points = {{1, 2, 3, 4, 0.25f, 9}};
  struct Case {
    const char* field;
    std::uint8_t type;
    std::uint32_t step;
  };
  for (const Case& k : {Case{"t", sensor_msgs::PointField::UINT32, 24},
                        Case{"offset_time", sensor_msgs::PointField::UINT32, 24},
                        Case{"timestamp", sensor_msgs::PointField::FLOAT64, 32},
                        Case{"time", sensor_msgs::PointField::FLOAT32, 24}}) {
    ConvertOptions o;
    o.cloud_time_field = k.field;
    sensor_msgs::PointCloud2 m;
    std::string why;
    ASSERT_TRUE(to_ros(c, resolve_options(o), &m, &why)) << why;
    ASSERT_EQ(m.fields.size(), 6u);
    EXPECT_EQ(m.fields[4].name, k.field);
    EXPECT_EQ(m.fields[4].datatype, k.type);
    EXPECT_EQ(m.fields[4].offset, 16u);
    EXPECT_EQ(m.point_step, k.step) << k.field;
    EXPECT_EQ(m.fields[5].name, "ring");
    EXPECT_EQ(m.header.frame_id, "lidar_link");
    const std::uint8_t* d = m.data.data();
    if (k.type == sensor_msgs::PointField::UINT32) {
      std::uint32_t v;
      std::memcpy(&v, d + 16, 4);
      EXPECT_EQ(v, 250000000u);
    } else if (k.type == sensor_msgs::PointField::FLOAT64) {
      double v;
      std::memcpy(&v, d + 16, 8);
      EXPECT_EQ(v, 7250000000.0);  // absolute ns
    } else {
      float v;
      std::memcpy(&v, d + 16, 4);
      EXPECT_EQ(v, 0.25f);
    }
    std::uint16_t ring;
    std::memcpy(&ring, d + m.fields[5].offset, 2);
    EXPECT_EQ(ring, 9);
  }
}

TEST(RosConvert, OdometryTwistIsInTheBodyFrame) {
  // Yawed +90 deg (facing north): the world velocity (1, 0, 0), east, is
  // (0, -1, 0) in the body (to its right).
  BaseStateData s{0, {1, 2, 3}, {1, 0, 0}, {0, 0, M_PI / 2}, {0.1, 0.2, 0.3}, 0};
  nav_msgs::Odometry m;
  std::string why;
  ASSERT_TRUE(to_ros(s, resolve_options({}), &m, &why));
  EXPECT_EQ(m.header.frame_id, "map");
  EXPECT_EQ(m.child_frame_id, "base_link");
  EXPECT_NEAR(m.pose.pose.orientation.w, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(m.pose.pose.orientation.z, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(m.twist.twist.linear.x, 0.0, 1e-15);
  EXPECT_NEAR(m.twist.twist.linear.y, -1.0, 1e-15);
  EXPECT_EQ(m.twist.twist.angular.z, 0.3);
}

TEST(RosConvert, NedFrdConventionMatchesHandComputedValues) {
  ConvertOptions c;
  c.world_convention = "ned";
  c.body_convention = "frd";
  const ResolvedOptions o = resolve_options(c);
  // amflow identity: body x east, z up. In NED/FRD that is yaw +90 deg
  // (facing east), level: q = (cos 45, 0, 0, sin 45); position ENU (1, 2, 3)
  // is NED (2, 1, -3).
  geometry_msgs::PoseStamped p;
  std::string why;
  ASSERT_TRUE(to_ros(PoseData{0, {1, 2, 3}, {}}, o, &p, &why));
  EXPECT_EQ(p.pose.position.x, 2.0);
  EXPECT_EQ(p.pose.position.y, 1.0);
  EXPECT_EQ(p.pose.position.z, -3.0);
  EXPECT_NEAR(std::abs(p.pose.orientation.w), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(p.pose.orientation.z * p.pose.orientation.w, 0.5, 1e-15);
  PoseData back;
  ASSERT_TRUE(from_ros(p, o, &back, &why));
  EXPECT_NEAR(std::abs(back.orientation.w), 1.0, 1e-15);
  // An accelerometer at rest reads +9.81 up in FLU: +z down in FRD reads -9.81.
  sensor_msgs::Imu imu;
  ASSERT_TRUE(to_ros(ImuData{0, {0.1, 0.2, 0.3}, {0, 0, 9.81}}, o, &imu, &why));
  EXPECT_EQ(imu.linear_acceleration.z, -9.81);
  EXPECT_EQ(imu.angular_velocity.y, -0.2);
}

TEST(RosConvert, WholeBodyCommandMapping) {
  ConvertOptions c;
  c.joint_names = {"q1", "q2"};
  const ResolvedOptions o = resolve_options(c);
  geometry_msgs::WrenchStamped w;
  sensor_msgs::JointState j;
  std::string why;
  ASSERT_TRUE(
      to_ros(WholeBodyCommandData{5, {1, 2, 3}, {4, 5, 6}, {0.1, 0.2}, 0.03}, o, &w, &j, &why));
  EXPECT_EQ(w.header.frame_id, "map");
  EXPECT_EQ(w.wrench.force.z, 3.0);
  EXPECT_EQ(w.wrench.torque.x, 4.0);
  EXPECT_EQ(j.name, (std::vector<std::string>{"q1", "q2", "gripper"}));
  EXPECT_EQ(j.position, (std::vector<double>{0.1, 0.2, 0.03}));
  EXPECT_FALSE(to_ros(WholeBodyCommandData{5, {}, {}, {0.1}, 0}, o, &w, &j, &why));
  EXPECT_EQ(why,
            "whole-body command's joint references: 1 joints, but 2 joint_names are configured");
  j.header.stamp = ros::Time(0, 6);
  WholeBodyCommandData back;
  EXPECT_FALSE(from_ros(w, j, o, &back, &why));
  EXPECT_EQ(
      why, "whole-body command: the WrenchStamped's stamp 5 ns differs from the JointState's 6 ns");
}

TEST(RosConvert, CompressedImagePngIsExactJpegIsClose) {
  ImageData img{0, 32, 16, 3, {}};
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x)
      for (int ch = 0; ch < 3; ++ch)
        img.data.push_back(static_cast<std::uint8_t>(x * 4 + y * 2 + ch * 40));
  for (const char* format : {"png", "jpeg"}) {
    ConvertOptions c;
    c.compressed_format = format;
    const ResolvedOptions o = resolve_options(c);
    sensor_msgs::CompressedImage m;
    ImageData back;
    std::string why;
    ASSERT_TRUE(to_ros(img, o, &m, &why)) << why;
    EXPECT_EQ(m.format, format);
    ASSERT_TRUE(from_ros(m, o, &back, &why)) << why;
    ASSERT_EQ(back.width, 32);
    ASSERT_EQ(back.height, 16);
    ASSERT_EQ(back.channels, 3);
    double err = 0;
    for (std::size_t i = 0; i < img.data.size(); ++i) err += std::abs(img.data[i] - back.data[i]);
    err /= static_cast<double>(img.data.size());
    if (std::string(format) == "png")
      EXPECT_EQ(back.data, img.data);
    else
      EXPECT_LT(err, 3.0) << "mean absolute error of JPEG at quality 90 on a smooth gradient";
  }
  sensor_msgs::CompressedImage junk;
  junk.format = "jpeg";
  junk.data = {0xFF, 0xD8, 0xFF, 0x00, 0x01};
  ImageData back;
  std::string why;
  EXPECT_FALSE(from_ros(junk, resolve_options({}), &back, &why));
  EXPECT_THAT(why, HasSubstr("sensor_msgs/CompressedImage (frame '', format 'jpeg'): JPEG: "));
  junk.data = {1, 2, 3};
  EXPECT_FALSE(from_ros(junk, resolve_options({}), &back, &why));
  EXPECT_THAT(why, HasSubstr("data is neither JPEG nor PNG (3 bytes)"));
}

TEST(RosConvert, TfAppliesConventionsPerFrame) {
  ConvertOptions c;
  c.world_convention = "ned";
  const ResolvedOptions o = resolve_options(c);
  tf2_msgs::TFMessage m;
  std::string why;
  ASSERT_TRUE(to_ros({TransformData{0, "map", "base_link", {1, 2, 3}, {}},
                      TransformData{0, "base_link", "lidar_link", {1, 2, 3}, {}}},
                     o, &m, &why));
  EXPECT_EQ(m.transforms[0].transform.translation.x, 2.0);  // world: ENU -> NED
  EXPECT_EQ(m.transforms[1].transform.translation.x, 1.0);  // body to body: FLU kept
  EXPECT_FALSE(to_ros({TransformData{0, "map", "map", {}, {}}}, o, &m, &why));
  EXPECT_THAT(why, HasSubstr("needs two distinct, non-empty frames"));
}

}  // namespace
}  // namespace amflow::ros_bridge
