// Diffusion Policy timings: one inference (image encoding + all DDIM steps)
// and training throughput. Run on one core:
//   taskset -c 0 build/plugins/policy_diffusion/bench_policy --benchmark_format=json
// Uses the committed checkpoint (AMFLOW_POLICY_CHECKPOINT overrides); if it
// is absent, a freshly initialised network of the same configuration (the
// same arithmetic).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include "amflow/policy/trainer.hpp"
#include "amflow/rng.hpp"

#ifndef AMFLOW_POLICY_DEFAULT_CHECKPOINT
#define AMFLOW_POLICY_DEFAULT_CHECKPOINT ""
#endif

using namespace amflow;
using namespace amflow::policy;
namespace fs = std::filesystem;

namespace {

std::string checkpoint() {
  if (const char* e = std::getenv("AMFLOW_POLICY_CHECKPOINT"); e && *e) return e;
  if (fs::exists(AMFLOW_POLICY_DEFAULT_CHECKPOINT)) return AMFLOW_POLICY_DEFAULT_CHECKPOINT;
  const auto p = fs::temp_directory_path() / "amflow_bench_policy.pt";
  Normalizer n;
  n.lowdim_scale.assign(10, 1.0f);
  n.lowdim_offset.assign(10, 0.0f);
  n.action_scale.assign(10, 10.0f);
  n.action_offset.assign(10, 0.0f);
  save_initial_checkpoint(p.string(), PolicyConfig{}, n, 1);
  return p.string();
}

void BM_PolicyInference(benchmark::State& state) {
  DiffusionPolicyModel::set_num_threads(static_cast<int>(state.range(1)));
  auto m = DiffusionPolicyModel::load(checkpoint());
  m->set_backend(state.range(2) ? DiffusionPolicyModel::Backend::torch
                                : DiffusionPolicyModel::Backend::native);
  const PolicyConfig& c = m->config();
  Rng rng(1);
  std::vector<std::uint8_t> img(static_cast<std::size_t>(3 * c.image_width * c.image_height));
  for (auto& p : img) p = static_cast<std::uint8_t>(rng.uniform_int(0, 255));
  const std::uint8_t* imgs[2] = {img.data(), img.data()};
  std::vector<float> low(static_cast<std::size_t>(c.obs_horizon * c.lowdim_dim), 0.0f);
  std::vector<float> noise(static_cast<std::size_t>(c.horizon * c.action_dim)), out(noise.size());
  for (float& v : noise) v = static_cast<float>(rng.normal());
  const int steps = static_cast<int>(state.range(0));
  for (auto _ : state) {
    m->predict(imgs, low.data(), noise.data(), steps, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["parameters"] = static_cast<double>(m->num_parameters());
}
// Args: DDIM steps, libtorch threads, backend (0: native, the default;
// 1: torch, the U-Net in libtorch's modules, the baseline). Each native
// case beside its torch one, so the ratio is of the same minute.
BENCHMARK(BM_PolicyInference)
    ->ArgNames({"steps", "threads", "torch"})
    ->Args({8, 1, 1})
    ->Args({8, 1, 0})
    ->Args({16, 1, 1})
    ->Args({16, 1, 0})
    ->Args({8, 2, 1})
    ->Args({8, 2, 0})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// Training steps of the production configuration on synthetic demos
// (batch 64): items/s = training samples per second.
void BM_TrainThroughput(benchmark::State& state) {
  std::vector<Demo> demos(4);
  Rng rng(2);
  for (Demo& d : demos) {
    d.height = d.width = 96;
    for (int k = 0; k < 50; ++k) {
      for (int i = 0; i < 96 * 96 * 3; ++i)
        d.rgb.push_back(static_cast<std::uint8_t>(rng.uniform_int(0, 255)));
      for (int i = 0; i < 3; ++i) d.eef_pos.push_back(static_cast<float>(rng.uniform()));
      for (float v : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) d.eef_rot6d.push_back(v);
      d.gripper_width.push_back(0.02f);
      d.timestamp.push_back(0.1 * k);
      for (int i = 0; i < 3; ++i) d.actions.push_back(static_cast<float>(rng.uniform()));
      for (float v : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.02f}) d.actions.push_back(v);
    }
  }
  TrainConfig t;
  t.output_dir = (fs::temp_directory_path() / "amflow_bench_train").string();
  t.steps = 5;
  t.batch_size = 64;
  t.checkpoint_every = 0;
  t.resume = false;
  t.threads = static_cast<int>(state.range(0));
  double seconds = 0.0;
  for (auto _ : state) {
    const TrainSummary s = train(t, demos);
    seconds += s.seconds;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * t.steps * t.batch_size);
  state.counters["train_samples_per_s"] =
      static_cast<double>(state.iterations()) * t.steps * t.batch_size / seconds;
}
BENCHMARK(BM_TrainThroughput)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
