// The network, its checkpoint and its training, through the torch-free API.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include "amflow/policy/trainer.hpp"
#include "amflow/rng.hpp"
#include "tiny_config.hpp"

using namespace amflow;
using namespace amflow::policy;
namespace fs = std::filesystem;

namespace {

using test::unit_normalizer;

fs::path temp_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / "amflow-tests" / ("policy_model." + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

PolicyConfig tiny() { return test::tiny_config(); }

// Toy demos: a bright square whose column says which way the EE moves.
std::vector<Demo> toy_demos(int n, int T) {
  std::vector<Demo> demos;
  Rng rng(3);
  for (int d = 0; d < n; ++d) {
    Demo m;
    m.height = m.width = 16;
    const double dir = d % 2 ? 1.0 : -1.0;
    for (int k = 0; k < T; ++k) {
      for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
          for (int ch = 0; ch < 3; ++ch) {
            const bool sq = y >= 6 && y < 10 && (dir > 0 ? x >= 10 : x < 6);
            m.rgb.push_back(static_cast<std::uint8_t>(sq ? 250 : 20 + rng.uniform_int(0, 10)));
          }
      const double y = dir * 0.01 * k;
      for (double v : {0.1 * k, y, 1.0}) m.eef_pos.push_back(static_cast<float>(v));
      for (float v : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) m.eef_rot6d.push_back(v);
      m.gripper_width.push_back(0.02f);
      m.timestamp.push_back(0.1 * k);
      for (double v : {0.1 * k + 0.05, y + dir * 0.005, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.02})
        m.actions.push_back(static_cast<float>(v));
    }
    demos.push_back(std::move(m));
  }
  return demos;
}

TrainConfig tiny_train(const fs::path& out, int steps) {
  TrainConfig t;
  t.model = tiny();
  t.output_dir = out.string();
  t.steps = steps;
  t.batch_size = 32;
  t.lr = 3e-3;
  t.warmup_steps = 10;
  t.log_every = 30;
  t.checkpoint_every = 0;
  t.seed = 1;
  return t;
}

std::vector<float> predict(DiffusionPolicyModel& m, std::uint64_t noise_seed, int steps = 4) {
  const PolicyConfig& c = m.config();
  std::vector<std::uint8_t> img(static_cast<std::size_t>(3 * c.image_height * c.image_width), 90);
  for (std::size_t i = 0; i < img.size(); i += 7) img[i] = 240;
  const std::uint8_t* imgs[2] = {img.data(), img.data()};
  std::vector<float> low(static_cast<std::size_t>(c.obs_horizon * c.lowdim_dim), 0.0f);
  low[3] = low[7] = low[13] = low[17] = 1.0f;
  Rng rng(noise_seed);
  std::vector<float> noise(static_cast<std::size_t>(c.horizon * c.action_dim));
  for (float& v : noise) v = static_cast<float>(rng.normal());
  std::vector<float> out(noise.size());
  m.predict(imgs, low.data(), noise.data(), steps, out.data());
  return out;
}

std::string error_of(const std::string& path) {
  try {
    DiffusionPolicyModel::load(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(PolicyModel, OverfitsAToyDatasetInAFewSeconds) {
  const auto dir = temp_dir("overfit");
  const TrainSummary s = train(tiny_train(dir, 300), toy_demos(4, 12));
  EXPECT_EQ(s.steps_done, 300);
  EXPECT_GT(s.parameters, 1000u);
  // DDPM noise-prediction loss starts near 1 (predicting zero) and must fall
  // (measured: ~1.0 over the first 30 steps, ~0.38 over the last 30).
  EXPECT_GT(s.first_loss, 0.8);
  EXPECT_LT(s.last_loss, 0.6 * s.first_loss) << s.first_loss << " -> " << s.last_loss;
  EXPECT_LT(s.last_loss, 0.55);
  EXPECT_TRUE(fs::exists(dir / "policy.pt"));
  EXPECT_TRUE(fs::exists(dir / "train_state.pt"));
}

TEST(PolicyModel, CheckpointRoundTripGivesIdenticalOutputs) {
  const auto dir = temp_dir("roundtrip");
  save_initial_checkpoint((dir / "a.pt").string(), tiny(), unit_normalizer(10, 10), 7);
  auto a = DiffusionPolicyModel::load((dir / "a.pt").string());
  a->save((dir / "b.pt").string());
  auto b = DiffusionPolicyModel::load((dir / "b.pt").string());
  const auto ya = predict(*a, 5), yb = predict(*b, 5);
  EXPECT_EQ(ya, yb);  // bit for bit
  // ... and the outputs do depend on the weights and on the noise.
  save_initial_checkpoint((dir / "c.pt").string(), tiny(), unit_normalizer(10, 10), 8);
  auto c = DiffusionPolicyModel::load((dir / "c.pt").string());
  EXPECT_NE(predict(*c, 5), ya);
  EXPECT_NE(predict(*a, 6), ya);
}

TEST(PolicyModel, DdimSamplesStayInsideTheNormaliserLimits) {
  // clip_sample keeps the predicted x0 in [-1, 1] and the last DDIM step
  // returns x0 (alpha_prev = 1): un-normalised, every action lies within
  // the limits the normaliser was fitted to, even for untrained weights.
  const auto dir = temp_dir("limits");
  Normalizer n = unit_normalizer(10, 10);
  std::vector<float> lo(10), hi(10);
  for (int k = 0; k < 10; ++k) {
    lo[static_cast<std::size_t>(k)] = -0.1f * (k + 1);
    hi[static_cast<std::size_t>(k)] = 0.05f * (k + 1);
  }
  Normalizer::limits(lo, hi, n.action_scale, n.action_offset);
  save_initial_checkpoint((dir / "p.pt").string(), tiny(), n, 3);
  auto m = DiffusionPolicyModel::load((dir / "p.pt").string());
  for (int steps : {1, 4, 8}) {
    const auto y = predict(*m, 11, steps);
    for (std::size_t i = 0; i < y.size(); ++i) {
      const std::size_t k = i % 10;
      EXPECT_GE(y[i], lo[k] - 1e-5f) << i;
      EXPECT_LE(y[i], hi[k] + 1e-5f) << i;
    }
  }
}

TEST(PolicyModel, ADimensionConstantInTrainingIsThatConstantWhateverTheNoise) {
  // The gripper width is 0.02 m in every demonstration: its samples must
  // not jitter (the sampler's noise in that dimension was never trained out).
  const auto dir = temp_dir("constant");
  Normalizer n = unit_normalizer(10, 10);
  std::vector<float> lo(10, -0.1f), hi(10, 0.1f);
  lo[9] = hi[9] = 0.02f;
  Normalizer::limits(lo, hi, n.action_scale, n.action_offset);
  n.action_constant.assign(10, 0.0f);
  n.action_constant[9] = 1.0f;
  save_initial_checkpoint((dir / "k.pt").string(), tiny(), n, 4);
  auto m = DiffusionPolicyModel::load((dir / "k.pt").string());
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto y = predict(*m, seed, 4);
    bool others_move = false;
    for (std::size_t i = 0; i < y.size(); ++i) {
      if (i % 10 == 9)
        EXPECT_FLOAT_EQ(y[i], 0.02f) << i;
      else
        others_move = others_move || std::abs(y[i]) > 1e-4f;
    }
    EXPECT_TRUE(others_move);
  }
}

TEST(PolicyModel, LimitsNormaliserMapsTheRangeToPlusMinusOne) {
  std::vector<float> scale, offset;
  Normalizer::limits({-2.0f, 0.5f, 3.0f}, {2.0f, 1.5f, 3.0f}, scale, offset);
  EXPECT_NEAR(-2.0f * scale[0] + offset[0], -1.0f, 1e-6);
  EXPECT_NEAR(2.0f * scale[0] + offset[0], 1.0f, 1e-6);
  EXPECT_NEAR(1.5f * scale[1] + offset[1], 1.0f, 1e-6);
  EXPECT_NEAR(3.0f * scale[2] + offset[2], 0.0f, 1e-6);  // constant dimension: to 0, scale 1
  EXPECT_FLOAT_EQ(scale[2], 1.0f);
}

TEST(PolicyModel, ResumedTrainingMatchesAnUninterruptedOne) {
  const auto demos = toy_demos(2, 10);
  const auto d1 = temp_dir("straight"), d2 = temp_dir("resumed");
  train(tiny_train(d1, 20), demos);
  TrainConfig part = tiny_train(d2, 20);
  part.stop_at = 10;
  train(part, demos);
  TrainConfig more = tiny_train(d2, 20);
  const TrainSummary s = train(more, demos);
  EXPECT_EQ(s.start_step, 10);
  EXPECT_EQ(s.steps_done, 10);
  auto a = DiffusionPolicyModel::load((d1 / "policy.pt").string());
  auto b = DiffusionPolicyModel::load((d2 / "policy.pt").string());
  EXPECT_EQ(predict(*a, 2), predict(*b, 2));
}

TEST(PolicyModel, TrainingStoppedBySignalSavesItsStateAndResumesExactly) {
  // should_stop is what SIGINT/SIGTERM set in `amflow train`: polled before
  // every step; the 7th poll (before step 6) stops it with 6 steps saved.
  const auto demos = toy_demos(2, 10);
  const auto d1 = temp_dir("straight_sig"), d2 = temp_dir("stopped_sig");
  train(tiny_train(d1, 20), demos);
  int polls = 0;
  const TrainSummary stopped = train(tiny_train(d2, 20), demos, {}, [&] { return ++polls == 7; });
  EXPECT_TRUE(stopped.interrupted);
  EXPECT_EQ(stopped.steps_done, 6);
  ASSERT_TRUE(std::filesystem::exists(d2 / "train_state.pt"));
  const TrainSummary rest = train(tiny_train(d2, 20), demos);
  EXPECT_FALSE(rest.interrupted);
  EXPECT_EQ(rest.start_step, 6);
  EXPECT_EQ(rest.steps_done, 14);
  auto a = DiffusionPolicyModel::load((d1 / "policy.pt").string());
  auto b = DiffusionPolicyModel::load((d2 / "policy.pt").string());
  EXPECT_EQ(predict(*a, 2), predict(*b, 2));
}

TEST(PolicyModel, MissingCheckpointIsNamed) {
  EXPECT_TRUE(std::regex_search(error_of("/no/such/policy.pt"),
                                std::regex("checkpoint '/no/such/policy.pt' does not exist")));
}

TEST(PolicyModel, GarbageFileIsNotACheckpoint) {
  const auto p = temp_dir("garbage") / "policy.pt";
  std::ofstream(p) << "not a checkpoint";
  const std::string e = error_of(p.string());
  EXPECT_TRUE(std::regex_search(
      e, std::regex("checkpoint '.*garbage/policy.pt' is not a libtorch archive")))
      << e;
}

TEST(PolicyModel, WrongNormaliserSizeIsNamed) {
  const auto p = temp_dir("badnorm") / "policy.pt";
  save_initial_checkpoint(p.string(), tiny(), unit_normalizer(10, 7), 1);
  const std::string e = error_of(p.string());
  EXPECT_TRUE(std::regex_search(e, std::regex("checkpoint '.*badnorm/policy.pt': normaliser "
                                              "'normalizer.action_scale' has shape \\[7\\] but the "
                                              "config's action_dim is 10")))
      << e;
}

TEST(PolicyModel, InvalidConfigIsRefusedWithTheField) {
  PolicyConfig c = tiny();
  c.horizon = 12;
  std::string why;
  EXPECT_FALSE(c.is_valid(&why));
  EXPECT_TRUE(std::regex_search(why, std::regex("horizon must be a power of two"))) << why;
  EXPECT_THROW(save_initial_checkpoint("/tmp/never.pt", c, unit_normalizer(10, 10), 1),
               std::invalid_argument);
}

// Config texts a corrupt checkpoint could hold (fuzz_policy_config): refused
// with the field, before any network is sized by them.
TEST(PolicyModel, ConfigWithMoreLevelsThanBitsIsRefusedNotShifted) {
  PolicyConfig c = tiny();
  c.down_dims.assign(40, 8);  // horizon >> 39 was undefined behaviour
  std::string why;
  EXPECT_FALSE(c.is_valid(&why));
  EXPECT_TRUE(std::regex_search(why, std::regex("more than 16 encoder_channels or down_dims")))
      << why;
  c.down_dims.assign(9, 8);  // 16 >> 8 == 0
  EXPECT_FALSE(c.is_valid(&why));
  EXPECT_TRUE(std::regex_search(why, std::regex("too many down_dims levels for horizon"))) << why;
}

TEST(PolicyModel, ConfigWithAnOversizedDimensionIsRefused) {
  PolicyConfig c = tiny();
  c.down_dims = {64, 1000000};
  std::string why;
  EXPECT_FALSE(c.is_valid(&why));
  EXPECT_TRUE(std::regex_search(
      why, std::regex("a channel count of 1000000 is larger than 4096 \\(a corrupt config\\?\\)")))
      << why;
  c = tiny();
  c.image_feature_dim = 2000000000;
  EXPECT_FALSE(c.is_valid(&why));
  EXPECT_TRUE(
      std::regex_search(why, std::regex("image_feature_dim = 2000000000 is larger than 4096")))
      << why;
}

TEST(PolicyModel, ConfigTextRoundTrips) {
  PolicyConfig c = tiny();
  c.action_dt = 0.05;
  const PolicyConfig d = PolicyConfig::from_text(c.to_text());
  EXPECT_EQ(d.to_text(), c.to_text());
  EXPECT_EQ(d.down_dims, c.down_dims);
  EXPECT_THROW(PolicyConfig::from_text("horizon 16\nbogus 3\n"), std::runtime_error);
}

TEST(TrainConfig, UnknownKeyIsLocated) {
  const auto dir = temp_dir("yaml");
  std::ofstream(dir / "train.yaml") << "dataset: d.h5\noutput_dir: out\nstepz: 10\n";
  try {
    load_train_config((dir / "train.yaml").string());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(e.what(),
                                  std::regex("train.yaml:3:1: stepz: unknown key; known: .*steps")))
        << e.what();
  }
}

TEST(TrainConfig, RelativePathsAreAgainstTheConfigFolder) {
  const auto dir = temp_dir("yaml_paths");
  std::ofstream(dir / "train.yaml")
      << "dataset: data/d.h5\noutput_dir: out\nsteps: 3\nmodel: { down_dims: [32, 64] }\n";
  const TrainConfig c = load_train_config((dir / "train.yaml").string());
  EXPECT_EQ(c.dataset, (dir / "data/d.h5").string());
  EXPECT_EQ(c.output_dir, (dir / "out").string());
  EXPECT_EQ(c.steps, 3);
  EXPECT_EQ(c.model.down_dims, (std::vector<int>{32, 64}));
}

TEST(TrainConfig, ColorJitterIsReadAndCheckedWithItsLocation) {
  const auto dir = temp_dir("yaml_jitter");
  std::ofstream(dir / "train.yaml") << "dataset: d.h5\noutput_dir: out\n"
                                       "color_jitter: {brightness: 0.3, contrast: 0.4, "
                                       "saturation: 0.5, hue: 0.08}\n";
  const TrainConfig c = load_train_config((dir / "train.yaml").string());
  EXPECT_DOUBLE_EQ(c.color_jitter.brightness, 0.3);
  EXPECT_DOUBLE_EQ(c.color_jitter.contrast, 0.4);
  EXPECT_DOUBLE_EQ(c.color_jitter.saturation, 0.5);
  EXPECT_DOUBLE_EQ(c.color_jitter.hue, 0.08);
  for (const auto& [text, pattern] : std::vector<std::pair<std::string, std::string>>{
           {"color_jitter: {hue: 0.7}",
            "train.yaml:3:21: color_jitter.hue: must be in \\[0, 0.5\\]"},
           {"color_jitter: {brightnes: 0.3}",
            "train.yaml:3:16: color_jitter.brightnes: unknown key; known: brightness"},
           {"color_jitter: {contrast: -1}", "color_jitter.contrast: must be in \\[0, 10\\]"},
           {"color_jitter: 0.3", "train.yaml:3:15: color_jitter: expected a mapping"}}) {
    std::ofstream(dir / "train.yaml") << "dataset: d.h5\noutput_dir: out\n" << text << "\n";
    try {
      load_train_config((dir / "train.yaml").string());
      ADD_FAILURE() << "no error for " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern))) << e.what();
    }
  }
}

