// The `bag_player` node end to end, through the amflow command: the bag of a
// short outdoor main-job run replayed through the LIO (pipelines/ros/
// lio_replay.yaml) reproduces that run's estimator.state exactly, compared
// in both run.db files with sqlite3 (compare_series.py, no amflow code); a
// bag written by python3-rosbag plays on every output; bad input is a located
// configuration error or a flagged, counted condition; a bag cut off
// mid-recording plays its whole chunks (counts from `rosbag reindex` of the
// same file) and says what is lost; `amflow export tum --stamps bag` writes
// the bag's own header stamps, to the ns.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "amflow/ros_bridge/bag.hpp"
#include "recording_bag.hpp"
#include "test_support.hpp"

namespace amflow::ros_bridge {
namespace {

using test::Result;
using test::sh;

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::ContainsRegex;
using ::testing::HasSubstr;

constexpr const char* kPython = "/usr/bin/python3";
const std::string kSource = AMFLOW_SOURCE_DIR;
const std::string kOutdoor = kSource + "/pipelines/peg_in_hole_outdoor.yaml";
const std::string kReplay = kSource + "/pipelines/ros/lio_replay.yaml";
const std::string kTestDir = AMFLOW_ROS_TEST_DIR;



Result amflow(const std::string& args) { return sh(AMFLOW_EXE " " + args); }

const test::TempRoot kRoot("amflow_bag_player_");


std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), {}};
}

json metrics(const fs::path& run) {
  const json j = json::parse(read_text(run / "metrics.json"), nullptr, false);
  EXPECT_TRUE(j.is_object()) << run;
  return j.contains("metrics") ? j["metrics"] : j;
}

double metric(const json& m, const std::string& key) {
  if (!m.contains(key)) {
    ADD_FAILURE() << "no metric " << key << " in " << m.dump();
    return -1;
  }
  return m[key].get<double>();
}

std::string python_rosbag_missing() {
  const Result r = sh(std::string(kPython) + " -c 'import rosbag, sqlite3, sensor_msgs.msg'");
  return r.rc == 0 ? "" : r.output;
}

// The error line of `amflow check`'s output from "nodes." on (the location
// before it is the YAML's or the command line's).
std::string error_line(const std::string& out) {
  const auto e = out.find("error: nodes.");
  if (e == std::string::npos) return "<no error in: " + out + ">";
  const auto end = out.find('\n', e);
  return out.substr(e + 7, end == std::string::npos ? std::string::npos : end - e - 7);
}

// ---------------------------------------------------------------- the LIO

