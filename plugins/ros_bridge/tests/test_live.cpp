// Live topics (live.hpp) against ROS's own tools on a real master (ctest's
// `roscore` fixture, scripts/roscore.sh): what amflow publishes is recorded
// by `rosbag record` and checked by check_bag.py (python3-rosbag, the values
// of test_bag_python.cpp's bag); what `rosbag play` publishes from
// write_bag.py's bag is read back with the values test_bag_python.cpp
// expects; `rostopic echo` and `rostopic pub` see and send single messages.
// A missing master is a clear error within the timeout.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "test_support.hpp"
#include "amflow/ros_bridge/live.hpp"

namespace amflow::ros_bridge {
namespace {

using RunResult = test::Result;
inline RunResult run(const std::string& cmd) { return test::sh(cmd); }

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr const char* kPython = "/usr/bin/python3";



/// A ROS tool running beside the test, in its own process group; stopped
/// with SIGINT (rosbag record closes its bag on it).
class Child {
 public:
  explicit Child(const std::string& cmd) {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Child() { stop(); }
  int stop() {
    if (pid_ <= 0) return status_;
    ::kill(-pid_, SIGINT);
    for (int i = 0; i < 100; ++i) {
      if (::waitpid(pid_, &status_, WNOHANG) == pid_) {
        pid_ = -1;
        return status_;
      }
      std::this_thread::sleep_for(100ms);
    }
    ::kill(-pid_, SIGKILL);
    ::waitpid(pid_, &status_, 0);
    pid_ = -1;
    return status_;
  }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
};

fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("amflow_live_" + std::to_string(::getpid()) + "_" + name);
}

void connect_or_skip() {
  const char* uri = std::getenv("ROS_MASTER_URI");
  ASSERT_NE(uri, nullptr) << "ctest's roscore fixture sets ROS_MASTER_URI";
  MasterOptions m;
  m.node_name = "amflow_test";
  m.timeout_s = 20;
  connect(m);
}

template <class Pred>
bool wait_until(Pred p, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return p();
}

// ---------------------------------------------------------------------------

TEST(LiveTopics, NoMasterIsAClearErrorWithinTheTimeout) {
  // Port 9 (discard) on this host: nothing listens, the connection is refused.
  ::setenv("ROS_MASTER_URI", "http://127.0.0.1:9", 1);
  MasterOptions m;
  m.timeout_s = 1.0;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    connect(m);
    FAIL() << "connected to a master that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("no ROS master answers at http://127.0.0.1:9 "
                                               "after 1 s: start one (`roscore`)"));
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 10.0) << "the timeout is 1 s";
  EXPECT_FALSE(connected());
}

