// Bad input to the bag helpers: each a located error naming the file, the
// topic and the expected type, never a crash or a rosbag exception.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "amflow/ros_bridge/bag.hpp"
#include "error_of.hpp"

namespace amflow::ros_bridge {
namespace {

namespace fs = std::filesystem;
using ::testing::ContainsRegex;
using ::testing::HasSubstr;

fs::path temp_bag(const std::string& name) {
  return fs::temp_directory_path() / ("amflow_ros_" + std::to_string(::getpid()) + "_" + name);
}

// A small valid bag: /imu (10 Imu) and /points (2 PointCloud2).
fs::path small_bag(const std::string& name) {
  const fs::path path = temp_bag(name);
  BagWriter w(path.string());
  for (int k = 0; k < 10; ++k) w.write("/imu", ImuData{k * 1000000LL, {}, {0, 0, 9.81}});
  CloudData c;
  c.points.resize(5000);
  for (int k = 1; k <= 2; ++k) {
    c.stamp_ns = k * 100000000LL;
    w.write("/points", c);
  }
  w.close();
  return path;
}

TEST(RosBagErrors, MissingFileNamesThePath) {
  EXPECT_EQ(error_of<std::runtime_error>([] { BagReader r("/nonexistent/run.bag"); }),
            "BagReader: '/nonexistent/run.bag' does not exist or is not a file");
}

TEST(RosBagErrors, NotABagSaysSo) {
  const fs::path path = temp_bag("not_a_bag.bag");
  std::ofstream(path) << "run,seed\n1,2\n";
  EXPECT_THAT(error_of<std::runtime_error>([&] { BagReader r(path.string()); }),
              HasSubstr("BagReader: '" + path.string() + "' is not a readable ROS 1 bag: "));
  fs::remove(path);
}

// Cut anywhere, a bag is read as its whole chunks or is a located error
// (test_bag_truncated.cpp checks both against python3-rosbag): this one is
// a single chunk and its index, so a cut in the chunk leaves nothing to read
// and a cut in the index loses no message.
TEST(RosBagErrors, TruncatedBagIsANamedErrorOrItsWholeChunksNeverACrash) {
  const fs::path path = small_bag("whole.bag");
  const auto size = fs::file_size(path);
  const fs::path cut = temp_bag("truncated.bag");
  int errors = 0, read = 0;
  for (int i = 1; i < 100; ++i) {
    const auto keep = size * i / 100;
    fs::copy_file(path, cut, fs::copy_options::overwrite_existing);
    fs::resize_file(cut, keep);
    std::size_t n = 0;
    const std::string e = error_of<std::runtime_error>([&] {
      BagReader r(cut.string());
      r.for_each({}, [&](const BagMessage&) { ++n; });
      EXPECT_TRUE(r.recovery().recovered) << "kept " << keep;
      EXPECT_EQ(r.recovery().lost_messages, 0u) << "kept " << keep;
    });
    if (e == "<no exception thrown>") {
      EXPECT_EQ(n, 12u) << "kept " << keep;
      ++read;
    } else {
      EXPECT_THAT(e, ContainsRegex("^BagReader: '" + cut.string() +
                                   "' is cut off (inside its file header: |before its index .* "
                                   "and has no whole chunk, so no message to read; lost: )"))
          << "kept " << keep;
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
  EXPECT_GT(read, 0);
  fs::remove(cut);
  fs::remove(path);
}

TEST(RosBagErrors, AbsentTopicListsTheBagsTopics) {
  const fs::path path = small_bag("absent.bag");
  BagReader r(path.string());
  EXPECT_EQ(error_of<std::runtime_error>([&] { r.read<ImuData>("/imu0"); }),
            "BagReader('" + path.string() +
                "'): no topic '/imu0'; the bag has: /imu (sensor_msgs/Imu), /points "
                "(sensor_msgs/PointCloud2)");
  EXPECT_THAT(error_of<std::runtime_error>([&] {
                r.for_each({"/imu", "/odom"}, [](auto&) {});
              }),
              HasSubstr("no topic '/odom'"));
  fs::remove(path);
}

TEST(RosBagErrors, TopicOfAnotherTypeNamesBoth) {
  const fs::path path = small_bag("type.bag");
  BagReader r(path.string());
  EXPECT_EQ(error_of<std::runtime_error>([&] { r.read<CloudData>("/imu"); }),
            "BagReader('" + path.string() +
                "'): topic '/imu' is sensor_msgs/Imu, expected sensor_msgs/PointCloud2");
  EXPECT_THAT(error_of<std::runtime_error>([&] { r.read<ImageData>("/points"); }),
              HasSubstr("expected sensor_msgs/Image or sensor_msgs/CompressedImage"));
  EXPECT_THAT(error_of<std::runtime_error>([&] { r.read_whole_body_commands("/imu", "/points"); }),
              HasSubstr("topic '/imu' is sensor_msgs/Imu, expected geometry_msgs/WrenchStamped"));
  fs::remove(path);
}

TEST(RosBagErrors, WriterRefusesASecondTypeOnATopic) {
  const fs::path path = temp_bag("two_types.bag");
  BagWriter w(path.string());
  w.write("/x", ImuData{});
  EXPECT_EQ(error_of<std::runtime_error>([&] { w.write("/x", PoseData{}); }),
            "BagWriter('" + path.string() +
                "'): topic '/x' (geometry_msgs/PoseStamped): the topic already holds "
                "sensor_msgs/Imu");
  w.close();
  EXPECT_THAT(error_of<std::runtime_error>([&] { w.write("/x", ImuData{}); }),
              HasSubstr("the bag is closed"));
  fs::remove(path);
}

TEST(RosBagErrors, WriterRefusesMessagesThatDoNotConvert) {
  const fs::path path = temp_bag("bad_msgs.bag");
  BagWriter w(path.string());
  EXPECT_EQ(error_of<std::runtime_error>([&] {
              w.write("/imu", ImuData{-5, {}, {}});
            }),
            "BagWriter('" + path.string() +
                "'): topic '/imu' (sensor_msgs/Imu): stamp -5 ns is before ROS time 0 (epoch_ns "
                "0)");
  ImageData img{0, 4, 4, 3, std::vector<std::uint8_t>(10)};
  EXPECT_THAT(error_of<std::runtime_error>([&] { w.write("/image", img); }),
              HasSubstr("topic '/image' (sensor_msgs/Image): sensor_msgs/Image: data holds 10 "
                        "bytes, not width * height * channels = 4 * 4 * 3"));
  CloudData c;
  c.points.resize(1);
  c.points[0].time_offset = 5.0f;
  EXPECT_THAT(error_of<std::runtime_error>([&] { w.write("/points", c); }),
              HasSubstr("time_offset 5.000000 s, past what a uint32 't' in ns holds (4.29 s)"));
  fs::remove(path);
}

TEST(RosBagErrors, UncreatableFileAndBadOptionsAreNamed) {
  EXPECT_THAT(error_of<std::runtime_error>([] { BagWriter w("/nonexistent/dir/run.bag"); }),
              HasSubstr("BagWriter: cannot create '/nonexistent/dir/run.bag': "));
  ConvertOptions o;
  o.cloud_time_field = "stamp";
  EXPECT_THAT(error_of<std::invalid_argument>([&] { BagWriter w(temp_bag("x.bag").string(), o); }),
              HasSubstr("ConvertOptions.cloud_time_field: 'stamp' is not one of: t (uint32 ns"));
}

}  // namespace
}  // namespace amflow::ros_bridge
