// DDPM training of the policy network (torch_nets.hpp).
#include <ATen/CPUGeneratorImpl.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "amflow/policy/archive_check.hpp"
#include "amflow/policy/ddim.hpp"
#include "amflow/policy/representation.hpp"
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

// The demonstrations to train on when none are given: the configured
// dataset's first max_demos, whose action rate sets the model's action_dt.
std::vector<Demo> read_training_demos(const TrainConfig& cfg, PolicyConfig* mc) {
  DatasetInfo info;
  ReadOptions opts;
  opts.image_key = cfg.dataset_image_key;
  std::vector<Demo> loaded = read_demos(cfg.dataset, &info, opts);
  mc->action_dt = 1.0 / info.action_rate_hz;  // actions are the dataset's samples
  if (cfg.max_demos > 0 && static_cast<std::size_t>(cfg.max_demos) < loaded.size())
    loaded.resize(static_cast<std::size_t>(cfg.max_demos));
  return loaded;
}

// The schedule's alpha-bar of each diffusion step, as a tensor to index by
// the batch's steps.
torch::Tensor alphas_cumprod(const PolicyConfig& mc) {
  const NoiseSchedule schedule(NoiseScheduleConfig{.num_train_timesteps = mc.num_train_timesteps});
  return nets::vec_tensor(schedule.alphas_cumprod());
}

// One step's batch: the samples' cropped (and jittered) frames and
// normalised observations, the noise drawn, its diffusion steps t and the
// actions noised to them.
struct Batch {
  torch::Tensor imgs, lowdim, noise, t, noisy;
};

// The losses since the last report; their mean is what is reported.
struct LossWindow {
  double sum = 0.0;
  int n = 0;
  bool first = true;  // no report yet

  void add(double l) {
    sum += l;
    ++n;
  }
  double take_mean() {
    const double mean = sum / n;
    sum = 0.0;
    n = 0;
    return mean;
  }
};

// One training run: the network, its EMA and optimiser, and the files they
// are saved to, so that a step, a report and a checkpoint each read as one
// method. The samples and configs are the caller's and outlive it.
class TrainingRun {
 public:
  using Clock = std::chrono::steady_clock;

  // net and ema come initialised (from the seeded global generator, in
  // that order), ema a copy of net.
  TrainingRun(const TrainConfig& cfg, const PolicyConfig& mc, const Samples& s, nets::PolicyNet net,
              nets::PolicyNet ema)
      : cfg_(cfg),
        mc_(mc),
        s_(s),
        net_(std::move(net)),
        ema_(std::move(ema)),
        opt_(
            net_->parameters(),
            torch::optim::AdamWOptions(cfg.lr).betas({0.95, 0.999}).weight_decay(cfg.weight_decay)),
        abar_(alphas_cumprod(mc)),
        state_path_((fs::path(cfg.output_dir) / "train_state.pt").string()),
        policy_path_((fs::path(cfg.output_dir) / "policy.pt").string()) {
    fs::create_directories(cfg.output_dir);
  }

  // From the saved step (or 0) to stop_at or steps: a batch, an optimiser
  // step and the loss's check per step, a report every log_every steps and
  // a checkpoint every checkpoint_every, at the end and when stopped.
  TrainSummary run(const std::function<void(const TrainProgress&)>& on_progress,
                   const std::function<bool()>& should_stop) {
    TrainSummary sum;
    int step = resume();
    sum.start_step = step;
    for (const auto& p : net_->parameters()) sum.parameters += static_cast<std::size_t>(p.numel());
    sum.samples = s_.n;
    const auto t_start = Clock::now();
    LossWindow window;
    net_->train();
    const int end = cfg_.stop_at > 0 ? std::min(cfg_.stop_at, cfg_.steps) : cfg_.steps;
    for (; step < end; ++step) {
      if (should_stop && should_stop()) {
        if (step > sum.start_step) save(step);
        sum.interrupted = true;
        break;
      }
      const Batch batch = draw_batch(step);
      const double lr = lr_at(cfg_, step);
      const double l = optimise(batch, lr, step);
      if (!std::isfinite(l))
        throw std::runtime_error("training diverged at step " + std::to_string(step) + " (loss " +
                                 std::to_string(l) + ")");
      window.add(l);
      const bool last = step + 1 == end;
      if ((step + 1) % std::max(1, cfg_.log_every) == 0 || last) {
        const double mean = window.take_mean();
        if (window.first) sum.first_loss = mean;
        window.first = false;
        sum.last_loss = mean;
        const double el = std::chrono::duration<double>(Clock::now() - t_start).count();
        if (on_progress) on_progress(progress(step, mean, lr, el, sum.start_step));
      }
      if ((cfg_.checkpoint_every > 0 && (step + 1) % cfg_.checkpoint_every == 0) || last)
        save(step + 1);
    }
    if (sum.start_step >= end) save(step);
    sum.steps_done = step - sum.start_step;
    sum.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
    return sum;
  }