TEST(BagPlayer, LioReplayOfAMainJobBagReproducesItsEstimate) {
  const fs::path run = kRoot.fresh("main_job"), replay = kRoot.fresh("lio_replay");
  Result r =
      amflow("run " + kOutdoor + " -q --bag --set clock.duration=3 --run-dir " + run.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  r = amflow("run " + kReplay + " -q --set nodes.replay.params.bag=" + (run / "run.bag").string() +
             " --run-dir " + replay.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const json m = metrics(replay);
  // Every IMU sample (200 Hz over [0, 3) s), scan (10 Hz) and mocap pose
  // (100 Hz) of the run, none out of order or failing to convert.
  EXPECT_EQ(metric(m, "replay.messages.imu"), 600);
  EXPECT_EQ(metric(m, "replay.messages.lidar"), 30);
  EXPECT_GE(metric(m, "replay.messages.pose"), 298);
  EXPECT_EQ(metric(m, "replay.out_of_order.imu"), 0);
  EXPECT_EQ(metric(m, "replay.out_of_order.lidar"), 0);
  EXPECT_EQ(metric(m, "replay.conversion_errors"), 0);
  EXPECT_EQ(metric(m, "replay.end_of_bag"), 1);
  EXPECT_EQ(metric(m, "estimator.scans"), metric(metrics(run), "estimator.scans"));

  r = sh(std::string(kPython) + " " + kTestDir + "/compare_series.py " + (run / "run.db").string() +
         " " + (replay / "run.db").string() + " ts:estimator.state");
  ASSERT_EQ(r.rc, 0) << r.output;
  const json c = json::parse(r.output, nullptr, false);
  ASSERT_TRUE(c.is_object()) << r.output;
  EXPECT_GT(c["rows"][0].get<int>(), 400);  // 200 Hz from ~0.5 s
  EXPECT_EQ(c["rows"][0], c["rows"][1]);
  EXPECT_TRUE(c["same_columns"].get<bool>()) << c.dump();
  EXPECT_TRUE(c["same_times"].get<bool>()) << c.dump();
  // Exactly: the bag carries every float bit for bit (the points' `t`
  // offsets too: float seconds to whole ns and back), each message comes out
  // on the tick it did in the run, and lio_replay.yaml gives the scans the
  // simulator's duration, which PointCloud2 does not carry (read as the last
  // point's offset, a float, the estimate differs by up to 2.1e-7).
  EXPECT_TRUE(c["first_diff"].is_null()) << c.dump();
  for (const auto& [col, d] : c["max_abs"].items()) EXPECT_EQ(d.get<double>(), 0.0) << col;
  fs::remove_all(run);
  fs::remove_all(replay);
}

// ------------------------------------------------- a bag of another tool

TEST(BagPlayer, PlaysEveryOutputFromABagPythonRosbagWrote) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path dir = kRoot.fresh("python_bag");
  fs::create_directories(dir);
  const fs::path bag = dir / "other.bag";
  Result r = sh(std::string(kPython) + " " + kTestDir + "/write_bag.py " + bag.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const fs::path pipe = dir / "play.yaml";
  std::ofstream(pipe)
      << "amflow: 2\nname: play\nplugins: [ros_bridge]\n"
         "clock: { mode: sim, duration: 5 }\n"
         "nodes:\n  replay:\n    type: bag_player\n    params:\n"
         "      bag: other.bag\n"  // relative: to the pipeline's folder
         "      imu_topic: /imu\n      lidar_topic: /ouster/points\n"
         "      camera_topic: /camera/bgr\n      joints_topic: /joint_states\n"
         "      state_topic: /odom\n      ground_truth_topic: /odom\n"
         "      pose_topic: /pose\n      ee_plan_topic: /plan\n"
         "      command_topic: /cmd/wrench\n      command_joints_topic: /cmd/joints\n"
         "      at_end: end_run\n"
         "record: [replay.imu, replay.lidar, replay.camera, replay.joints, "
         "replay.state, replay.ground_truth, replay.pose, replay.ee_plan, "
         "replay.command]\n";
  const fs::path run = dir / "run";
  r = amflow("run " + pipe.string() + " -q --run-dir " + run.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const json m = metrics(run);
  EXPECT_EQ(metric(m, "replay.messages.imu"), 3);
  for (const char* o :
       {"lidar", "camera", "joints", "state", "ground_truth", "pose", "ee_plan", "command"})
    EXPECT_EQ(metric(m, std::string("replay.messages.") + o), 1) << o;
  EXPECT_EQ(metric(m, "replay.conversion_errors"), 0);
  EXPECT_EQ(metric(m, "replay.end_of_bag"), 1);
  // Node time 0 is the first played stamp (the IMU's, 1 s): the IMU at 0,
  // 10, 20 ms; everything else at 5 s + 500 ns in the bag, 4.0000005 s here.
  r = sh(
      std::string(kPython) + " -c \"import sqlite3; d = sqlite3.connect('" +
      (run / "run.db").string() +
      "'); print([round(t * 1e3, 3) for (t,) in d.execute('SELECT t FROM \\\"ts:replay.imu\\\"')]);"
      " print([(round(t, 9), x) for t, x in d.execute('SELECT t, \\\"p.x\\\" FROM "
      "\\\"ts:replay.state\\\"')])\"");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("[0.0, 10.0, 20.0]"));
  EXPECT_THAT(r.output, HasSubstr("[(4.0000005, 7.0)]"));
  fs::remove_all(dir);
}

// ------------------------------------------------------------ bad input

class BagPlayerErrors : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = kRoot.fresh("errors");
    fs::create_directories(dir_);
    small_ = dir_ / "small.bag";
    BagWriter w(small_.string());
    for (int k = 0; k < 10; ++k) w.write("/sim/imu", ImuData{k * 5000000LL, {}, {0, 0, 9.81}});
    CloudData c;
    c.points.resize(2000);
    c.stamp_ns = 0;
    w.write("/sim/lidar", c);
    w.write("/sim/mocap", PoseData{});
    w.close();
  }
  // `amflow check` of lio_replay.yaml with these settings.
  static Result check(const std::string& sets) { return amflow("check " + kReplay + " " + sets); }
  static std::string with_bag(const fs::path& bag) {
    return "--set nodes.replay.params.bag=" + bag.string();
  }
  static inline fs::path dir_, small_;
};

