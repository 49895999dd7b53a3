// ros_source and ros_sink in pipelines, on ctest's private roscore: the main
// job and its simulated robot as two amflow processes connected only through
// ROS (pipelines/ros/); stamps that go backwards, dropped and counted; a
// missing master and a bad topic as located configure errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>

#include "test_support.hpp"

namespace {

using amflow::ros_bridge::test::Result;
using amflow::ros_bridge::test::sh;

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

const std::string kSource = AMFLOW_SOURCE_DIR;
const std::string kTests = AMFLOW_ROS_TEST_DIR;




const amflow::ros_bridge::test::TempRoot kRoot("amflow_live_nodes_");

json metrics_of(const std::string& output) {
  std::smatch m;
  if (!std::regex_search(output, m, std::regex("run folder: (\\S+)"))) return json();
  std::ifstream f(fs::path(m[1].str()) / "metrics.json");
  if (!f) return json();
  json j = json::parse(f, nullptr, false);
  return j.is_discarded() ? json() : j.value("metrics", j);
}

double metric(const json& m, const std::string& k) {
  if (!m.contains(k) || !m[k].is_number()) return -1.0;
  return m[k].get<double>();
}

/// `amflow run` in the background, its output in a file.
class Background {
 public:
  Background(const std::string& args, const fs::path& log) : log_(log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string cmd = "exec " AMFLOW_EXE " " + args + " > " + log.string() + " 2>&1";
      ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Background() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  /// Waits for the exit (at most `timeout`); returns its status, or -1.
  int wait(std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int st = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      std::this_thread::sleep_for(100ms);
    }
    return -1;
  }
  std::string output() const {
    std::ifstream f(log_);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }

 private:
  pid_t pid_ = -1;
  fs::path log_;
};

// The main job's pipeline first (it waits for its sensors), then the
// robot's: 5 s of the robot are enough to see the LIO aligned, the MPC's
// commands released the vehicle from its stand and flying it, and both
// sides' counts. Loose bounds: a loaded 2-core CI machine runs both.
TEST(LiveNodes, MainJobAndRobotAsTwoProcessesThroughRos) {
  fs::create_directories(kRoot.path());
  Background job("run " + kSource + "/pipelines/ros/main_job_ros.yaml --out " +
                     (kRoot.path() / "job").string(),
                 kRoot.path() / "job.log");
  std::this_thread::sleep_for(3s);  // configured and subscribed (libtorch loads first)
  const Result robot = sh(AMFLOW_EXE " run " + kSource +
                          "/pipelines/ros/robot_sim.yaml --set clock.duration=5 --out " +
                          (kRoot.path() / "robot").string());
  ASSERT_EQ(robot.rc, 0) << robot.output;
  // The job ends by itself once the robot's topics fall silent for 1 s.
  const int job_rc = job.wait(60s);
  const std::string job_out = job.output();
  ASSERT_EQ(job_rc, 0) << job_out;
  EXPECT_THAT(job_out, HasSubstr("by robot: ros_source: no message for end_after_silence"));

  const json r = metrics_of(robot.output);
  const json j = metrics_of(job_out);
  ASSERT_FALSE(r.is_null()) << robot.output;
  ASSERT_FALSE(j.is_null()) << job_out;
  // The robot heard the MPC: the vehicle left its stand, commands flowed.
  EXPECT_GT(metric(r, "sim.released_at"), 0.2) << robot.output;
  EXPECT_LT(metric(r, "sim.released_at"), 3.0) << robot.output;
  EXPECT_GT(metric(r, "from_job.command.messages"), 150) << robot.output;
  EXPECT_EQ(metric(r, "from_job.command.conversion_errors"), 0);
  EXPECT_EQ(metric(r, "sim.bad_commands"), 0);
  // The job heard the robot: IMU at 200 Hz, scans and images at 10 Hz.
  EXPECT_GT(metric(j, "robot.imu.messages"), 600) << job_out;
  EXPECT_GT(metric(j, "robot.lidar.messages"), 30) << job_out;
  EXPECT_GT(metric(j, "robot.camera.messages"), 30) << job_out;
  EXPECT_EQ(metric(j, "robot.imu.out_of_order"), 0);
  EXPECT_GT(metric(j, "estimator.scans"), 25) << job_out;
  // The robot received no more than the job sent (which goes on for the
  // second of silence after the robot stopped).
  EXPECT_LE(metric(r, "from_job.command.messages"), metric(j, "to_robot.command.messages"));
  EXPECT_EQ(metric(j, "controller.bad_inputs"), 0);
}

// The same two processes from ros/amflow_ros's launch file, as a ROS user
// starts them (roslaunch uses the fixture's master).
TEST(LiveNodes, RoslaunchStartsTheMainJobAndItsRobot) {
  fs::create_directories(kRoot.path());
  const Result r = sh("ROS_PACKAGE_PATH=" + kSource + "/ros AMFLOW=" AMFLOW_EXE
                      " timeout 120 roslaunch amflow_ros sim_robot.launch duration:=3 out:=" +
                      (kRoot.path() / "launch").string());
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("run 'ros_robot_sim' seed 1 completed: 3.00 s"));
  EXPECT_THAT(r.output, ::testing::ContainsRegex("run 'ros_main_job' seed 1 (interrupted|completed)"));
  EXPECT_THAT(r.output, ::testing::ContainsRegex("from_job.command.messages +[1-9][0-9]+"));
}