 private:
  // Continues from train_state.pt, when resuming and it is there (of the
  // same model config only): networks, optimiser and step. Returns the
  // step to start at.
  int resume() {
    if (!cfg_.resume || !fs::exists(state_path_)) return 0;
    // Before libtorch trusts its lengths.
    check_torch_archive_file(state_path_, "training state '" + state_path_ + "'");
    torch::serialize::InputArchive a;
    a.load_from(state_path_);
    c10::IValue v;
    a.read("config", v);
    if (v.toStringRef() != mc_.to_text())
      throw std::runtime_error(
          "'" + state_path_ +
          "' was trained with another model config: delete it or set resume: false");
    a.read("step", v);
    const int step = static_cast<int>(v.toInt());
    read_params(a, *net_, "model.", state_path_);
    read_params(a, *ema_, "ema.", state_path_);
    torch::serialize::InputArchive oa;
    a.read("optimizer", oa);
    opt_.load(oa);
    resumed_ = true;
    return step;
  }

  // The training state (to resume at at_step) and the EMA's inference
  // checkpoint, each written aside and renamed into place.
  void save(int at_step) {
    torch::serialize::OutputArchive a;
    a.write("config", c10::IValue(mc_.to_text()));
    a.write("step", c10::IValue(static_cast<int64_t>(at_step)));
    nets::write_params(a, *net_, "model.");
    nets::write_params(a, *ema_, "ema.");
    torch::serialize::OutputArchive oa;
    opt_.save(oa);
    a.write("optimizer", oa);
    const std::string tmp = state_path_ + ".tmp";
    a.save_to(tmp);
    fs::rename(tmp, state_path_);
    const std::string ptmp = policy_path_ + ".tmp";
    nets::save_policy(ptmp, *ema_, s_.norm);
    fs::rename(ptmp, policy_path_);
  }

  // Per-step generators derived from (seed, step): a resumed run draws the
  // same batches as an uninterrupted one.
  Batch draw_batch(int step) const {
    const int B = cfg_.batch_size;
    Rng rng(Rng::derive_seed(cfg_.seed, "train.step." + std::to_string(step)));
    auto gen = at::detail::createCPUGenerator(rng.bits());
    std::vector<std::int64_t> idx(static_cast<std::size_t>(B));
    for (auto& i : idx) i = rng.uniform_int(0, static_cast<std::int64_t>(s_.n) - 1);
    const torch::Tensor bi = torch::from_blob(idx.data(), {B}, torch::kInt64).clone();
    Batch b;
    b.imgs = crop_frames(bi, rng);
    if (cfg_.color_jitter.enabled()) jitter(b.imgs, step);
    b.lowdim = s_.lowdim.index_select(0, bi);
    const torch::Tensor x0 = s_.actions.index_select(0, bi);
    b.noise = torch::randn(x0.sizes(), gen, torch::kFloat32);
    b.t = torch::randint(mc_.num_train_timesteps, {B}, gen, torch::kInt64);
    const torch::Tensor ab = abar_.index_select(0, b.t).view({B, 1, 1});
    b.noisy = ab.sqrt() * x0 + (1 - ab).sqrt() * b.noise;
    return b;
  }