TEST_F(BagPlayerErrors, TheShippedReplayWithoutABagSaysHowToGiveOne) {
  const Result r = check("");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_EQ(error_line(r.output),
            "nodes.replay.params.bag: configure failed: bag_player 'replay': no bag given; set "
            "one: --set nodes.replay.params.bag=RUN/run.bag");
}

TEST_F(BagPlayerErrors, ValidBagChecks) {
  const Result r = check(with_bag(small_));
  EXPECT_EQ(r.rc, 0) << r.output;
}

TEST_F(BagPlayerErrors, MissingFile) {
  const Result r = check("--set nodes.replay.params.bag=/nonexistent/run.bag");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_EQ(error_line(r.output),
            "nodes.replay.params.bag: configure failed: bag_player 'replay': bag "
            "'/nonexistent/run.bag': BagReader: '/nonexistent/run.bag' does not exist or is not "
            "a file");
}

TEST_F(BagPlayerErrors, NotABag) {
  const fs::path p = dir_ / "not_a_bag.bag";
  std::ofstream(p) << "run,seed\n1,2\n";
  const Result r = check(with_bag(p));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(
      error_line(r.output),
      HasSubstr("nodes.replay.params.bag: configure failed: bag_player 'replay': bag '" +
                p.string() + "': BagReader: '" + p.string() + "' is not a readable ROS 1 bag: "));
}

// Cut off before its first whole chunk, a bag leaves nothing to play: a
// located error that says where it ends (a bag cut later plays: below).
TEST_F(BagPlayerErrors, BagCutInsideItsHeaderOrOnlyChunkIsALocatedError) {
  const fs::path cut = dir_ / "truncated.bag";
  const std::string where =
      "nodes.replay.params.bag: configure failed: bag_player 'replay': bag '" + cut.string() +
      "': BagReader: '" + cut.string() + "' ";
  test::copy_head(small_, cut, 1000);
  Result r = check(with_bag(cut));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_EQ(error_line(r.output), where +
                                      "is cut off inside its file header: the file has 1000 "
                                      "bytes, the header record ends at byte 4117; no chunk is "
                                      "left to read");
  test::copy_head(small_, cut, 4117 + 500);
  r = check(with_bag(cut));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(
      error_line(r.output),
      ContainsRegex("^" + where +
                    "is cut off before its index \\(the file has 4617 bytes; its index was "
                    "to start at byte [0-9]+\\) and has no whole chunk, so no message to "
                    "read; lost: the last 500 bytes, from byte 4117: a chunk cut off after "
                    "[0-9]+ of its [0-9]+ bytes, (no whole message|[0-9]+ whole messages?)$"));
}