TEST(PolicyModel, ColorJitterChangesTheTrainingImagesOnlyWhenOn) {
  const auto demos = toy_demos(2, 10);
  const auto d0 = temp_dir("jitter_off"), d1 = temp_dir("jitter_zero"), d2 = temp_dir("jitter_on");
  train(tiny_train(d0, 10), demos);
  TrainConfig zero = tiny_train(d1, 10);
  zero.color_jitter = ColorJitter{};  // explicitly off: the same run
  train(zero, demos);
  TrainConfig on = tiny_train(d2, 10);
  on.color_jitter = ColorJitter{.brightness = 0.3, .contrast = 0.4, .saturation = 0.5, .hue = 0.08};
  train(on, demos);
  auto a = DiffusionPolicyModel::load((d0 / "policy.pt").string());
  auto b = DiffusionPolicyModel::load((d1 / "policy.pt").string());
  auto c = DiffusionPolicyModel::load((d2 / "policy.pt").string());
  EXPECT_EQ(predict(*a, 2), predict(*b, 2));
  EXPECT_NE(predict(*a, 2), predict(*c, 2));
}

TEST(PolicyModel, OverfitsTheToyDatasetWithColorJitterToo) {
  const auto dir = temp_dir("overfit_jitter");
  TrainConfig t = tiny_train(dir, 300);
  t.color_jitter = ColorJitter{.brightness = 0.3, .contrast = 0.4, .saturation = 0.5, .hue = 0.08};
  const TrainSummary s = train(t, toy_demos(4, 12));
  EXPECT_LT(s.last_loss, 0.6 * s.first_loss) << s.first_loss << " -> " << s.last_loss;
}

TEST(PolicyModel, KeypointEncoderTrainsRoundTripsAndKeepsOldConfigTexts) {
  PolicyConfig c = tiny();
  EXPECT_EQ(c.to_text().find("keypoints"), std::string::npos);  // old texts unchanged
  c.keypoints = 6;
  EXPECT_EQ(PolicyConfig::from_text(c.to_text()).keypoints, 6);
  c.keypoints = -1;
  std::string why;
  EXPECT_FALSE(c.is_valid(&why));
  EXPECT_TRUE(std::regex_search(why, std::regex("keypoints must be >= 0"))) << why;

  const auto dir = temp_dir("keypoints");
  TrainConfig t = tiny_train(dir, 300);
  t.model.keypoints = 6;
  const TrainSummary s = train(t, toy_demos(4, 12));
  EXPECT_LT(s.last_loss, 0.6 * s.first_loss) << s.first_loss << " -> " << s.last_loss;
  auto m = DiffusionPolicyModel::load((dir / "policy.pt").string());
  EXPECT_EQ(m->config().keypoints, 6);
  m->save((dir / "again.pt").string());
  auto m2 = DiffusionPolicyModel::load((dir / "again.pt").string());
  EXPECT_EQ(predict(*m, 5), predict(*m2, 5));
}