  // The observation frames of the samples bi, each sample's frames cropped
  // at one random place, as floats in [0, 1]: [B, oh, 3, crop, crop].
  torch::Tensor crop_frames(const torch::Tensor& bi, Rng& rng) const {
    const int B = cfg_.batch_size, oh = mc_.obs_horizon, crop = mc_.crop;
    const int max_y = mc_.image_height - crop, max_x = mc_.image_width - crop;
    const torch::Tensor fi = s_.frame_idx.index_select(0, bi).reshape({B * oh});
    const torch::Tensor raw = s_.frames.index_select(0, fi);  // [B*oh, 3, H, W]
    std::vector<torch::Tensor> crops;
    crops.reserve(static_cast<std::size_t>(B * oh));
    for (int b = 0; b < B; ++b) {
      const auto y = rng.uniform_int(0, max_y),
                 x = rng.uniform_int(0, max_x);  // same crop for a sample's frames
      for (int j = 0; j < oh; ++j)
        crops.push_back(raw[b * oh + j].slice(1, y, y + crop).slice(2, x, x + crop));
    }
    return torch::stack(crops).to(torch::kFloat32).div_(255.0f).reshape({B, oh, 3, crop, crop});
  }

  // Colour jitter, in place, one draw per sample. Its own generator:
  // switching the jitter on or off leaves the batches, crops and noise of
  // every step as they were.
  void jitter(const torch::Tensor& imgs, int step) const {
    const int B = cfg_.batch_size, oh = mc_.obs_horizon, crop = mc_.crop;
    Rng jr(Rng::derive_seed(cfg_.seed, "train.jitter." + std::to_string(step)));
    float* px = imgs.data_ptr<float>();
    for (int b = 0; b < B; ++b) {
      const JitterFactors f = draw_jitter(cfg_.color_jitter, [&] { return jr.uniform(); });
      for (int j = 0; j < oh; ++j)
        apply_color_jitter(px + static_cast<std::ptrdiff_t>(b * oh + j) * 3 * crop * crop, crop,
                           crop, f);
    }
  }

  // One AdamW step at the learning rate lr on DDPM's noise-prediction
  // loss, then the EMA's update; returns the loss.
  double optimise(const Batch& b, double lr, int step) {
    for (auto& g : opt_.param_groups())
      static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    const torch::Tensor pred = net_->unet(b.noisy, b.t, net_->condition(b.imgs, b.lowdim));
    const torch::Tensor loss = torch::mse_loss(pred, b.noise);
    opt_.zero_grad();
    loss.backward();
    opt_.step();
    {
      torch::NoGradGuard ng;
      const double d = ema_decay(cfg_, step);
      auto src = net_->parameters();
      auto dst = ema_->parameters();
      for (std::size_t i = 0; i < src.size(); ++i) dst[i].mul_(d).add_(src[i], 1.0 - d);
    }
    return loss.item<double>();
  }

  TrainProgress progress(int step, double mean, double lr, double el, int start_step) const {
    TrainProgress p;
    p.step = step + 1;
    p.total = cfg_.steps;
    p.loss = mean;
    p.lr = lr;
    p.elapsed_s = el;
    p.samples_per_s =
        el > 0 ? (step + 1 - start_step) * static_cast<double>(cfg_.batch_size) / el : 0.0;
    p.resumed = resumed_;
    return p;
  }

  const TrainConfig& cfg_;
  const PolicyConfig& mc_;
  const Samples& s_;
  nets::PolicyNet net_, ema_;
  torch::optim::AdamW opt_;
  const torch::Tensor abar_;  // alpha-bar of each diffusion step
  const std::string state_path_, policy_path_;
  bool resumed_ = false;
};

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
  if (given.empty()) loaded = read_training_demos(cfg, &mc);
  const std::vector<Demo>& demos = given.empty() ? loaded : given;
  const Samples S = prepare(demos, mc);

  torch::manual_seed(Rng::derive_seed(cfg.seed, "train.init"));  // weight initialisation
  nets::PolicyNet net(mc), ema(mc);
  copy_params(*net, *ema);
  TrainingRun run(cfg, mc, S, net, ema);
  return run.run(on_progress, should_stop);
}

}  // namespace amflow::policy
