// The camera node through the real loader and engine: file timing (frames
// at the node's time, skipped or not repeated as the rate asks, looping, the
// end of the file), live timing on a file paced on the wall clock (its end
// is a camera that stops: counted, reported, no crash), located errors, the
// shipped example, and the simulator's OSMesa camera still rendering in the
// same process as OpenCV (the isolation decision of docs/ros.md).
#include <gtest/gtest.h>

#include "camera_test_media.hpp"
#include "test_support.hpp"

using namespace amflow;
namespace media = amflow::camera::test_media;

namespace {

/// A camera node on `source` at `rate` for `duration` s, with a probe on
/// its images (value: the byte the probe measures the spread about).
std::string pipeline(const std::string& source, double rate, double duration,
                     const std::string& params = "", const std::string& clock = "sim",
                     int probe_value = 128) {
  return "amflow: 2\nplugins: [camera_opencv, testkit]\nclock: { mode: " + clock +
         ", duration: " + std::to_string(duration) + ", seed: 1 }\nnodes:\n  cam:\n" +
         "    type: camera\n    rate: " + std::to_string(rate) + "\n    params: { source: '" +
         source + "'" + (params.empty() ? "" : ", " + params) + " }\n" +
         "  probe: { type: image_probe, trigger: image, inputs: { image: cam.image }, params: { "
         "value: " +
         std::to_string(probe_value) + " } }\nrecord: [cam.image, cam.frame_age]\n";
}

}  // namespace

TEST(CameraPipeline, FileTimingPublishesEachFrameOnceAtItsTime) {
  // 30 frames at 10 fps; the node at 10 Hz for 5 s: every frame, then the end.
  auto l = test::load_text(pipeline(media::colors_mp4(), 10, 5.0));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("cam.frames"), 30.0);
  EXPECT_EQ(r.metrics.at("cam.frames_skipped"), 0.0);
  EXPECT_EQ(r.metrics.at("cam.end_of_file"), 1.0);
  EXPECT_EQ(r.metrics.at("probe.count"), 30.0);
  EXPECT_EQ(r.metrics.at("probe.black"), 0.0);
  // The node's ticks fall on the frames' timestamps: no age.
  EXPECT_NEAR(r.metrics.at("cam.frame_age_max_ms"), 0.0, 1e-6);
  EXPECT_EQ(test::series(l->recorder, "cam.image").values.size() /
                test::series(l->recorder, "cam.image").columns.size(),
            30u);
}

TEST(CameraPipeline, FileTimingSkipsFramesBelowTheFileRateAndNeverRepeatsAbove) {
  {
    auto l = test::load_text(pipeline(media::colors_mp4(), 5, 5.0));
    const RunResult r = l->run();
    ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
    EXPECT_EQ(r.metrics.at("cam.frames"), 15.0);
    EXPECT_EQ(r.metrics.at("cam.frames_skipped"), 14.0);  // the last frame's successor never came
  }
  auto l = test::load_text(pipeline(media::colors_mp4(), 40, 5.0));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("cam.frames"), 30.0);
  EXPECT_EQ(r.metrics.at("cam.frames_skipped"), 0.0);
  EXPECT_EQ(r.metrics.at("probe.count"), 30.0);
}

