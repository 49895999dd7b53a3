// Inference: the checkpoint and the sampling loop (the network is in torch_nets.hpp).
#include <c10/core/InferenceMode.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "amflow/policy/archive_check.hpp"
#include "amflow/policy/ddim.hpp"
#include "native_unet.hpp"
#include "torch_nets.hpp"

namespace amflow::policy {

// --- PolicyConfig -------------------------------------------------------

bool PolicyConfig::is_valid(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (obs_horizon < 1) return fail("obs_horizon must be >= 1");
  // A checkpoint's config sizes the network that load() builds before it
  // compares the stored weights: a corrupt "down_dims 1000000" would
  // allocate terabytes first. No policy amflow builds comes near these.
  constexpr int kMaxSize = 4096;
  const std::pair<const char*, int> sizes[] = {
      {"obs_horizon", obs_horizon},      {"horizon", horizon},
      {"action_dim", action_dim},        {"lowdim_dim", lowdim_dim},
      {"image_height", image_height},    {"image_width", image_width},
      {"keypoints", keypoints},          {"image_feature_dim", image_feature_dim},
      {"kernel_size", kernel_size},      {"n_groups", n_groups},
      {"step_embed_dim", step_embed_dim}};
  for (const auto& [key, v] : sizes)
    if (v > kMaxSize)
      return fail(std::string(key) + " = " + std::to_string(v) + " is larger than " +
                  std::to_string(kMaxSize) + " (a corrupt config?)");
  for (const auto* list : {&encoder_channels, &down_dims}) {
    if (list->size() > 16) return fail("more than 16 encoder_channels or down_dims levels");
    for (int c : *list)
      if (c > kMaxSize)
        return fail("a channel count of " + std::to_string(c) + " is larger than " +
                    std::to_string(kMaxSize) + " (a corrupt config?)");
  }
  if (num_train_timesteps > 100000)
    return fail("num_train_timesteps = " + std::to_string(num_train_timesteps) +
                " is larger than 100000 (a corrupt config?)");
  if (horizon < 4 || (horizon & (horizon - 1)) != 0)
    return fail("horizon must be a power of two >= 4 (the U-Net halves it per level), got " +
                std::to_string(horizon));
  if (action_steps < 1 || action_steps > horizon)
    return fail("action_steps must be in [1, horizon], got " + std::to_string(action_steps));
  if (action_dim < 1 || lowdim_dim < 0) return fail("action_dim must be >= 1 and lowdim_dim >= 0");
  if (image_height < 8 || image_width < 8) return fail("image size must be at least 8x8");
  if (crop < 8 || crop > image_height || crop > image_width)
    return fail("crop must be in [8, min(image_height, image_width)], got " + std::to_string(crop));
  if (encoder_channels.empty()) return fail("encoder_channels must not be empty");
  for (int c : encoder_channels)
    if (c < 1) return fail("encoder_channels must be positive");
  if (keypoints < 0) return fail("keypoints must be >= 0");
  if (down_dims.empty()) return fail("down_dims must not be empty");
  for (int c : down_dims)
    if (c < 1) return fail("down_dims must be positive");
  // horizon is at most 2^30: more than 31 levels never fit, and shifting an
  // int by 32 or more was undefined behaviour (found by UBSan on a crafted
  // config text, fuzz/regressions/fuzz_policy_config).
  if (down_dims.size() > 31 || (horizon >> (down_dims.size() - 1)) < 1)
    return fail("too many down_dims levels for horizon");
  if (image_feature_dim < 1 || n_groups < 1 || kernel_size < 1 || kernel_size % 2 == 0)
    return fail("image_feature_dim, n_groups must be >= 1 and kernel_size odd");
  if (step_embed_dim < 4 || step_embed_dim % 2) return fail("step_embed_dim must be even and >= 4");
  if (num_train_timesteps < 1) return fail("num_train_timesteps must be >= 1");
  if (!(action_dt > 0)) return fail("action_dt must be > 0");
  return true;
}

namespace {
std::string ints(const std::vector<int>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? " " : "") + std::to_string(v[i]);
  return s;
}
}  // namespace

