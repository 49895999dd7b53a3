// The episode video: the `video:` section's checks, the frames a run writes
// (decoded back with OpenCV's VideoCapture), `amflow run --video` and
// `amflow report --video` on the simulator.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <regex>
#include <string>
#include <vector>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/video.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

const fs::path kFixtures = AMFLOW_TEST_PIPELINE_DIR;

using test::amflow_cli;

std::vector<cv::Mat> decode(const fs::path& file) {
  cv::VideoCapture cap(file.string(), cv::CAP_FFMPEG);
  std::vector<cv::Mat> frames;
  cv::Mat f;
  while (cap.isOpened() && cap.read(f)) frames.push_back(f.clone());
  return frames;
}

// Mean of a rectangle of a BGR frame, per channel.
cv::Scalar mean_of(const cv::Mat& f, cv::Rect r) { return cv::mean(f(r)); }

}  // namespace

TEST(Video, EveryErrorOfTheSectionIsLocatedAndReportedAtOnce) {
  const std::string err =
      test::config_error_of([&] { test::load_file(kFixtures / "invalid-video-several.yaml"); });
  for (const char* want : {
           R"(invalid-video-several.yaml:11:11: error: video.views\[0\]: node 'cam' has no output 'imag'; did you mean 'image'\?)",
           R"(invalid-video-several.yaml:11:21: error: video.views\[1\]: 'src.out' carries amflow.msgs.Scalar, not an image \(amflow.msgs.Image\); outputs that do: cam.image)",
           R"(invalid-video-several.yaml:11:30: error: video.views\[2\]: expected 'node.output', got)",
           R"(invalid-video-several.yaml:12:3: error: video.fsp: unknown key 'fsp'; did you mean 'fps'\?)",
           R"(invalid-video-several.yaml:13:11: error: video.height: must be an even number of pixels from 64 to 2160, got 65)",
           R"(invalid-video-several.yaml:14:11: error: video.status: 'cam.image' carries amflow.msgs.Image, not a task status)",
       })
    EXPECT_TRUE(std::regex_search(err, std::regex(want))) << want << "\n got:\n" << err;
}

TEST(Video, TaskPhasesFollowTheInsertionDepth) {
  EXPECT_STREQ(task_phase(false, -0.5), "approach");
  EXPECT_STREQ(task_phase(false, -0.05), "aligning");
  EXPECT_STREQ(task_phase(false, 0.0), "inserting");
  EXPECT_STREQ(task_phase(true, 0.02), "inserted");
}

// Two views of different sizes and rates: one frame per 0.1 s of sim time
// (t = 0 to 2 s inclusive), each view scaled to 64 px high keeping its
// aspect, its pixels where they should be after the codec's loss.
TEST(Video, FramesSitOnAGridOfSimTimeAndShowEveryView) {
  auto l = test::load_file(kFixtures / "valid-video.yaml");
  ASSERT_TRUE(l->graph.video.present);
  ASSERT_EQ(l->graph.video.views.size(), 2u);
  const fs::path dir = test::temp_dir("video-grid");
  const fs::path file = dir / "video.mp4";
  VideoStats st;
  {
    VideoRecorder v(l->graph.video, file, "valid-video, seed 1", false);
    EngineOptions o;
    for (std::size_t i = 0; i < 2; ++i)
      o.taps.emplace_back(l->graph.video.views[i], &v.view_input(i));
    Engine e(l->graph, std::move(o));
    const RunResult r = e.run();
    ASSERT_EQ(r.status, RunStatus::kCompleted);
    EXPECT_FALSE(fs::exists(dir / "video.part.mp4"));  // written under the temporary name
    st = v.finish(r.sim_time);
  }
  EXPECT_EQ(st.frames, 21u);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(dir / "video.part.mp4"));
  // 16x12 at 64 px high: 85 px, made even; 12x12: 64.
  EXPECT_EQ(st.width, 86 + 64);
  const int bar = st.height - 64;
  EXPECT_GE(bar, 44);
  const auto frames = decode(file);
  ASSERT_EQ(frames.size(), 21u);
  for (const cv::Mat& f : frames) {
    ASSERT_EQ(f.cols, st.width);
    ASSERT_EQ(f.rows, st.height);
    // Away from the labels (top left of each panel) and the borders.
    const cv::Scalar dark = mean_of(f, cv::Rect(20, bar + 30, 50, 30));
    const cv::Scalar bright = mean_of(f, cv::Rect(86 + 10, bar + 30, 44, 30));
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(dark[c], 40, 6);
      EXPECT_NEAR(bright[c], 200, 6);
    }
  }
  // The strip above the panels carries the time: text, not the background.
  cv::Mat strip;
  cv::cvtColor(frames[5](cv::Rect(0, 0, st.width, bar)), strip, cv::COLOR_BGR2GRAY);
  double lo = 0, hi = 0;
  cv::minMaxLoc(strip, &lo, &hi);
  EXPECT_GT(hi, 150) << "no overlay text in the strip";
}