TEST(CameraPipeline, LoopPlaysTheFileAgainAndStartTimeDelaysIt) {
  auto l = test::load_text(pipeline(media::colors_mp4(), 10, 7.0, "loop: true"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("cam.frames"), 70.0);  // t = 0, 0.1, ..., 6.9 (the end excluded)
  EXPECT_EQ(r.metrics.at("cam.loops"), 2.0);
  EXPECT_EQ(r.metrics.at("cam.end_of_file"), 0.0);
  EXPECT_NEAR(r.metrics.at("cam.frame_age_max_ms"), 0.0, 1e-6);

  auto d = test::load_text(pipeline(media::colors_mp4(), 10, 2.0, "start_time: 1.0"));
  const RunResult rd = d->run();
  ASSERT_EQ(rd.status, RunStatus::kCompleted) << rd.message;
  EXPECT_EQ(rd.metrics.at("cam.frames"), 10.0);  // frames 0..9 at t = 1.0 .. 1.9
}

TEST(CameraPipeline, AtEndEndRunEndsTheRunWhenTheFileEnds) {
  auto l = test::load_text(pipeline(media::colors_mp4(), 10, 60.0, "at_end: end_run"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_TRUE(r.ended_early);
  EXPECT_NEAR(r.sim_time.seconds(), 3.0, 0.11);
  EXPECT_NE(r.message.find("end of file"), std::string::npos) << r.message;
}

TEST(CameraPipeline, PixelsArriveUnchangedInValueAfterTheResize) {
  // Lossless uniform grey 128: the probe's spread about 128 is (near) 0.
  auto l = test::load_text(pipeline(media::grey_mp4(), 10, 0.95, "width: 64, height: 48"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("probe.count"), 10.0);
  EXPECT_LT(r.metrics.at("probe.pixel_std"), 1.5);
  EXPECT_EQ(test::at(test::series(l->recorder, "cam.image"), 0, "width"), 64.0);
  EXPECT_EQ(test::at(test::series(l->recorder, "cam.image"), 0, "height"), 48.0);
}

TEST(CameraPipeline, LiveTimingOnAFileThatEndsIsACameraThatStopsCountedNotACrash) {
  // 30 frames over 3 s on the wall clock; the run lasts 4 s at 20 Hz.
  // The bounds below are the behaviour's, wide enough for a loaded machine:
  // how many frames a 20 Hz node sees and how old they are is the
  // scheduler's (the latency is in benchmarks, not here).
  auto l = test::load_text(
      pipeline(media::colors_mp4(), 20, 4.0, "timing: live, stall_timeout: 0.9", "realtime"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("cam.stopped"), 1.0);
  EXPECT_GE(r.metrics.at("cam.read_failures"), 1.0);
  EXPECT_GE(r.metrics.at("cam.frames"), 10.0);  // each new frame once; some lost to scheduling
  EXPECT_LE(r.metrics.at("cam.frames"), 30.0);  // never one frame twice
  EXPECT_EQ(r.metrics.at("probe.count"), r.metrics.at("cam.frames"));
  // A stop is not a stall: the second after the file's end would be one.
  EXPECT_EQ(r.metrics.at("cam.stalls"), 0.0);
  // The newest frame, stamped at its arrival: one held back would age by
  // the frames that came after it (seconds by the file's end).
  EXPECT_LT(r.metrics.at("cam.frame_age_max_ms"), 1000.0);
}

TEST(CameraPipeline, ErrorsNameTheNodeAndTheParameter) {
  const std::string missing =
      test::config_error_of([] { test::load_text(pipeline("no_such_clip.mp4", 10, 1.0))->run(); });
  EXPECT_NE(missing.find("cam"), std::string::npos) << missing;
  EXPECT_NE(missing.find("source"), std::string::npos) << missing;
  EXPECT_NE(missing.find("no_such_clip.mp4' does not exist"), std::string::npos) << missing;

  const std::string dev = test::config_error_of(
      [] { test::load_text(pipeline("/dev/video_amflow_absent", 10, 1.0))->run(); });
  EXPECT_NE(dev.find("camera device '/dev/video_amflow_absent' does not exist"), std::string::npos)
      << dev;

  const std::string cap = test::config_error_of(
      [] { test::load_text(pipeline(media::colors_mp4(), 10, 1.0, "capture_width: 640"))->run(); });
  EXPECT_NE(cap.find("capture_width"), std::string::npos) << cap;
  EXPECT_NE(cap.find("applies to cameras only"), std::string::npos) << cap;
}

TEST(CameraPipeline, TheShippedExampleRuns) {
  auto l = test::load_file(AMFLOW_SOURCE_DIR "/pipelines/examples/camera_file.yaml");
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_GT(r.metrics.at("camera.frames"), 0.0);
  EXPECT_EQ(r.metrics.at("camera.frames_skipped"), 0.0);
}

// OpenCV's libraries pull libGLX into the process; the engine dlopens the
// plugin RTLD_LOCAL, so MuJoCo's GL loader still finds OSMesa's functions.
// In both load orders, the simulator's egocentric camera renders real
// images (not black, not uniform) beside the camera node.
TEST(CameraPipeline, TheSimulatorsOsmesaCameraRendersBesideTheCameraNode) {
  for (const std::string plugins :
       {"camera_opencv, sim_mujoco, testkit", "sim_mujoco, camera_opencv, testkit"}) {
    auto l = test::load_text(
        "amflow: 2\nplugins: [" + plugins +
        "]\nclock: { mode: sim, duration: 0.5, seed: 1 }\nnodes:\n"
        "  sim: { type: mujoco_sim, params: { world: indoor, randomize: false, enable_lidar: "
        "false, camera_rate: 10 } }\n"
        "  simprobe: { type: image_probe, trigger: image, inputs: { image: sim.camera } }\n"
        "  cam: { type: camera, rate: 10, params: { source: '" +
        media::colors_mp4() +
        "' } }\n"
        "  camprobe: { type: image_probe, trigger: image, inputs: { image: cam.image } }\n");
    const RunResult r = l->run();
    ASSERT_EQ(r.status, RunStatus::kCompleted) << plugins << ": " << r.message;
    EXPECT_GE(r.metrics.at("simprobe.count"), 5.0) << plugins;
    EXPECT_EQ(r.metrics.at("simprobe.black"), 0.0) << plugins;
    EXPECT_GT(r.metrics.at("simprobe.pixel_std"), 10.0) << plugins;  // a scene, not a flat fill
    EXPECT_EQ(r.metrics.at("camprobe.count"), 5.0) << plugins;       // t = 0 .. 0.4
  }
}