std::string PolicyConfig::to_text() const {
  std::ostringstream s;
  s.precision(17);
  s << "obs_horizon " << obs_horizon << "\nhorizon " << horizon << "\naction_steps " << action_steps
    << "\naction_dim " << action_dim << "\nlowdim_dim " << lowdim_dim << "\nimage_height "
    << image_height << "\nimage_width " << image_width << "\ncrop " << crop << "\nencoder_channels "
    << ints(encoder_channels) << "\nimage_feature_dim " << image_feature_dim << "\ndown_dims "
    << ints(down_dims) << "\nkernel_size " << kernel_size << "\nn_groups " << n_groups
    << "\nstep_embed_dim " << step_embed_dim << "\nnum_train_timesteps " << num_train_timesteps
    << "\naction_dt " << action_dt << "\n";
  // Written only when used, so that the text (and the resume check on it)
  // of configs from before the field stays the same.
  if (keypoints > 0) s << "keypoints " << keypoints << "\n";
  return s.str();
}

PolicyConfig PolicyConfig::from_text(const std::string& text) {
  PolicyConfig c;
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> seen;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    auto one_int = [&](int& v) {
      if (!(ls >> v)) throw std::runtime_error("config key '" + key + "' is not an integer");
    };
    auto int_list = [&](std::vector<int>& v) {
      v.clear();
      int x;
      while (ls >> x) v.push_back(x);
    };
    if (key == "obs_horizon")
      one_int(c.obs_horizon);
    else if (key == "horizon")
      one_int(c.horizon);
    else if (key == "action_steps")
      one_int(c.action_steps);
    else if (key == "action_dim")
      one_int(c.action_dim);
    else if (key == "lowdim_dim")
      one_int(c.lowdim_dim);
    else if (key == "image_height")
      one_int(c.image_height);
    else if (key == "image_width")
      one_int(c.image_width);
    else if (key == "crop")
      one_int(c.crop);
    else if (key == "encoder_channels")
      int_list(c.encoder_channels);
    else if (key == "keypoints")
      one_int(c.keypoints);
    else if (key == "image_feature_dim")
      one_int(c.image_feature_dim);
    else if (key == "down_dims")
      int_list(c.down_dims);
    else if (key == "kernel_size")
      one_int(c.kernel_size);
    else if (key == "n_groups")
      one_int(c.n_groups);
    else if (key == "step_embed_dim")
      one_int(c.step_embed_dim);
    else if (key == "num_train_timesteps")
      one_int(c.num_train_timesteps);
    else if (key == "action_dt") {
      if (!(ls >> c.action_dt)) throw std::runtime_error("config key 'action_dt' is not a number");
    } else {
      throw std::runtime_error("unknown config key '" + key + "'");
    }
    seen.push_back(key);
  }
  for (const char* k : {"obs_horizon", "horizon", "action_dim", "lowdim_dim", "image_height",
                        "image_width", "crop", "down_dims"})
    if (std::find(seen.begin(), seen.end(), k) == seen.end())
      throw std::runtime_error(std::string("config lacks key '") + k + "'");
  return c;
}

void Normalizer::limits(const std::vector<float>& lo, const std::vector<float>& hi,
                        std::vector<float>& scale, std::vector<float>& offset) {
  scale.resize(lo.size());
  offset.resize(lo.size());
  for (std::size_t i = 0; i < lo.size(); ++i) {
    const double range = static_cast<double>(hi[i]) - lo[i];
    if (range < 1e-4) {
      scale[i] = 1.0f;
      offset[i] = static_cast<float>(-0.5 * (static_cast<double>(lo[i]) + hi[i]));
    } else {
      scale[i] = static_cast<float>(2.0 / range);
      offset[i] = static_cast<float>(-1.0 - 2.0 * lo[i] / range);
    }
  }
}

// --- DiffusionPolicyModel -----------------------------------------------