TEST(LiveTopics, BadTopicsAndOptionsAreNamedBeforeAnythingIsSent) {
  ASSERT_NO_FATAL_FAILURE(connect_or_skip());
  TopicOptions t;
  t.topic = "bad topic";
  try {
    Publisher<ImuData> p(WireKind::kImu, t, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'bad topic' is not a valid ROS topic name"));
  }
  t.topic = "/cmd/wrench";
  try {
    Subscriber<WholeBodyCommandData> s(WireKind::kCommand, t, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("joint topic (topic2) is empty"));
  }
  ConvertOptions o;
  o.world_frame = "/map";
  t.topic = "/pose";
  try {
    Publisher<PoseData> p(WireKind::kPose, t, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("world_frame"));
  }
}

// What test_bag_python.cpp's WritesBagThatPythonRosbagReads writes, on
// live topics; `rosbag record` records them and check_bag.py --live checks.
TEST(LiveTopics, RosbagRecordsWhatAmflowPublishes) {
  ASSERT_NO_FATAL_FAILURE(connect_or_skip());
  ConvertOptions o;
  o.joint_names = {"shoulder", "elbow", "wrist", "roll"};
  o.imu_gyro_variance = 1e-4;
  o.imu_accel_variance = 4e-2;
  o.compressed_format = "png";
  auto topic = [](const char* a, const char* b = "") {
    TopicOptions t;
    t.topic = a;
    t.topic2 = b;
    t.queue_size = 100;
    return t;
  };
  TopicOptions odom_t = topic("/odom");
  odom_t.tf = true;
  Publisher<ImuData> imu(WireKind::kImu, topic("/imu"), o);
  Publisher<CloudData> lidar(WireKind::kCloud, topic("/lidar"), o);
  Publisher<ImageData> camera(WireKind::kImage, topic("/camera"), o);
  Publisher<ImageData> compressed(WireKind::kCompressedImage, topic("/camera/compressed"), o);
  Publisher<JointStateData> joints(WireKind::kJointState, topic("/joints", "/joints/reference"), o);
  Publisher<PoseData> pose(WireKind::kPose, topic("/pose"), o);
  Publisher<BaseStateData> odom(WireKind::kOdometry, odom_t, o);
  Publisher<EePlanData> plan(WireKind::kPath, topic("/plan"), o);
  Publisher<WholeBodyCommandData> cmd(WireKind::kCommand, topic("/cmd/wrench", "/cmd/joints"), o);
  ClockPublisher clock;

  const fs::path bag = temp_path("recorded.bag");
  Child rec("rosbag record -q -O " + bag.string() +
            " /imu /lidar /camera /camera/compressed /joints /joints/reference /pose /odom /plan "
            "/cmd/wrench /cmd/joints /tf /clock");
  // rosbag record subscribes to each topic once it sees it advertised.
  ASSERT_TRUE(wait_until(
      [&] {
        return imu.stats().peers > 0 && lidar.stats().peers > 0 && camera.stats().peers > 0 &&
               compressed.stats().peers > 0 && joints.stats().peers > 0 &&
               pose.stats().peers > 0 && odom.stats().peers > 0 && plan.stats().peers > 0 &&
               cmd.stats().peers > 0;
      },
      30s))
      << "rosbag record did not subscribe to every topic";
  std::this_thread::sleep_for(500ms);  // the /tf, /clock and second halves' links too

  std::string why;
  for (int k = 0; k < 5; ++k)
    ASSERT_TRUE(imu.publish(ImuData{k * 5000000LL, {0.1 * k, 0.2, -0.3}, {0.0, 0.0, 9.81}}, &why))
        << why;
  CloudData c;
  c.stamp_ns = 100000000;
  for (int i = 0; i < 1000; ++i)
    c.points.push_back({0.25f * i, -0.125f * i, 0.25f, static_cast<float>(i % 256),
                        static_cast<float>(i * 1e-4), static_cast<std::uint8_t>(i % 16)});
  ASSERT_TRUE(lidar.publish(c, &why)) << why;
  ImageData img{100000000, 4, 3, 3, {}};
  for (int k = 0; k < 36; ++k) img.data.push_back(static_cast<std::uint8_t>((k * 7) % 256));
  ASSERT_TRUE(camera.publish(img, &why)) << why;
  ASSERT_TRUE(compressed.publish(img, &why)) << why;
  ASSERT_TRUE(joints.publish(
      JointStateData{100000000, {0.1, 0.2, 0.3, 0.4}, {1, 2, 3, 4}, {0.15, 0.25, 0.35, 0.45}},
      &why))
      << why;
  ASSERT_TRUE(
      pose.publish(PoseData{100000000, {1, 2, 3}, {std::cos(0.25), 0, 0, std::sin(0.25)}}, &why));
  ASSERT_TRUE(odom.publish(
      BaseStateData{100000000, {0, 0, 1}, {1, 0, 0.5}, {0, 0, M_PI / 2}, {0, 0, 0.2}, 0}, &why));
  EePlanData p{150000000, {}};
  for (int i = 0; i < 3; ++i)
    p.waypoints.push_back({200000000LL + i * 100000000LL, {0.5 * i, 0, 1}, {}, 0.02});
  ASSERT_TRUE(plan.publish(p, &why)) << why;
  ASSERT_TRUE(cmd.publish(
      WholeBodyCommandData{100000000, {1, -2, 3}, {0.1, 0.2, -0.3}, {0.5, 0.6, 0.7, 0.8}, 0.04},
      &why))
      << why;
  clock.publish(300000000);
  EXPECT_EQ(imu.stats().messages, 5u);
  std::this_thread::sleep_for(1500ms);  // delivered and written before rosbag stops
  rec.stop();
  // `rosbag record` is a Python wrapper around rosbag's recorder process,
  // which closes the bag (bag.active renamed to bag) after the wrapper has
  // gone: wait for that.
  const fs::path active = bag.string() + ".active";
  EXPECT_TRUE(wait_until([&] { return fs::exists(bag) && !fs::exists(active); }, 30s))
      << "rosbag record did not close " << bag;
  ASSERT_TRUE(fs::exists(bag)) << "rosbag record wrote no " << bag;
  const RunResult r = run(std::string(kPython) + " " + AMFLOW_ROS_TEST_DIR + "/check_bag.py --live " +
                          bag.string());
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(r.output, "OK\n");
  fs::remove(bag);
}

// write_bag.py's bag (other drivers' clouds, a padded bgr8 image, the state
// messages), played by `rosbag play` in a loop, read back by Subscribers with
// the values test_bag_python.cpp's RosBagFromPython expects.
TEST(LiveTopics, ReadsWhatRosbagPlayPublishes) {
  ASSERT_NO_FATAL_FAILURE(connect_or_skip());
  const fs::path bag = temp_path("to_play.bag");
  const RunResult w =
      run(std::string(kPython) + " " + AMFLOW_ROS_TEST_DIR + "/write_bag.py " + bag.string());
  ASSERT_EQ(w.rc, 0) << w.output;
  auto topic = [](const char* a, const char* b = "") {
    TopicOptions t;
    t.topic = a;
    t.topic2 = b;
    t.queue_size = 1000;
    return t;
  };
  Subscriber<CloudData> ouster(WireKind::kCloud, topic("/ouster/points"), {});
  Subscriber<CloudData> livox(WireKind::kCloud, topic("/livox/lidar"), {});
  Subscriber<CloudData> velodyne(WireKind::kCloud, topic("/velodyne_points"), {});
  Subscriber<ImageData> bgr(WireKind::kImage, topic("/camera/bgr"), {});
  Subscriber<ImuData> imu(WireKind::kImu, topic("/imu"), {});
  Subscriber<JointStateData> js(WireKind::kJointState, topic("/joint_states"), {});
  Subscriber<PoseData> pose(WireKind::kPose, topic("/pose"), {});
  Subscriber<BaseStateData> odom(WireKind::kOdometry, topic("/odom"), {});
  Subscriber<EePlanData> plan(WireKind::kPath, topic("/plan"), {});
  Subscriber<WholeBodyCommandData> cmd(WireKind::kCommand, topic("/cmd/wrench", "/cmd/joints"), {});
  ouster.start(0);
  livox.start(0);
  velodyne.start(0);
  bgr.start(0);
  imu.start(0);
  js.start(0);
  pose.start(0);
  odom.start(0);
  plan.start(0);
  cmd.start(0);
  // Looped and 10x fast: one pass takes 0.4 s; the first messages of a pass
  // may go before a connection is up, a later pass brings them.
  Child play("rosbag play -q -l -r 10 " + bag.string());
  CloudData o, l, v;
  ImageData b;
  ImuData i;
  JointStateData j;
  PoseData ps;
  BaseStateData od;
  EePlanData pl;
  WholeBodyCommandData cm;
  bool got[10] = {};
  ASSERT_TRUE(wait_until(
      [&] {
        got[0] = got[0] || ouster.poll(&o);
        got[1] = got[1] || livox.poll(&l);
        got[2] = got[2] || velodyne.poll(&v);
        got[3] = got[3] || bgr.poll(&b);
        // The IMU's third sample (rospy.Time(1, 2e7)).
        if (!got[4])
          while (imu.poll(&i))
            if (i.stamp_ns == 1020000000) got[4] = true;
        got[5] = got[5] || js.poll(&j);
        got[6] = got[6] || pose.poll(&ps);
        got[7] = got[7] || odom.poll(&od);
        got[8] = got[8] || plan.poll(&pl);
        got[9] = got[9] || cmd.poll(&cm);
        for (bool g : got)
          if (!g) return false;
        return true;
      },
      60s))
      << "not every topic arrived: ouster " << got[0] << " livox " << got[1] << " velodyne "
      << got[2] << " bgr " << got[3] << " imu " << got[4] << " joints " << got[5] << " pose "
      << got[6] << " odom " << got[7] << " plan " << got[8] << " command " << got[9];
  play.stop();
  constexpr std::int64_t kStamp = 5000000500;
  EXPECT_EQ(o.stamp_ns, kStamp);
  EXPECT_EQ(o.time_field, "t");
  ASSERT_EQ(o.points.size(), 100u);
  EXPECT_EQ(o.points[10].x, 5.0f);
  EXPECT_EQ(o.points[10].time_offset, static_cast<float>(10 * 1000 * 1e-9));
  EXPECT_EQ(o.points[63].line, 63);
  EXPECT_EQ(l.time_field, "timestamp");
  EXPECT_EQ(l.points[50].time_offset, static_cast<float>(50 * 2000 * 1e-9));
  EXPECT_EQ(v.time_field, "time");
  EXPECT_EQ(v.dropped_points, 1u);
  EXPECT_EQ(b.data, (std::vector<std::uint8_t>{3, 2, 1, 6, 5, 4, 9, 8, 7, 12, 11, 10}));
  EXPECT_EQ(i.angular_velocity[0], 0.02);
  EXPECT_EQ(i.linear_acceleration[2], 9.8);
  EXPECT_EQ(j.position, (std::vector<double>{1.5, -0.5}));
  EXPECT_EQ(ps.position, (Vec3{4, 5, 6}));
  EXPECT_NEAR(od.eta[1], 0.4, 1e-12);
  EXPECT_NEAR(od.v[0], std::cos(0.4), 1e-12);
  ASSERT_EQ(pl.waypoints.size(), 4u);
  EXPECT_EQ(pl.waypoints[3].t_ns, 9000000000);
  EXPECT_EQ(cm.f[2], 20.0);
  EXPECT_EQ(cm.q_ref, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(cm.gripper_width, 0.03);
  EXPECT_EQ(cmd.stats().conversion_errors, 0u);
  fs::remove(bag);
}

// rostopic, the command line users reach for first.
TEST(LiveTopics, RostopicEchoAndPub) {
  ASSERT_NO_FATAL_FAILURE(connect_or_skip());
  TopicOptions t;
  t.topic = "/amflow_test/imu";
  Publisher<ImuData> imu(WireKind::kImu, t, {});
  std::atomic<bool> done{false};
  std::thread pub([&] {
    std::string why;
    for (int k = 0; !done; ++k) {
      imu.publish(ImuData{1000000000LL + k, {0.5, 0.0, 0.0}, {0.0, 0.0, 9.81}}, &why);
      std::this_thread::sleep_for(10ms);
    }
  });
  const RunResult echo = run("timeout 30 rostopic echo -n 1 /amflow_test/imu");
  done = true;
  pub.join();
  EXPECT_EQ(echo.rc, 0) << echo.output;
  EXPECT_THAT(echo.output, ::testing::ContainsRegex("frame_id: \"imu_link\""));
  EXPECT_THAT(echo.output,
              ::testing::ContainsRegex("angular_velocity: *\n *x: 0\\.5\n *y: 0\\.0\n *z: 0\\.0"));
  EXPECT_THAT(echo.output, ::testing::ContainsRegex("linear_acceleration: *\n *x: 0\\.0\n *y: "
                                                    "0\\.0\n *z: 9\\.81"));

  TopicOptions js_t;
  js_t.topic = "/amflow_test/joint_states";
  Subscriber<JointStateData> js(WireKind::kJointState, js_t, {});
  js.start(0);
  Child pub_js(
      "rostopic pub -r 20 /amflow_test/joint_states sensor_msgs/JointState "
      "'{header: {stamp: {secs: 7, nsecs: 25}}, name: [a, b], position: [1.25, -2.5], "
      "velocity: [0.5, 0.25]}'");
  JointStateData got;
  ASSERT_TRUE(wait_until([&] { return js.poll(&got); }, 30s)) << "rostopic pub sent nothing";
  pub_js.stop();
  EXPECT_EQ(got.stamp_ns, 7000000025);
  EXPECT_EQ(got.position, (std::vector<double>{1.25, -2.5}));
  EXPECT_EQ(got.velocity, (std::vector<double>{0.5, 0.25}));
}

}  // namespace
}  // namespace amflow::ros_bridge