TEST(LiveNodes, StampsGoingBackwardsAreDroppedAndCounted) {
  fs::create_directories(kRoot.path());
  Background relay("run " + kTests + "/pipelines/imu_relay.yaml --out " + (kRoot.path() / "relay").string(),
                   kRoot.path() / "relay.log");
  const Result pub = sh("/usr/bin/python3 " + kTests +
                        "/publish_imu.py /amflow_test/backwards_imu 1.0 1.1 0.5 1.2 1.2 1.3");
  ASSERT_EQ(pub.rc, 0) << pub.output;
  ASSERT_EQ(relay.wait(60s), 0) << relay.output();
  const std::string out = relay.output();
  const json m = metrics_of(out);
  ASSERT_FALSE(m.is_null()) << out;
  EXPECT_EQ(metric(m, "listen.imu.messages"), 5) << out;  // 1.2 twice is not backwards
  EXPECT_EQ(metric(m, "listen.imu.out_of_order"), 1) << out;
  EXPECT_EQ(metric(m, "relay.imu.messages"), 5) << out;
  EXPECT_THAT(out, HasSubstr("'/amflow_test/backwards_imu': a stamp went backwards (500000000 ns "
                             "after 1100000000 ns); such messages are dropped and counted"));
}

TEST(LiveNodes, NoMasterIsALocatedConfigureErrorWithinTheTimeout) {
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = sh("ROS_MASTER_URI=http://127.0.0.1:9 " AMFLOW_EXE " check " + kSource +
                      "/pipelines/ros/main_job_ros.yaml");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(r.output,
              ::testing::ContainsRegex(
                  "main_job_ros.yaml:[0-9]+:3: error: nodes.robot.params.master_timeout: "
                  "configure failed: no ROS master answers at http://127.0.0.1:9 after 5 s: "
                  "start one \\(`roscore`\\)"));
  EXPECT_LT(s, 60.0) << "two nodes, 5 s each, plus loading";
}

TEST(LiveNodes, BadTopicIsALocatedConfigureError) {
  const Result r = sh(AMFLOW_EXE " check " + kSource +
                      "/pipelines/ros/main_job_ros.yaml --set 'nodes.robot.params.imu_topic=bad "
                      "topic'");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(r.output, ::testing::ContainsRegex("error: nodes.robot.params.imu_topic: configure "
                                                 "failed: imu: 'bad topic' is not a valid ROS "
                                                 "topic name"));
}

}  // namespace
