// The training config file (YAML): `amflow train CONFIG`.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <set>
#include <stdexcept>

#include "amflow/policy/trainer.hpp"

namespace amflow::policy {
namespace {

struct Reader {
  std::string file;
  [[noreturn]] void fail(const YAML::Node& n, const std::string& key,
                         const std::string& what) const {
    const YAML::Mark m = n.Mark();
    throw std::runtime_error(file + ":" + std::to_string(m.line + 1) + ":" +
                             std::to_string(m.column + 1) + ": " + key + ": " + what);
  }
  void check_keys(const YAML::Node& map, const std::set<std::string>& known,
                  const std::string& ctx) const {
    for (const auto& kv : map) {
      const std::string k = kv.first.as<std::string>();
      if (!known.count(k)) {
        std::string list;
        for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
        fail(kv.first, ctx + k, "unknown key; known: " + list);
      }
    }
  }
  template <class T>
  void get(const YAML::Node& map, const std::string& key, T& out,
           const std::string& ctx = "") const {
    const YAML::Node n = map[key];
    if (!n) return;
    try {
      out = n.as<T>();
    } catch (const YAML::Exception&) {
      fail(n, ctx + key, "wrong type");
    }
  }
};

}  // namespace

TrainConfig load_train_config(const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(path))
    throw std::runtime_error("training config '" + path + "' does not exist");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  Reader r{path};
  if (!root.IsMap()) throw std::runtime_error(path + ": expected a mapping at the top level");
  r.check_keys(root,
               {"dataset", "dataset_image_key", "output_dir", "seed", "steps", "batch_size", "lr", "weight_decay",
                "warmup_steps", "ema_power", "ema_max_decay", "checkpoint_every", "log_every",
                "threads", "max_demos", "resume", "stop_at", "color_jitter", "model"},
               "");
  TrainConfig c;
  c.source = path;
  const fs::path dir = fs::absolute(path).parent_path();
  auto rel = [&](const std::string& p) {
    return fs::path(p).is_absolute() ? p : (dir / p).lexically_normal().string();
  };
  if (!root["dataset"]) r.fail(root, "dataset", "required (the HDF5 demonstrations)");
  if (!root["output_dir"]) r.fail(root, "output_dir", "required (where policy.pt goes)");
  c.dataset = rel(root["dataset"].as<std::string>());
  c.output_dir = rel(root["output_dir"].as<std::string>());
  r.get(root, "dataset_image_key", c.dataset_image_key);
  r.get(root, "seed", c.seed);
  r.get(root, "steps", c.steps);
  r.get(root, "batch_size", c.batch_size);
  r.get(root, "lr", c.lr);
  r.get(root, "weight_decay", c.weight_decay);
  r.get(root, "warmup_steps", c.warmup_steps);
  r.get(root, "ema_power", c.ema_power);
  r.get(root, "ema_max_decay", c.ema_max_decay);
  r.get(root, "checkpoint_every", c.checkpoint_every);
  r.get(root, "log_every", c.log_every);
  r.get(root, "threads", c.threads);
  r.get(root, "max_demos", c.max_demos);
  r.get(root, "resume", c.resume);
  r.get(root, "stop_at", c.stop_at);
  if (c.steps < 1) r.fail(root["steps"], "steps", "must be >= 1");
  if (c.batch_size < 1) r.fail(root["batch_size"], "batch_size", "must be >= 1");
  if (!(c.lr > 0)) r.fail(root["lr"], "lr", "must be > 0");
  if (c.threads < 1) r.fail(root["threads"], "threads", "must be >= 1");
  if (const YAML::Node j = root["color_jitter"]) {
    if (!j.IsMap())
      r.fail(j, "color_jitter", "expected a mapping of brightness, contrast, saturation, hue");
    r.check_keys(j, {"brightness", "contrast", "saturation", "hue"}, "color_jitter.");
    ColorJitter& cj = c.color_jitter;
    r.get(j, "brightness", cj.brightness, "color_jitter.");
    r.get(j, "contrast", cj.contrast, "color_jitter.");
    r.get(j, "saturation", cj.saturation, "color_jitter.");
    r.get(j, "hue", cj.hue, "color_jitter.");
    for (const auto& [k, v] : {std::pair<const char*, double>{"brightness", cj.brightness},
                               {"contrast", cj.contrast},
                               {"saturation", cj.saturation}})
      if (!(v >= 0.0 && v <= 10.0))
        r.fail(j[k], std::string("color_jitter.") + k,
               "must be in [0, 10] (factors are drawn from [max(0, 1 - x), 1 + x])");
    if (!(cj.hue >= 0.0 && cj.hue <= 0.5))
      r.fail(j["hue"], "color_jitter.hue", "must be in [0, 0.5] (a fraction of a full turn)");
  }
  if (const YAML::Node m = root["model"]) {
    r.check_keys(m,
                 {"obs_horizon", "horizon", "action_steps", "image_size", "crop",
                  "encoder_channels", "keypoints", "image_feature_dim", "down_dims", "kernel_size",
                  "n_groups", "step_embed_dim", "num_train_timesteps"},
                 "model.");
    PolicyConfig& p = c.model;
    r.get(m, "obs_horizon", p.obs_horizon, "model.");
    r.get(m, "horizon", p.horizon, "model.");
    r.get(m, "action_steps", p.action_steps, "model.");
    if (m["image_size"]) {
      std::vector<int> hw;
      r.get(m, "image_size", hw, "model.");
      if (hw.size() != 2) r.fail(m["image_size"], "model.image_size", "expected [height, width]");
      p.image_height = hw[0];
      p.image_width = hw[1];
    }
    r.get(m, "crop", p.crop, "model.");
    r.get(m, "encoder_channels", p.encoder_channels, "model.");
    r.get(m, "keypoints", p.keypoints, "model.");
    r.get(m, "image_feature_dim", p.image_feature_dim, "model.");
    r.get(m, "down_dims", p.down_dims, "model.");
    r.get(m, "kernel_size", p.kernel_size, "model.");
    r.get(m, "n_groups", p.n_groups, "model.");
    r.get(m, "step_embed_dim", p.step_embed_dim, "model.");
    r.get(m, "num_train_timesteps", p.num_train_timesteps, "model.");
    std::string why;
    if (!p.is_valid(&why)) r.fail(m, "model", why);
  }
  return c;
}

}  // namespace amflow::policy