struct DiffusionPolicyModel::Impl {
  PolicyConfig cfg;
  Normalizer norm;
  nets::PolicyNet net{nullptr};
  NoiseSchedule schedule;
  DdimSampler sampler{schedule};
  int sampler_steps = -1;
  std::unique_ptr<native::NativeUnet> unet;  // the denoiser of predict() (Backend::native)
  DiffusionPolicyModel::Backend backend = DiffusionPolicyModel::Backend::native;
  std::vector<float> x, eps, lowdim_n, cond;
  Impl(const PolicyConfig& c, NoiseScheduleConfig sc) : cfg(c), schedule(sc) {}
};

namespace {
NoiseScheduleConfig schedule_for(const PolicyConfig& c) {
  NoiseScheduleConfig s;
  s.num_train_timesteps = c.num_train_timesteps;
  return s;
}

std::string shape_str(c10::IntArrayRef s) {
  std::string r = "[";
  for (std::size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

// The first line of a c10::Error (the rest is a C++ backtrace).
std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }
}  // namespace

void DiffusionPolicyModel::set_backend(Backend b) { impl_->backend = b; }
DiffusionPolicyModel::Backend DiffusionPolicyModel::backend() const { return impl_->backend; }

void DiffusionPolicyModel::set_num_threads(int n) { at::set_num_threads(std::max(1, n)); }

DiffusionPolicyModel::DiffusionPolicyModel() = default;
DiffusionPolicyModel::~DiffusionPolicyModel() = default;
const PolicyConfig& DiffusionPolicyModel::config() const { return impl_->cfg; }
const Normalizer& DiffusionPolicyModel::normalizer() const { return impl_->norm; }
void DiffusionPolicyModel::save(const std::string& path) const {
  nets::save_policy(path, *impl_->net, impl_->norm);
}
std::size_t DiffusionPolicyModel::num_parameters() const {
  std::size_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += static_cast<std::size_t>(p.numel());
  return n;
}

std::unique_ptr<DiffusionPolicyModel> DiffusionPolicyModel::load(const std::string& path) {
  const std::string where = "checkpoint '" + path + "'";
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(where + " does not exist");
  // libtorch's reader throws more than c10::Error on a malformed archive
  // (torch::jit::ErrorReport from its TorchScript type parser, found by
  // fuzz/targets/fuzz_checkpoint.cpp): whatever it throws becomes the
  // documented std::runtime_error naming the file.
  auto torch_text = [](const std::exception& e) {
    const std::string t = first_line(e.what());
    return t.empty() ? std::string("malformed archive contents") : t;
  };
  // libtorch trusts the lengths inside the archive (a corrupt data.pkl can
  // make it allocate gigabytes first): the structure is checked before.
  check_torch_archive_file(path, where + " is not a libtorch archive");
  try {
    torch::serialize::InputArchive a;
    try {
      a.load_from(path);
    } catch (const c10::Error& e) {
      throw std::runtime_error(where + " is not a libtorch archive: " + torch_text(e));
    } catch (const std::runtime_error&) {
      throw;
    } catch (const std::exception& e) {
      throw std::runtime_error(where + " is not a libtorch archive: " + torch_text(e));
    }
    c10::IValue v;
    if (!a.try_read("format", v) || !v.isString() || v.toStringRef() != "amflow.diffusion_policy")
      throw std::runtime_error(where +
                               " is not an amflow diffusion-policy checkpoint (no format tag)");
    if (!a.try_read("config", v) || !v.isString())
      throw std::runtime_error(where + " has no config");
    PolicyConfig cfg;
    try {
      cfg = PolicyConfig::from_text(v.toStringRef());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(where + ": " + e.what());
    }
    std::string why;
    if (!cfg.is_valid(&why)) throw std::runtime_error(where + ": invalid config: " + why);
    std::unique_ptr<DiffusionPolicyModel> m(new DiffusionPolicyModel());
    m->impl_ = std::make_unique<Impl>(cfg, schedule_for(cfg));
    Impl& I = *m->impl_;
    auto read_norm = [&](const char* key, int want, const char* dim_name) {
      torch::Tensor t;
      if (!a.try_read(key, t)) throw std::runtime_error(where + " has no normaliser '" + key + "'");
      if (t.dim() != 1 || t.size(0) != want)
        throw std::runtime_error(where + ": normaliser '" + key + "' has shape " +
                                 shape_str(t.sizes()) + " but the config's " + dim_name + " is " +
                                 std::to_string(want));
      std::vector<float> r = nets::tensor_vec(t);
      for (float x : r)
        if (!std::isfinite(x))
          throw std::runtime_error(where + ": normaliser '" + key + "' is not finite");
      return r;
    };
    I.norm.lowdim_scale = read_norm("normalizer.lowdim_scale", cfg.lowdim_dim, "lowdim_dim");
    I.norm.lowdim_offset = read_norm("normalizer.lowdim_offset", cfg.lowdim_dim, "lowdim_dim");
    I.norm.action_scale = read_norm("normalizer.action_scale", cfg.action_dim, "action_dim");
    I.norm.action_offset = read_norm("normalizer.action_offset", cfg.action_dim, "action_dim");
    {
      torch::Tensor t;
      if (a.try_read("normalizer.action_constant", t)) {
        I.norm.action_constant = nets::tensor_vec(t);
        if (static_cast<int>(I.norm.action_constant.size()) != cfg.action_dim)
          throw std::runtime_error(where + ": normaliser 'normalizer.action_constant' has " +
                                   std::to_string(I.norm.action_constant.size()) +
                                   " values, but its config has action_dim " +
                                   std::to_string(cfg.action_dim));
      } else {  // written before the field: limits() gave constant dimensions scale 1
        I.norm.action_constant.resize(I.norm.action_scale.size());
        for (std::size_t k = 0; k < I.norm.action_scale.size(); ++k)
          I.norm.action_constant[k] = I.norm.action_scale[k] == 1.0f ? 1.0f : 0.0f;
      }
    }
    for (float s : I.norm.action_scale)
      if (!(s > 0))
        throw std::runtime_error(where +
                                 ": normaliser 'normalizer.action_scale' has a non-positive entry");
    I.net = nets::PolicyNet(cfg);
    {
      torch::NoGradGuard ng;
      for (auto& p : I.net->named_parameters()) {
        torch::Tensor t;
        if (!a.try_read("model." + p.key(), t))
          throw std::runtime_error(where + " lacks the weight 'model." + p.key() +
                                   "' that its config requires");
        if (t.sizes() != p.value().sizes())
          throw std::runtime_error(where + ": weight 'model." + p.key() + "' has shape " +
                                   shape_str(t.sizes()) + " but its config requires " +
                                   shape_str(p.value().sizes()));
        p.value().copy_(t);
      }
    }
    I.net->eval();
    {
      std::map<std::string, torch::Tensor> unet_params;
      for (const auto& p : I.net->unet->named_parameters())
        unet_params.emplace(p.key(), p.value().contiguous());
      I.unet = std::make_unique<native::NativeUnet>(cfg, [&](const std::string& name) {
        native::Param r;
        const auto it = unet_params.find(name);
        if (it == unet_params.end()) return r;
        r.data = it->second.data_ptr<float>();
        r.shape.assign(it->second.sizes().begin(), it->second.sizes().end());
        return r;
      });
    }
    I.cond.resize(static_cast<std::size_t>(cfg.cond_dim()));
    I.x.resize(static_cast<std::size_t>(cfg.horizon * cfg.action_dim));
    I.eps.resize(I.x.size());
    I.lowdim_n.resize(static_cast<std::size_t>(cfg.obs_horizon * cfg.lowdim_dim));
    return m;
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {  // c10::Error and the like, from reading the entries
    throw std::runtime_error(where + ": " + torch_text(e));
  }
}

void DiffusionPolicyModel::predict(const std::uint8_t* const* images, const float* lowdim,
                                   const float* noise, int ddim_steps, float* out) {
  Impl& I = *impl_;
  const PolicyConfig& c = I.cfg;
  c10::InferenceMode guard;
  if (ddim_steps != I.sampler_steps) {
    I.sampler.set_timesteps(ddim_steps);
    I.sampler_steps = ddim_steps;
    const std::vector<int>& ts = I.sampler.timesteps();
    const torch::Tensor t =
        torch::from_blob(const_cast<int*>(ts.data()), {static_cast<long>(ts.size())}, torch::kInt32)
            .to(torch::kInt64);
    I.unet->set_timesteps(ts, nets::tensor_vec(I.net->unet->step(t)));
  }
  const int y0 = (c.image_height - c.crop) / 2, x0 = (c.image_width - c.crop) / 2;
  std::vector<torch::Tensor> frames;
  for (int j = 0; j < c.obs_horizon; ++j) {
    const torch::Tensor img = torch::from_blob(const_cast<std::uint8_t*>(images[j]),
                                               {c.image_height, c.image_width, 3}, torch::kUInt8);
    frames.push_back(img.slice(0, y0, y0 + c.crop).slice(1, x0, x0 + c.crop).permute({2, 0, 1}));
  }
  const torch::Tensor imgs = torch::stack(frames).to(torch::kFloat32).div_(255.0f).unsqueeze(0);
  for (int j = 0; j < c.obs_horizon; ++j)
    for (int k = 0; k < c.lowdim_dim; ++k) {
      const std::size_t i = static_cast<std::size_t>(j * c.lowdim_dim + k);
      I.lowdim_n[i] = lowdim[i] * I.norm.lowdim_scale[static_cast<std::size_t>(k)] +
                      I.norm.lowdim_offset[static_cast<std::size_t>(k)];
    }
  const torch::Tensor ld = torch::from_blob(I.lowdim_n.data(), {1, c.obs_horizon, c.lowdim_dim});
  const torch::Tensor cond = I.net->condition(imgs, ld);
  std::copy(noise, noise + I.x.size(), I.x.begin());
  const std::vector<int>& ts = I.sampler.timesteps();
  if (I.backend == Backend::native) {
    const torch::Tensor cc = cond.contiguous();
    std::copy(cc.data_ptr<float>(), cc.data_ptr<float>() + cc.numel(), I.cond.begin());
    I.unet->set_condition(I.cond.data());
    for (std::size_t s = 0; s < ts.size(); ++s) {
      I.unet->eps(static_cast<int>(s), I.x.data(), I.eps.data());
      I.sampler.step(I.eps.data(), ts[s], I.x.data(), I.x.size());
    }
  } else {
    for (int t : ts) {
      const torch::Tensor xt = torch::from_blob(I.x.data(), {1, c.horizon, c.action_dim});
      const torch::Tensor eps =
          I.net->unet(xt, torch::full({1}, static_cast<int64_t>(t), torch::kInt64), cond)
              .contiguous();
      std::copy(eps.data_ptr<float>(), eps.data_ptr<float>() + eps.numel(), I.eps.begin());
      I.sampler.step(I.eps.data(), t, I.x.data(), I.x.size());
    }
  }
  for (int h = 0; h < c.horizon; ++h)
    for (int k = 0; k < c.action_dim; ++k) {
      const std::size_t i = static_cast<std::size_t>(h * c.action_dim + k);
      // A dimension constant in the training data (Diffusion Policy's
      // range_eps case of the limits normaliser) is that constant:
      // the network has learnt nothing about it, and its sampling noise
      // (e.g. a jittering gripper width) must not reach the robot.
      const float scale = I.norm.action_scale[static_cast<std::size_t>(k)];
      const float x = I.norm.action_constant[static_cast<std::size_t>(k)] != 0.0f ? 0.0f : I.x[i];
      out[i] = (x - I.norm.action_offset[static_cast<std::size_t>(k)]) / scale;
    }
}

void save_initial_checkpoint(const std::string& path, const PolicyConfig& cfg,
                             const Normalizer& norm, std::uint64_t seed) {
  std::string why;
  if (!cfg.is_valid(&why)) throw std::invalid_argument("save_initial_checkpoint: " + why);
  torch::manual_seed(seed);  // initialisation only; training seeds its own generators
  nets::PolicyNet net(cfg);
  nets::save_policy(path, *net, norm);
}

}  // namespace amflow::policy