TEST_F(BagPlayerErrors, AbsentTopicListsTheBagsTopics) {
  const Result r = check(with_bag(small_) + " --set nodes.replay.params.lidar_topic=/x");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_EQ(error_line(r.output),
            "nodes.replay.params.lidar_topic: configure failed: bag_player 'replay': lidar_topic "
            "'/x': the bag has no such topic; it has: /sim/imu (sensor_msgs/Imu), /sim/lidar "
            "(sensor_msgs/PointCloud2), /sim/mocap (geometry_msgs/PoseStamped)");
}

TEST_F(BagPlayerErrors, TopicOfAnotherType) {
  const Result r = check(with_bag(small_) + " --set nodes.replay.params.lidar_topic=/sim/imu");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_EQ(error_line(r.output),
            "nodes.replay.params.lidar_topic: configure failed: bag_player 'replay': lidar_topic "
            "'/sim/imu': the topic is sensor_msgs/Imu, expected sensor_msgs/PointCloud2");
}

TEST_F(BagPlayerErrors, ConnectedOutputWithoutATopic) {
  const Result r = check(with_bag(small_) + " --set \"nodes.replay.params.pose_topic=''\"");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_EQ(error_line(r.output),
            "nodes.replay.params.pose_topic: configure failed: bag_player 'replay': output 'pose' "
            "is connected but pose_topic is empty: name the bag topic it plays");
}

