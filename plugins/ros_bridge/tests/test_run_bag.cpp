// `amflow run --bag`: a short outdoor main-job episode recorded as a ROS 1
// bag, read back with Debian's python3-rosbag and cross-checked against
// run.db with sqlite3 (check_run_bag.py: neither uses amflow's code); the
// bag of a run killed with SIGKILL; bad input (a missing writer, a bag that
// cannot be created, bad options, a malformed record stream).

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>

#include "test_support.hpp"
#include "amflow/ros_bridge/wire.hpp"

namespace amflow::ros_bridge {
namespace {

using test::Result;
using test::sh;

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

constexpr const char* kPython = "/usr/bin/python3";
const std::string kSource = AMFLOW_SOURCE_DIR;
const std::string kOutdoor = kSource + "/pipelines/peg_in_hole_outdoor.yaml";



Result amflow(const std::string& args, const std::string& env = "") {
  return sh(env + " " AMFLOW_EXE " " + args);
}

std::string python_rosbag_missing() {
  const Result r = sh(std::string(kPython) + " -c 'import rosbag, sqlite3, sensor_msgs.msg'");
  return r.rc == 0 ? "" : r.output;
}


const test::TempRoot kRoot("amflow_run_bag_");

json check_bag(const fs::path& run) {
  const Result r = sh(std::string(kPython) + " " + AMFLOW_ROS_TEST_DIR + "/check_run_bag.py " +
                      (run / "run.bag").string() + " " + (run / "run.db").string());
  EXPECT_EQ(r.rc, 0) << r.output;
  const json j = json::parse(r.output, nullptr, false);
  EXPECT_TRUE(j.is_object()) << r.output;
  return j;
}

std::uint64_t count(const json& j, const std::string& topic) {
  if (!j["topics"].contains(topic)) return 0;
  return j["topics"][topic]["count"].get<std::uint64_t>();
}

TEST(RunBag, OutdoorMainJobHoldsSensorsCommandAndTrajectories) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path run = kRoot.fresh("outdoor");
  const double duration = 3.0;
  const Result r =
      amflow("run " + kOutdoor + " -q --bag --set clock.duration=" + std::to_string(duration) +
             " --run-dir " + run.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  ASSERT_TRUE(fs::exists(run / "run.bag"));
  EXPECT_FALSE(fs::exists(run / "run.bag.active"));
  std::ifstream log(run / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  EXPECT_THAT(text, HasSubstr("bag: recording /sim/ground_truth /estimator/state"));
  EXPECT_THAT(text, HasSubstr("bag: not recorded (no ROS type): sim.task"));
  std::smatch logged;
  ASSERT_TRUE(std::regex_search(text, logged, std::regex("(\\d+) messages from 12 outputs")))
      << text;
  EXPECT_THAT(text, ::testing::Not(HasSubstr("messages dropped")));

  const json j = check_bag(run);
  const auto& t = j["topics"];
  const std::pair<const char*, const char*> types[] = {
      {"/sim/imu", "sensor_msgs/Imu"},
      {"/sim/lidar", "sensor_msgs/PointCloud2"},
      {"/sim/camera", "sensor_msgs/Image"},
      {"/sim/joints", "sensor_msgs/JointState"},
      {"/sim/ground_truth", "nav_msgs/Odometry"},
      {"/estimator/state", "nav_msgs/Odometry"},
      {"/sim/ee_pose", "geometry_msgs/PoseStamped"},
      {"/sim/mocap", "geometry_msgs/PoseStamped"},  // the LIO's initial pose: a sensor
      {"/policy/ee_plan", "nav_msgs/Path"},
      {"/controller/command", "geometry_msgs/WrenchStamped"},
      {"/controller/command/joints", "sensor_msgs/JointState"},
      {"/tf", "tf2_msgs/TFMessage"},
      {"/tf_static", "tf2_msgs/TFMessage"}};
  for (const auto& [topic, type] : types) {
    ASSERT_TRUE(t.contains(topic)) << topic << " missing in " << t.dump();
    EXPECT_EQ(t[topic]["type"], type) << topic;
  }
  // Rates: IMU 200 Hz, scans and images 10 Hz, over [0, duration].
  EXPECT_NEAR(static_cast<double>(count(j, "/sim/imu")), 200 * duration, 2);
  EXPECT_NEAR(static_cast<double>(count(j, "/sim/lidar")), 10 * duration, 1);
  EXPECT_NEAR(static_cast<double>(count(j, "/sim/camera")), 10 * duration, 1);
  EXPECT_GE(t["/sim/imu"]["last"].get<double>(), duration - 0.01);
  for (const auto& n : j["clouds"]["/sim/lidar"]) EXPECT_GT(n.get<int>(), 5000);
  const auto& cam = j["images"]["/sim/camera"];
  EXPECT_EQ(cam["width"], 96);
  EXPECT_EQ(cam["height"], 96);
  EXPECT_EQ(cam["encoding"], "rgb8");
  EXPECT_TRUE(cam["all_data_ok"].get<bool>());
  // The MPC commands at 100 Hz once the LIO has aligned; the policy plans.
  EXPECT_GT(count(j, "/controller/command"), 100u);
  EXPECT_EQ(count(j, "/controller/command"), count(j, "/controller/command/joints"));
  EXPECT_GE(count(j, "/policy/ee_plan"), 4u);
  EXPECT_EQ(count(j, "/tf"), count(j, "/sim/ground_truth") + count(j, "/estimator/state"));
  // The log's count: one per output message (the bag adds /tf and the
  // second topics of joint states and commands).
  std::uint64_t total = 0;
  for (const auto& [topic, v] : t.items()) total += v["count"].get<std::uint64_t>();
  EXPECT_EQ(std::stoull(logged[1].str()), total - count(j, "/tf") - count(j, "/tf_static") -
                                              count(j, "/sim/joints/reference") -
                                              count(j, "/controller/command/joints"));
  // The LiDAR's mount from the LIO's extrinsic (upside down, 12 cm below).
  ASSERT_EQ(j["tf_static"].size(), 1u) << j["tf_static"].dump();
  const auto& mount = j["tf_static"][0];
  EXPECT_EQ(mount["parent"], "base_link");
  EXPECT_EQ(mount["child"], "lidar_link");
  EXPECT_NEAR(mount["translation"][2].get<double>(), -0.12, 1e-12);
  EXPECT_NEAR(std::abs(mount["rotation"][0].get<double>()), 1.0, 1e-12);  // 180 deg about x
  EXPECT_THAT(text, HasSubstr("bag: /tf_static base_link -> lidar_link from "
                              "nodes.estimator.params.lidar_translation, lidar_rpy"));
  EXPECT_EQ(j["tf_children"], json::parse(R"(["base_link", "base_link_estimator"])"));
  // The same values as run.db, row for row.
  for (const char* key : {"/sim/ground_truth p.x", "/estimator/state p.z",
                          "/controller/command f.z", "/sim/ee_pose position.y"}) {
    ASSERT_TRUE(j["diffs"].contains(key)) << key << " in " << j["diffs"].dump();
    const auto& d = j["diffs"][key];
    EXPECT_GT(d["rows"].get<int>(), 10) << key;
    EXPECT_EQ(d["matched"], d["rows"]) << key;
    EXPECT_EQ(d["max_abs"].get<double>(), 0.0) << key;
  }
  fs::remove_all(run);
}

// Starts the outdoor main job with --bag into `run` (its output in
// `run`.out) and returns once the bag being written is over 5 MB (a few
// seconds of sim time), or after two minutes.
pid_t start_main_job(const fs::path& run) {
  fs::create_directories(run);
  const std::string out = run.string() + ".out";
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execl(AMFLOW_EXE, AMFLOW_EXE, "run", kOutdoor.c_str(), "-q", "--bag", "--run-dir", run.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  while (pid > 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    const auto size = fs::file_size(run / "run.bag.active", ec);
    if (!ec && size > 5'000'000) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return pid;
}

TEST(RunBag, SigkilledRunLeavesAValidBag) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path run = kRoot.fresh("killed");
  const pid_t pid = start_main_job(run);
  ASSERT_GT(pid, 0);
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "the run ended before it was killed";
  // The writer reads EOF, closes the bag and renames it.
  const auto t1 = std::chrono::steady_clock::now();
  while (!fs::exists(run / "run.bag") &&
         std::chrono::steady_clock::now() - t1 < std::chrono::seconds(30))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(fs::exists(run / "run.bag")) << "the writer did not close the bag";
  EXPECT_FALSE(fs::exists(run / "run.bag.active"));
  const json j = check_bag(run);
  const std::uint64_t imu = count(j, "/sim/imu");
  ASSERT_GT(imu, 100u);
  // Every IMU sample up to the last one written: none missing in between.
  const double last = j["topics"]["/sim/imu"]["last"].get<double>();
  EXPECT_NEAR(static_cast<double>(imu), last * 200 + 1, 2);
  EXPECT_GT(count(j, "/sim/lidar"), 2u);
  fs::remove_all(run);
}

TEST(RunBag, WriterStoppedMidRunIsAClearErrorAndTheBagStays) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path run = kRoot.fresh("writer_stopped");
  const pid_t pid = start_main_job(run);
  ASSERT_GT(pid, 0);
  // amflow's only child is the writer.
  std::ifstream children("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) +
                         "/children");
  pid_t writer_pid = 0;
  ASSERT_TRUE(children >> writer_pid) << "no child of amflow";
  ASSERT_EQ(kill(writer_pid, SIGTERM), 0);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 1);
  std::ifstream out(run.string() + ".out");
  const std::string text((std::istreambuf_iterator<char>(out)), {});
  EXPECT_THAT(text, HasSubstr("error: bag " + (run / "run.bag").string() +
                              ": the bag writer was stopped by SIGTERM after "));
  EXPECT_THAT(text, HasSubstr("messages; the bag holds them ("));
  const json j = check_bag(run);
  EXPECT_GT(count(j, "/sim/imu"), 100u);
  fs::remove_all(run);
}

TEST(RunBag, CompareWritesABagInEveryRun) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path dir = kRoot.fresh("compare");
  const Result r = amflow("compare " + kOutdoor +
                          " --grid nodes.controller.rate=100,50 --seeds 1 --set clock.duration=1 "
                          "-j 2 --bag --bag-compression bz2 --no-plots --dir " +
                          dir.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  for (const char* variant : {"rate=100", "rate=50"}) {
    const fs::path run = dir / variant / "seed1";
    ASSERT_TRUE(fs::exists(run / "run.bag")) << run;
    const json j = check_bag(run);
    EXPECT_EQ(j["compression"], "bz2") << variant;
    EXPECT_NEAR(static_cast<double>(count(j, "/sim/imu")), 200, 1) << variant;
    EXPECT_EQ(j["topics"]["/controller/command"]["type"], "geometry_msgs/WrenchStamped");
  }
  // An output option of this invocation, not part of the comparison's plan.
  std::ifstream plan(dir / "plan.json");
  const std::string text((std::istreambuf_iterator<char>(plan)), {});
  EXPECT_THAT(text, ::testing::Not(HasSubstr("--bag")));
  fs::remove_all(dir);
}

TEST(RunBag, CompareBagCompressionNeedsBagAndAKnownName) {
  Result r = amflow("compare " + kOutdoor + " --grid nodes.controller.rate=100,50 --seeds 1 "
                    "--bag-compression lz4 --dir " + kRoot.fresh("cmp_nobag").string());
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--bag-compression needs --bag"));
  r = amflow("compare " + kOutdoor + " --grid nodes.controller.rate=100,50 --seeds 1 --bag "
             "--bag-compression zstd --dir " + kRoot.fresh("cmp_zstd").string());
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("zstd"));
  EXPECT_THAT(r.output, HasSubstr("none"));
}

TEST(RunBag, MissingWriterIsAClearError) {
  const fs::path run = kRoot.fresh("no_writer");
  const Result r =
      amflow("run " + kOutdoor + " -q --bag --set clock.duration=0.1 --run-dir " + run.string(),
             "AMFLOW_BAG_WRITER=/nonexistent/amflow-bag-writer");
  EXPECT_EQ(r.rc, 1);
  EXPECT_THAT(r.output, HasSubstr("error: --bag: the bag writer /nonexistent/amflow-bag-writer "
                                  "is not there (build the amflow_bag_writer target)"));
  EXPECT_FALSE(fs::exists(run / "run.db")) << "nothing runs without its bag";
  fs::remove_all(run);
}

TEST(RunBag, BagThatCannotBeCreatedIsAClearError) {
  // Root ignores permissions, so something in the way stands for a folder
  // that is not writable: a directory where the bag goes.
  const fs::path run = kRoot.fresh("in_the_way");
  fs::create_directories(run / "run.bag.active");
  const Result r =
      amflow("run " + kOutdoor + " -q --bag --set clock.duration=0.1 --run-dir " + run.string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_THAT(r.output,
              HasSubstr("error: --bag: bag " + (run / "run.bag").string() +
                        ": BagWriter: cannot create '" + (run / "run.bag.active").string() + "'"));
  fs::remove_all(run);
}

TEST(RunBag, BadOptionsAreClearErrors) {
  const fs::path run = kRoot.fresh("options");
  Result r =
      amflow("run " + kOutdoor + " -q --bag --bag-compression zstd --run-dir " + run.string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.output, HasSubstr("--bag-compression: 'zstd' is not one of none, lz4, bz2"));
  r = amflow("run " + kOutdoor + " -q --bag --bag-topics sim.nope --run-dir " + run.string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.output, HasSubstr("--bag-topics: node 'sim' has no output 'nope' (outputs: imu"));
  r = amflow("run " + kOutdoor + " -q --bag --bag-topics sim.task --run-dir " + run.string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.output, HasSubstr("--bag-topics: sim.task is amflow.msgs.TaskStatus, which has "
                                  "no ROS type"));
  fs::remove_all(run);
}

// The writer on its own, fed bytes that are not a valid stream.
Result writer(const std::string& input_file) {
  return sh(std::string(AMFLOW_BAG_WRITER_EXE) + " < " + input_file);
}

TEST(RunBag, WriterRejectsMalformedStreams) {
  const fs::path dir = kRoot.fresh("malformed");
  fs::create_directories(dir);
  const fs::path in = dir / "in";
  std::ofstream(in) << "garbage that is no stream";
  Result r = writer(in.string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_THAT(r.output, HasSubstr("not an amflow bag record stream"));

  // A valid start, a message on an undeclared topic: an error, and the bag
  // written so far is closed (valid, renamed).
  std::vector<std::uint8_t> s(std::begin(wire::kMagic), std::end(wire::kMagic));
  wire::append_record(s, wire::Kind::kOpen, wire::OpenRecord{(dir / "m.bag").string(), 0});
  wire::append_record(s, wire::Kind::kTopic,
                      wire::TopicRecord{0, wire::Payload::kImu, "/imu", "", ""});
  wire::append_message(s, 0, ImuData{0, {0, 0, 0}, {0, 0, 9.81}});
  wire::append_message(s, 5, ImuData{});
  std::ofstream(in, std::ios::binary)
      .write(reinterpret_cast<const char*>(s.data()), static_cast<std::streamsize>(s.size()));
  r = writer(in.string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_THAT(r.output, HasSubstr("record 3: undeclared topic id 5"));
  EXPECT_TRUE(fs::exists(dir / "m.bag"));

  // A message that decodes but does not convert (an image whose bytes miss
  // its size) is skipped and counted; the rest is written.
  std::vector<std::uint8_t> b(std::begin(wire::kMagic), std::end(wire::kMagic));
  wire::append_record(b, wire::Kind::kOpen, wire::OpenRecord{(dir / "skip.bag").string(), 1});
  wire::append_record(b, wire::Kind::kTopic,
                      wire::TopicRecord{0, wire::Payload::kImage, "/camera", "", ""});
  wire::append_message(b, 0, ImageData{0, 4, 4, 3, std::vector<std::uint8_t>(48, 7)});
  wire::append_message(b, 0, ImageData{100, 4, 4, 3, std::vector<std::uint8_t>(47, 7)});
  wire::append_message(b, 0, ImageData{200, 4, 4, 3, std::vector<std::uint8_t>(48, 9)});
  wire::append_end(b);
  std::ofstream(in, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  r = writer(in.string());
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("\"messages\":2"));
  EXPECT_THAT(r.output, HasSubstr("\"skipped\":1"));
  EXPECT_THAT(r.output, HasSubstr("data holds 47 bytes"));
  EXPECT_TRUE(fs::exists(dir / "skip.bag"));

  // A record cut short (the stream of a killed amflow): the bag is closed
  // with the messages before it, reported unfinished.
  s.resize(s.size() - 10);
  std::ofstream(in, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(s.data()), static_cast<std::streamsize>(s.size()));
  r = writer(in.string());
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("\"unfinished\":true"));
  EXPECT_THAT(r.output, HasSubstr("\"messages\":1"));
  EXPECT_THAT(r.output, HasSubstr("\"cut_record\":true"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace amflow::ros_bridge
