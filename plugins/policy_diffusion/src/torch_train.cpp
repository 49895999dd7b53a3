// DDPM training of the policy network (torch_nets.hpp).
#include <ATen/CPUGeneratorImpl.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "amflow/policy/ddim.hpp"
#include "amflow/policy/representation.hpp"
#include "amflow/policy/archive_check.hpp"
#include "amflow/policy/trainer.hpp"
#include "amflow/rng.hpp"
#include "torch_nets.hpp"

namespace amflow::policy {
namespace {

namespace fs = std::filesystem;

// Every training sample, preprocessed once: frames [F, 3, H, W] uint8, the
// frame index of each observation step, normalised observation and action rows.
struct Samples {
  torch::Tensor frames, frame_idx, lowdim, actions;
  Normalizer norm;
  std::size_t n = 0;
};

Samples prepare(const std::vector<Demo>& demos, const PolicyConfig& c) {
  Samples s;
  std::size_t F = 0;
  for (const Demo& d : demos) {
    if (d.height != c.image_height || d.width != c.image_width)
      throw std::runtime_error("demo images are " + std::to_string(d.width) + "x" +
                               std::to_string(d.height) + " but the model config expects " +
                               std::to_string(c.image_width) + "x" +
                               std::to_string(c.image_height));
    F += d.size();
  }
  if (F == 0) throw std::runtime_error("the dataset has no samples");
  if (c.lowdim_dim != kPoseRowDim || c.action_dim != kPoseRowDim)
    throw std::runtime_error("the UMI representation has lowdim_dim = action_dim = 10");
  s.n = F;
  const int oh = c.obs_horizon, H = c.horizon, D = kPoseRowDim;
  std::vector<float> lowdim(F * static_cast<std::size_t>(oh * D)),
      actions(F * static_cast<std::size_t>(H * D));
  std::vector<std::int64_t> fidx(F * static_cast<std::size_t>(oh));
  s.frames = torch::empty({static_cast<long>(F), c.image_height, c.image_width, 3}, torch::kUInt8);
  std::size_t base = 0, k = 0;
  std::vector<std::size_t> fr(static_cast<std::size_t>(oh));
  for (const Demo& d : demos) {
    std::memcpy(s.frames.data_ptr<std::uint8_t>() +
                    base * static_cast<std::size_t>(c.image_height * c.image_width * 3),
                d.rgb.data(), d.rgb.size());
    for (std::size_t i = 0; i < d.size(); ++i, ++k) {
      make_sample(d, i, oh, H, &lowdim[k * static_cast<std::size_t>(oh * D)],
                  &actions[k * static_cast<std::size_t>(H * D)], fr.data());
      for (int j = 0; j < oh; ++j)
        fidx[k * static_cast<std::size_t>(oh) + static_cast<std::size_t>(j)] =
            static_cast<std::int64_t>(base + fr[static_cast<std::size_t>(j)]);
    }
    base += d.size();
  }
  s.frames = s.frames.permute({0, 3, 1, 2}).contiguous();
  auto minmax = [&](const std::vector<float>& v, std::vector<float>& scale,
                    std::vector<float>& offset, std::vector<float>* constant) {
    std::vector<float> lo(static_cast<std::size_t>(D), 1e30f),
        hi(static_cast<std::size_t>(D), -1e30f);
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::size_t dim = i % static_cast<std::size_t>(D);
      lo[dim] = std::min(lo[dim], v[i]);
      hi[dim] = std::max(hi[dim], v[i]);
    }
    Normalizer::limits(lo, hi, scale, offset);
    if (constant) {
      constant->assign(static_cast<std::size_t>(D), 0.0f);
      for (std::size_t dim = 0; dim < lo.size(); ++dim)
        if (static_cast<double>(hi[dim]) - lo[dim] < 1e-4) (*constant)[dim] = 1.0f;
    }
  };
  minmax(lowdim, s.norm.lowdim_scale, s.norm.lowdim_offset, nullptr);
  minmax(actions, s.norm.action_scale, s.norm.action_offset, &s.norm.action_constant);
  auto normalised = [&](const std::vector<float>& v, const std::vector<float>& scale,
                        const std::vector<float>& offset, long rows) {
    const torch::Tensor t =
        torch::from_blob(const_cast<float*>(v.data()), {static_cast<long>(F), rows, D}).clone();
    return t * nets::vec_tensor(scale) + nets::vec_tensor(offset);
  };
  s.lowdim = normalised(lowdim, s.norm.lowdim_scale, s.norm.lowdim_offset, oh);
  s.actions = normalised(actions, s.norm.action_scale, s.norm.action_offset, H);
  s.frame_idx = torch::from_blob(fidx.data(), {static_cast<long>(F), oh}, torch::kInt64).clone();
  return s;
}

double lr_at(const TrainConfig& c, int step) {
  if (step < c.warmup_steps) return c.lr * (step + 1) / c.warmup_steps;
  const double span = std::max(1, c.steps - c.warmup_steps);
  return c.lr * 0.5 * (1.0 + std::cos(M_PI * std::min(1.0, (step - c.warmup_steps) / span)));
}

// Diffusion Policy's EMA schedule (inv_gamma 1): 0 at the first step, then
// 1 - (1 + step)^-power, capped.
double ema_decay(const TrainConfig& c, int step) {
  if (step <= 0) return 0.0;
  return std::clamp(1.0 - std::pow(1.0 + step, -c.ema_power), 0.0, c.ema_max_decay);
}

void copy_params(torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard ng;
  auto src = from.parameters();
  auto dst = to.parameters();
  for (std::size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
}

void read_params(torch::serialize::InputArchive& a, torch::nn::Module& m, const std::string& prefix,
                 const std::string& where) {
  torch::NoGradGuard ng;
  for (auto& p : m.named_parameters()) {
    torch::Tensor t;
    if (!a.try_read(prefix + p.key(), t) || t.sizes() != p.value().sizes())
      throw std::runtime_error(where + ": missing or mis-shaped '" + prefix + p.key() + "'");
    p.value().copy_(t);
  }
}

}  // namespace

TrainSummary train(const TrainConfig& cfg, const std::vector<Demo>& given,
                   const std::function<void(const TrainProgress&)>& on_progress,
                   const std::function<bool()>& should_stop) {
  std::string why;
  if (!cfg.model.is_valid(&why)) throw std::runtime_error("model config: " + why);
  if (cfg.steps < 1 || cfg.batch_size < 1)
    throw std::runtime_error("steps and batch_size must be >= 1");
  at::set_num_threads(std::max(1, cfg.threads));
  std::vector<Demo> loaded;
  PolicyConfig mc = cfg.model;
  if (given.empty()) {
    DatasetInfo info;
    ReadOptions opts;
    opts.image_key = cfg.dataset_image_key;
    loaded = read_demos(cfg.dataset, &info, opts);
    mc.action_dt = 1.0 / info.action_rate_hz;  // actions are the dataset's samples
    if (cfg.max_demos > 0 && static_cast<std::size_t>(cfg.max_demos) < loaded.size())
      loaded.resize(static_cast<std::size_t>(cfg.max_demos));
  }
  const std::vector<Demo>& demos = given.empty() ? loaded : given;
  Samples S = prepare(demos, mc);

  torch::manual_seed(Rng::derive_seed(cfg.seed, "train.init"));  // weight initialisation
  nets::PolicyNet net(mc), ema(mc);
  copy_params(*net, *ema);
  torch::optim::AdamW opt(
      net->parameters(),
      torch::optim::AdamWOptions(cfg.lr).betas({0.95, 0.999}).weight_decay(cfg.weight_decay));
  const NoiseSchedule schedule(NoiseScheduleConfig{.num_train_timesteps = mc.num_train_timesteps});
  const torch::Tensor abar = nets::vec_tensor(schedule.alphas_cumprod());

  fs::create_directories(cfg.output_dir);
  const std::string state_path = (fs::path(cfg.output_dir) / "train_state.pt").string();
  const std::string policy_path = (fs::path(cfg.output_dir) / "policy.pt").string();
  TrainSummary sum;
  int step = 0;
  bool resumed = false;
  if (cfg.resume && fs::exists(state_path)) {
    // Before libtorch trusts its lengths.
    check_torch_archive_file(state_path, "training state '" + state_path + "'");
    torch::serialize::InputArchive a;
    a.load_from(state_path);
    c10::IValue v;
    a.read("config", v);
    if (v.toStringRef() != mc.to_text())
      throw std::runtime_error(
          "'" + state_path +
          "' was trained with another model config: delete it or set resume: false");
    a.read("step", v);
    step = static_cast<int>(v.toInt());
    read_params(a, *net, "model.", state_path);
    read_params(a, *ema, "ema.", state_path);
    torch::serialize::InputArchive oa;
    a.read("optimizer", oa);
    opt.load(oa);
    resumed = true;
  }
  sum.start_step = step;
  for (const auto& p : net->parameters()) sum.parameters += static_cast<std::size_t>(p.numel());
  sum.samples = S.n;

  auto save = [&](int at_step) {
    torch::serialize::OutputArchive a;
    a.write("config", c10::IValue(mc.to_text()));
    a.write("step", c10::IValue(static_cast<int64_t>(at_step)));
    nets::write_params(a, *net, "model.");
    nets::write_params(a, *ema, "ema.");
    torch::serialize::OutputArchive oa;
    opt.save(oa);
    a.write("optimizer", oa);
    const std::string tmp = state_path + ".tmp";
    a.save_to(tmp);
    fs::rename(tmp, state_path);
    const std::string ptmp = policy_path + ".tmp";
    nets::save_policy(ptmp, *ema, S.norm);
    fs::rename(ptmp, policy_path);
  };

  const auto t_start = std::chrono::steady_clock::now();
  const int B = cfg.batch_size, oh = mc.obs_horizon, crop = mc.crop;
  const int max_y = mc.image_height - crop, max_x = mc.image_width - crop;
  double window = 0.0;
  int window_n = 0;
  bool first_window = true;
  net->train();
  const int end = cfg.stop_at > 0 ? std::min(cfg.stop_at, cfg.steps) : cfg.steps;
  for (; step < end; ++step) {
    if (should_stop && should_stop()) {
      if (step > sum.start_step) save(step);
      sum.interrupted = true;
      break;
    }
    // Per-step generators derived from (seed, step): a resumed run draws the
    // same batches as an uninterrupted one.
    Rng rng(Rng::derive_seed(cfg.seed, "train.step." + std::to_string(step)));
    auto gen = at::detail::createCPUGenerator(rng.bits());
    std::vector<std::int64_t> idx(static_cast<std::size_t>(B));
    for (auto& i : idx) i = rng.uniform_int(0, static_cast<std::int64_t>(S.n) - 1);
    const torch::Tensor bi = torch::from_blob(idx.data(), {B}, torch::kInt64).clone();
    const torch::Tensor fi = S.frame_idx.index_select(0, bi).reshape({B * oh});
    const torch::Tensor raw = S.frames.index_select(0, fi);  // [B*oh, 3, H, W]
    std::vector<torch::Tensor> crops;
    crops.reserve(static_cast<std::size_t>(B * oh));
    for (int b = 0; b < B; ++b) {
      const auto y = rng.uniform_int(0, max_y),
                 x = rng.uniform_int(0, max_x);  // same crop for a sample's frames
      for (int j = 0; j < oh; ++j)
        crops.push_back(raw[b * oh + j].slice(1, y, y + crop).slice(2, x, x + crop));
    }
    const torch::Tensor imgs =
        torch::stack(crops).to(torch::kFloat32).div_(255.0f).reshape({B, oh, 3, crop, crop});
    if (cfg.color_jitter.enabled()) {
      // Its own generator: switching the jitter on or off leaves the batches,
      // crops and noise of every step as they were.
      Rng jr(Rng::derive_seed(cfg.seed, "train.jitter." + std::to_string(step)));
      float* px = imgs.data_ptr<float>();
      for (int b = 0; b < B; ++b) {
        const JitterFactors f = draw_jitter(cfg.color_jitter, [&] { return jr.uniform(); });
        for (int j = 0; j < oh; ++j)
          apply_color_jitter(px + static_cast<std::ptrdiff_t>(b * oh + j) * 3 * crop * crop, crop,
                             crop, f);
      }
    }
    const torch::Tensor lowdim = S.lowdim.index_select(0, bi);
    const torch::Tensor x0 = S.actions.index_select(0, bi);
    const torch::Tensor noise = torch::randn(x0.sizes(), gen, torch::kFloat32);
    const torch::Tensor t = torch::randint(mc.num_train_timesteps, {B}, gen, torch::kInt64);
    const torch::Tensor ab = abar.index_select(0, t).view({B, 1, 1});
    const torch::Tensor noisy = ab.sqrt() * x0 + (1 - ab).sqrt() * noise;

    const double lr = lr_at(cfg, step);
    for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    const torch::Tensor pred = net->unet(noisy, t, net->condition(imgs, lowdim));
    const torch::Tensor loss = torch::mse_loss(pred, noise);
    opt.zero_grad();
    loss.backward();
    opt.step();
    {
      torch::NoGradGuard ng;
      const double d = ema_decay(cfg, step);
      auto src = net->parameters();
      auto dst = ema->parameters();
      for (std::size_t i = 0; i < src.size(); ++i) dst[i].mul_(d).add_(src[i], 1.0 - d);
    }
    const double l = loss.item<double>();
    if (!std::isfinite(l))
      throw std::runtime_error("training diverged at step " + std::to_string(step) + " (loss " +
                               std::to_string(l) + ")");
    window += l;
    ++window_n;
    const bool last = step + 1 == end;
    if ((step + 1) % std::max(1, cfg.log_every) == 0 || last) {
      const double mean = window / window_n;
      if (first_window) sum.first_loss = mean;
      first_window = false;
      sum.last_loss = mean;
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      if (on_progress) {
        TrainProgress p;
        p.step = step + 1;
        p.total = cfg.steps;
        p.loss = mean;
        p.lr = lr;
        p.elapsed_s = el;
        p.samples_per_s = el > 0 ? (step + 1 - sum.start_step) * static_cast<double>(B) / el : 0.0;
        p.resumed = resumed;
        on_progress(p);
      }
      window = 0.0;
      window_n = 0;
    }
    if ((cfg.checkpoint_every > 0 && (step + 1) % cfg.checkpoint_every == 0) || last)
      save(step + 1);
  }
  if (sum.start_step >= end) save(step);
  sum.steps_done = step - sum.start_step;
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return sum;
}

}  // namespace amflow::policy