// Time going backwards on a topic (another tool's bag: record times rise,
// a header stamp falls) and a message that does not convert: flagged in
// log.txt, counted, the message dropped, the rest played.
TEST_F(BagPlayerErrors, StampGoingBackwardsAndBadMessagesAreCountedAndDropped) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path bag = dir_ / "backwards.bag";
  const std::string script =
      "import rosbag, rospy, sys\n"
      "from sensor_msgs.msg import Imu, Image\n"
      "with rosbag.Bag(sys.argv[1], 'w') as b:\n"
      "    for rec, st in [(100, 100), (110, 110), (120, 105), (130, 130)]:\n"
      "        m = Imu(); m.header.stamp = rospy.Time(0, st * 1000000); m.linear_acceleration.z = "
      "9.8\n"
      "        b.write('/imu', m, rospy.Time(0, rec * 1000000))\n"
      "    for k, n in [(0, 12), (1, 5)]:\n"
      "        i = Image(); i.header.stamp = rospy.Time(0, (100 + 10 * k) * 1000000)\n"
      "        i.width, i.height, i.encoding, i.step = 2, 2, 'rgb8', 6\n"
      "        i.data = bytes(n)\n"
      "        b.write('/cam', i, i.header.stamp)\n";
  const fs::path py = dir_ / "write_backwards.py";
  std::ofstream(py) << script;
  Result r = sh(std::string(kPython) + " " + py.string() + " " + bag.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const fs::path pipe = dir_ / "backwards.yaml";
  std::ofstream(pipe) << "amflow: 2\nname: backwards\nplugins: [ros_bridge]\n"
                         "clock: { mode: sim, duration: 1 }\n"
                         "nodes:\n  replay:\n    type: bag_player\n    params:\n"
                         "      bag: backwards.bag\n      imu_topic: /imu\n"
                         "      camera_topic: /cam\n"
                         "record: [replay.imu, replay.camera]\n";
  const fs::path run = dir_ / "backwards_run";
  r = amflow("run " + pipe.string() + " -q --run-dir " + run.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const json m = metrics(run);
  EXPECT_EQ(metric(m, "replay.messages.imu"), 3);
  EXPECT_EQ(metric(m, "replay.out_of_order.imu"), 1);
  EXPECT_EQ(metric(m, "replay.messages.camera"), 1);
  EXPECT_EQ(metric(m, "replay.conversion_errors"), 1);
  const std::string log = read_text(run / "log.txt");
  EXPECT_THAT(log, HasSubstr("imu_topic '/imu': 1 messages stamped before the previous one of the "
                             "topic were dropped (the first at 0.105 s, after 0.11 s)"));
  EXPECT_THAT(log, HasSubstr("topic '/cam': the message recorded at 0.11 s does not convert; "
                             "skipped (counted in conversion_errors): "));
}

// ------------------------------------------ a bag cut off mid-recording

// The first 40% of a recording (a robot that lost power, a copy that
// stopped): played are its whole chunks, exactly what `rosbag reindex` of
// the same file keeps; the warning says what is lost, the metrics count it.
TEST(BagPlayer, ABagCutOffMidRecordingPlaysItsWholeChunksAndSaysWhatIsLost) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path dir = kRoot.fresh("cut_recording");
  fs::create_directories(dir);
  const fs::path whole = dir / "recording.bag", cut_bag = dir / "cut.bag";
  test::write_recording(whole);
  json layout;
  std::string why;
  const std::uintmax_t cut = test::cut_inside_a_chunk(whole, 0.4, &layout, &why);
  test::copy_head(whole, cut_bag, cut);
  ASSERT_TRUE(layout.is_object()) << why;
  ASSERT_TRUE(layout["cut_chunk"].is_number()) << "no cut inside a chunk: " << why;
  const std::size_t k = layout["cut_chunk"];
  const json& c = layout["chunks"][k];
  const auto pos = c["pos"].get<std::uint64_t>();

  const fs::path pipe = dir / "play.yaml";
  std::ofstream(pipe) << "amflow: 2\nname: play_cut\nplugins: [ros_bridge]\n"
                         "clock: { mode: sim, duration: 60 }\n"
                         "nodes:\n  replay:\n    type: bag_player\n    params:\n"
                         "      bag: "
                      << cut_bag.string()
                      << "\n      imu_topic: /imu\n      lidar_topic: /lidar\n"
                         "      at_end: end_run\n"
                         "record: [replay.imu, replay.lidar]\n";
  const fs::path run = dir / "run";
  const Result r = amflow("run " + pipe.string() + " -q --run-dir " + run.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const json m = metrics(run);
  const json& kept = layout["reindexed"];
  EXPECT_EQ(metric(m, "replay.messages.imu"), kept["/imu"].get<double>());
  EXPECT_EQ(metric(m, "replay.messages.lidar"), kept["/lidar"].get<double>());
  EXPECT_GT(kept["/imu"].get<int>(), 100);
  EXPECT_EQ(metric(m, "replay.end_of_bag"), 1);
  EXPECT_EQ(metric(m, "replay.bag_recovered"), 1);
  EXPECT_EQ(metric(m, "replay.bag_lost_bytes"), static_cast<double>(cut - pos));
  const auto lost = c["whole_before_cut"].get<std::uint64_t>();
  EXPECT_EQ(metric(m, "replay.bag_lost_messages"), static_cast<double>(lost));
  const std::uint64_t played =
      kept["/imu"].get<std::uint64_t>() + kept["/lidar"].get<std::uint64_t>();
  EXPECT_THAT(
      read_text(run / "log.txt"),
      HasSubstr("bag '" + cut_bag.string() + "' is cut off before its index (the file has " +
                std::to_string(cut) + " bytes; its index was to start at byte " +
                std::to_string(layout["index_pos"].get<std::uint64_t>()) + "): playing its " +
                std::to_string(k) + " whole chunks (" + std::to_string(played) +
                " messages on all topics); lost: the last " + std::to_string(cut - pos) +
                " bytes, from byte " + std::to_string(pos) + ": a chunk cut off after " +
                std::to_string(cut - c["data_pos"].get<std::uint64_t>()) + " of its " +
                std::to_string(c["data_size"].get<std::uint64_t>()) + " bytes, " +
                std::to_string(lost) +
                " whole messages (counted in replay.bag_lost_bytes and "
                "replay.bag_lost_messages); `rosbag reindex` repairs its index, of these same "
                "chunks"));
  // A topic the whole chunks do not hold: absent, and the list says whose
  // topics it is.
  const Result absent =
      amflow("check " + pipe.string() + " --set nodes.replay.params.imu_topic=/x");
  EXPECT_EQ(absent.rc, 2) << absent.output;
  EXPECT_THAT(
      error_line(absent.output),
      HasSubstr("imu_topic '/x': the bag has no such topic; it has: /imu (sensor_msgs/Imu), "
                "/lidar (sensor_msgs/PointCloud2) (those of its " +
                std::to_string(k) + " whole chunks: the bag is cut off before its index ("));
  // The IMU samples played are the recording's first ones, 5 ms apart from
  // node time 0 (the first).
  const Result q = sh(std::string(kPython) + " -c \"import sqlite3; d = sqlite3.connect('" +
                      (run / "run.db").string() +
                      "'); t = [t for (t,) in d.execute('SELECT t FROM \\\"ts:replay.imu\\\"')]; "
                      "print(len(t), max(abs(x - 0.005 * k) for k, x in enumerate(t)))\"");
  ASSERT_EQ(q.rc, 0) << q.output;
  std::size_t rows = 0;
  double worst = 1.0;
  ASSERT_EQ(std::sscanf(q.output.c_str(), "%zu %lf", &rows, &worst), 2) << q.output;
  EXPECT_EQ(rows, kept["/imu"].get<std::size_t>());
  EXPECT_LT(worst, 1e-12);
  fs::remove_all(dir);
}

// ------------------------------------------------ the bag's own stamps

// `amflow export tum --stamps bag`: the files' t are the bag's header stamps,
// digit for digit (a robot's clock, ns that a double in s would round off),
// for the played messages (start_offset drops the first ones).
TEST(BagPlayer, ExportTumWithBagStampsWritesTheBagsHeaderStamps) {
  if (const std::string why = python_rosbag_missing(); !why.empty())
    GTEST_SKIP() << kPython << " cannot import rosbag: " << why;
  const fs::path dir = kRoot.fresh("tum_stamps");
  fs::create_directories(dir);
  const fs::path bag = dir / "robot.bag", py = dir / "write.py";
  // Odometry every 10 ms + 1 ns from 1700000000.123456789 s, poses 3 ms
  // after each; x = k. Prints every stamp in ns.
  std::ofstream(py) << "import json, rosbag, rospy, sys\n"
                       "from nav_msgs.msg import Odometry\n"
                       "from geometry_msgs.msg import PoseStamped\n"
                       "out = {'/odom': [], '/pose': []}\n"
                       "with rosbag.Bag(sys.argv[1], 'w') as b:\n"
                       "    for k in range(30):\n"
                       "        ns = 1700000000123456789 + k * 10000001\n"
                       "        o = Odometry(); o.header.stamp = rospy.Time(0, ns)\n"
                       "        o.pose.pose.position.x = k; o.pose.pose.orientation.w = 1\n"
                       "        b.write('/odom', o, o.header.stamp)\n"
                       "        p = PoseStamped(); p.header.stamp = rospy.Time(0, ns + 3000000)\n"
                       "        p.pose.position.x = k; p.pose.orientation.w = 1\n"
                       "        b.write('/pose', p, p.header.stamp)\n"
                       "        out['/odom'].append(o.header.stamp.to_nsec())\n"
                       "        out['/pose'].append(p.header.stamp.to_nsec())\n"
                       "print(json.dumps(out))\n";
  Result r = sh(std::string(kPython) + " " + py.string() + " " + bag.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const json stamps = json::parse(r.output, nullptr, false);
  ASSERT_TRUE(stamps.is_object()) << r.output;
  const fs::path pipe = dir / "play.yaml";
  std::ofstream(pipe) << "amflow: 2\nname: tum_stamps\nplugins: [ros_bridge]\n"
                         "clock: { mode: sim, duration: 60 }\n"
                         "nodes:\n  replay:\n    type: bag_player\n    params:\n"
                         "      bag: robot.bag\n      state_topic: /odom\n      pose_topic: /pose\n"
                         "      start_offset: 0.025\n      at_end: end_run\n"
                         "record: [replay.state, replay.pose]\n";
  const fs::path run = dir / "run";
  r = amflow("run " + pipe.string() + " -q --run-dir " + run.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  // Node time 0 is the first stamp plus start_offset, recorded exactly.
  const std::int64_t origin = stamps["/odom"][0].get<std::int64_t>() + 25000000;
  const json m = metrics(run);
  EXPECT_EQ(metric(m, "replay.bag_time_origin.sec"), static_cast<double>(origin / 1000000000));
  EXPECT_EQ(metric(m, "replay.bag_time_origin.nsec"), static_cast<double>(origin % 1000000000));

  auto first_column = [](const fs::path& file) {
    std::vector<std::string> out;
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);)
      if (!line.empty() && line[0] != '#') out.push_back(line.substr(0, line.find(' ')));
    return out;
  };
  auto format = [](std::int64_t ns, bool bag_time) {
    char b[40];
    if (bag_time)
      std::snprintf(b, sizeof b, "%lld.%09lld", static_cast<long long>(ns / 1000000000),
                    static_cast<long long>(ns % 1000000000));
    else
      std::snprintf(b, sizeof b, "%.9f", static_cast<double>(ns) * 1e-9);
    return std::string(b);
  };
  for (const bool bag_time : {true, false}) {
    const fs::path out = dir / (bag_time ? "tum_bag" : "tum_node");
    r = amflow("export tum " + run.string() + " --dir " + out.string() +
               (bag_time ? " --stamps bag" : ""));
    ASSERT_EQ(r.rc, 0) << r.output;
    for (const auto& [topic, series] :
         {std::pair{"/odom", "replay.state"}, std::pair{"/pose", "replay.pose"}}) {
      std::vector<std::string> expected;
      for (const auto& ns : stamps[topic])
        if (ns.get<std::int64_t>() >= origin)
          expected.push_back(format(ns.get<std::int64_t>() - (bag_time ? 0 : origin), bag_time));
      ASSERT_EQ(expected.size(), 27u) << topic;  // k = 3 .. 29
      EXPECT_EQ(first_column(out / (std::string(series) + ".tum")), expected)
          << series << (bag_time ? " in bag time" : " in node time");
      EXPECT_THAT(r.output,
                  HasSubstr("wrote " + (out / series).string() + ".tum: 27 poses of " + series +
                            (bag_time ? ", t: the stamps of replay's bag" : "") + "\n"));
    }
  }
  EXPECT_EQ(first_column(dir / "tum_bag" / "replay.state.tum").front(), "1700000000.153456792");

  // A node that replayed no bag, and a time that is none of these.
  r = amflow("export tum " + run.string() + " --stamps bag:estimator");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("error: " + run.string() +
                                  ": --stamps bag:estimator: node 'estimator' replayed no bag; "
                                  "the nodes that did: replay\n"));
  r = amflow("export tum " + run.string() + " --stamps utc");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("error: --stamps 'utc': not one of: node, bag, bag:<node>\n"));
  // A run that replays no bag (the main job, 0.1 s).
  const fs::path sim_run = dir / "sim_run";
  r = amflow("run " + kSource + "/pipelines/peg_in_hole_indoor.yaml -q --set clock.duration=0.1 " +
             "--run-dir " + sim_run.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  r = amflow("export tum " + sim_run.string() + " --stamps bag");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr("error: " + sim_run.string() +
                        ": --stamps bag: the run replays no bag (no bag_player recorded "
                        "the metric <node>.bag_time_origin.sec); valid: --stamps node\n"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace amflow::ros_bridge
