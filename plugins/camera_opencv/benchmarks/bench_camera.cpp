// The camera node's per-frame cost: decode (H.264, 640x480, FFmpeg through
// OpenCV) + centre crop + INTER_AREA resize to 96x96 + BGR->RGB, and the
// crop/resize alone. The clip is written by ffmpeg (installed by
// scripts/install_deps.sh all) into the temp folder. Run on one core:
//   taskset -c 0 build/plugins/camera_opencv/bench_camera
#include <benchmark/benchmark.h>

#include <numeric>
#include <vector>

#include "../tests/camera_test_media.hpp"
#include "amflow/camera/frame_source.hpp"

using namespace amflow::camera;

namespace {

void BM_DecodeCropResize640To96(benchmark::State& state) {
  SourceOptions o;
  o.source = test_media::testsrc_640_mp4();
  auto src = std::make_unique<FrameSource>(o);
  Frame f;
  for (auto _ : state) {
    if (!src->read(f)) {
      state.PauseTiming();
      src->rewind();
      state.ResumeTiming();
      src->read(f);
    }
    benchmark::DoNotOptimize(f.rgb.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DecodeCropResize640To96)->Unit(benchmark::kMicrosecond);

void BM_CropResize640To96(benchmark::State& state) {
  std::vector<std::uint8_t> bgr(640 * 480 * 3);
  std::iota(bgr.begin(), bgr.end(), 0);
  std::vector<std::uint8_t> out;
  const Crop crop = state.range(0) ? Crop::center : Crop::none;
  for (auto _ : state) {
    fit_bgr_frame(bgr.data(), 640, 480, 640 * 3, crop, 96, 96, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetLabel(state.range(0) ? "center" : "none");
}
BENCHMARK(BM_CropResize640To96)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