TEST(Video, RunWithoutAVideoSectionSaysWhatToAdd) {
  const fs::path dir = test::temp_dir("video-none");
  const auto r = amflow_cli("run " + (kFixtures / "valid-faults.yaml").string() +
                            " --video --run-dir " + (dir / "run").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--video: the pipeline has no 'video:' section"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "run" / "video.mp4"));
}

// The simulator on its stand: `amflow run --video` writes the scene camera's
// render beside the egocentric one; `amflow report --video` simulates the
// run again and writes the same video.
TEST(Video, RunAndReportWriteTheEpisodeFromTheSimulator) {
  const fs::path dir = test::temp_dir("video-sim");
  const fs::path run = dir / "run";
  const auto r = amflow_cli("run " + (kFixtures / "video-sim.yaml").string() +
                            " --video --run-dir " + run.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::regex_search(r.output, std::regex("video: .*video.mp4, 21 frames at 20 fps")))
      << r.output;
  const auto first = decode(run / "video.mp4");
  ASSERT_EQ(first.size(), 21u);
  // 480x360 at 240 px high: 320 px; the 96x96 egocentric view: 240.
  EXPECT_EQ(first[0].cols, 320 + 240);
  const int bar = first[0].rows - 240;
  // The scene camera sees a scene (the wall, the vehicle, the ground), not
  // a uniform colour; so does the egocentric camera.
  cv::Scalar m, sd;
  cv::meanStdDev(first[10](cv::Rect(0, bar + 30, 320, 200)), m, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 15.0);
  cv::meanStdDev(first[10](cv::Rect(320, bar + 30, 240, 200)), m, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 15.0);

  fs::rename(run / "video.mp4", dir / "first.mp4");
  const auto rep = amflow_cli("report " + run.string() + " --video --no-plots");
  ASSERT_EQ(rep.status, 0) << rep.output;
  EXPECT_NE(rep.output.find("the re-run reproduced all"), std::string::npos) << rep.output;
  EXPECT_FALSE(fs::exists(run / ".video-rerun"));
  const auto again = decode(run / "video.mp4");
  ASSERT_EQ(again.size(), first.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    cv::Mat diff;
    cv::absdiff(first[i], again[i], diff);
    const cv::Scalar d = cv::mean(diff);
    EXPECT_LT(d[0] + d[1] + d[2], 1.5) << "frame " << i;
  }
}

TEST(Video, ReportRefusesAFolderThatIsNoEndedRun) {
  const fs::path dir = test::temp_dir("video-bad");
  test::write_file(dir / "pipeline.yaml", "amflow: 2\n");
  const auto r = amflow_cli("report " + dir.string() + " --video --no-plots");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("lacks metrics.json"), std::string::npos) << r.output;
}

// `amflow compare ... --video SEED`: the chosen seed's video in every
// variant's run folder, none for the other seeds.
TEST(Video, CompareRendersTheChosenSeedsOfEveryVariant) {
  const fs::path dir = test::temp_dir("video-compare");
  const auto r = amflow_cli("compare " + (kFixtures / "video-sim.yaml").string() +
                            " --variant still:nodes.sim.params.wind=off --variant "
                            "windy:nodes.sim.params.wind=on --seeds 2 --video 4 --no-plots -j 1 "
                            "--dir " + (dir / "cmp").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* v : {"still", "windy"}) {
    EXPECT_TRUE(fs::exists(dir / "cmp" / v / "seed4" / "video.mp4")) << v << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir / "cmp" / v / "seed3" / "video.mp4")) << v;
    EXPECT_EQ(decode(dir / "cmp" / v / "seed4" / "video.mp4").size(), 21u) << v;
  }
  const auto bad = amflow_cli("compare " + (dir / "cmp").string() + " --video 9 --no-plots");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("has no run of seed 9"), std::string::npos) << bad.output;
}
