#pragma once
// The networks, in libtorch. Internal: included by torch_policy.cpp and
// torch_train.cpp only (each torch include costs ~13 s of compile time).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "amflow/policy/policy_model.hpp"

namespace amflow::policy::nets {

inline int groups_for(int channels, int wanted) {
  int g = std::min(wanted, channels);
  while (channels % g) --g;  // GroupNorm needs groups | channels
  return g;
}

// Conv1d -> GroupNorm -> Mish.
struct Conv1dBlockImpl : torch::nn::Module {
  torch::nn::Conv1d conv{nullptr};
  torch::nn::GroupNorm norm{nullptr};
  Conv1dBlockImpl(int in, int out, int k, int groups) {
    conv = register_module("conv",
                           torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, k).padding(k / 2)));
    norm = register_module(
        "norm", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups_for(out, groups), out)));
  }
  torch::Tensor forward(const torch::Tensor& x) { return torch::mish(norm(conv(x))); }
};
TORCH_MODULE(Conv1dBlock);

// Two conv blocks with FiLM between them: the condition gives a per-channel
// scale and bias of the first block's output; a 1x1 conv on the skip when
// the channel count changes.
struct CondResBlockImpl : torch::nn::Module {
  Conv1dBlock b0{nullptr}, b1{nullptr};
  torch::nn::Linear film{nullptr};
  torch::nn::Conv1d skip{nullptr};
  int out_ch;
  CondResBlockImpl(int in, int out, int cond_dim, int k, int groups) : out_ch(out) {
    b0 = register_module("b0", Conv1dBlock(in, out, k, groups));
    b1 = register_module("b1", Conv1dBlock(out, out, k, groups));
    film = register_module("film", torch::nn::Linear(cond_dim, 2 * out));
    if (in != out)
      skip = register_module("skip", torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, 1)));
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& cond) {
    torch::Tensor h = b0(x);
    const torch::Tensor e = film(torch::mish(cond)).view({-1, 2, out_ch, 1});
    h = e.select(1, 0) * h + e.select(1, 1);
    h = b1(h);
    return h + (skip ? skip(x) : x);
  }
};
TORCH_MODULE(CondResBlock);

// Sinusoidal embedding of the diffusion step, then an MLP.
struct StepEncoderImpl : torch::nn::Module {
  int dim;
  torch::nn::Linear l0{nullptr}, l1{nullptr};
  explicit StepEncoderImpl(int d) : dim(d) {
    l0 = register_module("l0", torch::nn::Linear(d, 4 * d));
    l1 = register_module("l1", torch::nn::Linear(4 * d, d));
  }
  torch::Tensor forward(const torch::Tensor& t) {
    const int half = dim / 2;
    const double scale = std::log(10000.0) / (half - 1);
    const torch::Tensor freqs = torch::exp(torch::arange(half, torch::kFloat32) * -scale);
    const torch::Tensor a = t.to(torch::kFloat32).unsqueeze(1) * freqs.unsqueeze(0);
    const torch::Tensor emb = torch::cat({a.sin(), a.cos()}, 1);
    return l1(torch::mish(l0(emb)));
  }
};
TORCH_MODULE(StepEncoder);

// ConditionalUnet1D: input [B, T, Da], output the predicted noise of the same shape.
struct UnetImpl : torch::nn::Module {
  StepEncoder step{nullptr};
  std::vector<CondResBlock> down_a, down_b, mid, up_a, up_b;
  std::vector<torch::nn::Conv1d> downs;
  std::vector<torch::nn::ConvTranspose1d> ups;
  Conv1dBlock final_block{nullptr};
  torch::nn::Conv1d final_conv{nullptr};
  explicit UnetImpl(const PolicyConfig& c) {
    step = register_module("step", StepEncoder(c.step_embed_dim));
    const int cond = c.step_embed_dim + c.cond_dim();
    const int k = c.kernel_size, g = c.n_groups;
    std::vector<int> dims{c.action_dim};
    dims.insert(dims.end(), c.down_dims.begin(), c.down_dims.end());
    const int levels = static_cast<int>(c.down_dims.size());
    for (int i = 0; i < levels; ++i) {
      const std::string n = std::to_string(i);
      down_a.push_back(
          register_module("down" + n + "a", CondResBlock(dims[i], dims[i + 1], cond, k, g)));
      down_b.push_back(
          register_module("down" + n + "b", CondResBlock(dims[i + 1], dims[i + 1], cond, k, g)));
      if (i + 1 < levels)
        downs.push_back(register_module(
            "down" + n + "s",
            torch::nn::Conv1d(
                torch::nn::Conv1dOptions(dims[i + 1], dims[i + 1], 3).stride(2).padding(1))));
    }
    const int md = dims.back();
    mid.push_back(register_module("mid0", CondResBlock(md, md, cond, k, g)));
    mid.push_back(register_module("mid1", CondResBlock(md, md, cond, k, g)));
    // Up levels mirror the down levels but the first (the finest skip is
    // not concatenated, as in Diffusion Policy's ConditionalUnet1D).
    for (int i = levels - 1, j = 0; i >= 1; --i, ++j) {
      const std::string n = std::to_string(j);
      up_a.push_back(
          register_module("up" + n + "a", CondResBlock(2 * dims[i + 1], dims[i], cond, k, g)));
      up_b.push_back(register_module("up" + n + "b", CondResBlock(dims[i], dims[i], cond, k, g)));
      ups.push_back(register_module(
          "up" + n + "s",
          torch::nn::ConvTranspose1d(
              torch::nn::ConvTranspose1dOptions(dims[i], dims[i], 4).stride(2).padding(1))));
    }
    final_block = register_module("final_block", Conv1dBlock(dims[1], dims[1], k, g));
    final_conv = register_module(
        "final_conv", torch::nn::Conv1d(torch::nn::Conv1dOptions(dims[1], c.action_dim, 1)));
  }
  torch::Tensor forward(const torch::Tensor& sample, const torch::Tensor& t,
                        const torch::Tensor& global_cond) {
    const torch::Tensor cond = torch::cat({step(t), global_cond}, 1);
    torch::Tensor x = sample.transpose(1, 2);
    std::vector<torch::Tensor> skips;
    for (std::size_t i = 0; i < down_a.size(); ++i) {
      x = down_b[i](down_a[i](x, cond), cond);
      skips.push_back(x);
      if (i < downs.size()) x = downs[i](x);
    }
    x = mid[1](mid[0](x, cond), cond);
    for (std::size_t j = 0; j < up_a.size(); ++j) {
      x = torch::cat({x, skips[skips.size() - 1 - j]}, 1);
      x = up_b[j](up_a[j](x, cond), cond);
      x = ups[j](x);
    }
    return final_conv(final_block(x)).transpose(1, 2);
  }
};
TORCH_MODULE(Unet);

// Image encoder: 3x3 convs (stride 2, 2, 2, then 1) with GroupNorm and
// Mish, then a spatial soft-argmax (expected x, y of each map's activation:
// where things are, which is what an insertion needs), then a linear layer.
// With `keypoints`, the maps are a 1x1 convolution of the last features and
// the softmax has a learnt temperature (robomimic's SpatialSoftmax), so the
// network can sharpen each keypoint; without, the maps are the last
// features at temperature 1. Input: float [B, 3, crop, crop] in [0, 1].
struct ImageEncoderImpl : torch::nn::Module {
  std::vector<torch::nn::Conv2d> convs;
  std::vector<torch::nn::GroupNorm> norms;
  torch::nn::Conv2d keypoint{nullptr};
  torch::Tensor temperature;
  torch::nn::Linear out{nullptr};
  explicit ImageEncoderImpl(const PolicyConfig& c) {
    int in = 3;
    for (std::size_t i = 0; i < c.encoder_channels.size(); ++i) {
      const int ch = c.encoder_channels[i];
      const int stride = i < 3 ? 2 : 1;
      convs.push_back(register_module(
          "conv" + std::to_string(i),
          torch::nn::Conv2d(torch::nn::Conv2dOptions(in, ch, 3).stride(stride).padding(1))));
      norms.push_back(register_module(
          "norm" + std::to_string(i),
          torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups_for(ch, c.n_groups), ch))));
      in = ch;
    }
    if (c.keypoints > 0) {
      keypoint = register_module("keypoint",
                                 torch::nn::Conv2d(torch::nn::Conv2dOptions(in, c.keypoints, 1)));
      temperature = register_parameter("temperature", torch::ones({1}));
      in = c.keypoints;
    }
    out = register_module("out", torch::nn::Linear(2 * in, c.image_feature_dim));
  }
  torch::Tensor forward(torch::Tensor x) {
    for (std::size_t i = 0; i < convs.size(); ++i) x = torch::mish(norms[i](convs[i](x)));
    if (keypoint) x = keypoint(x) / temperature;
    const auto B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3);
    const torch::Tensor p = torch::softmax(x.reshape({B, C, H * W}), 2);
    const torch::Tensor ys =
        torch::linspace(-1.0, 1.0, H).view({H, 1}).expand({H, W}).reshape({H * W});
    const torch::Tensor xs =
        torch::linspace(-1.0, 1.0, W).view({1, W}).expand({H, W}).reshape({H * W});
    const torch::Tensor kx = (p * xs).sum(2), ky = (p * ys).sum(2);
    return out(torch::cat({kx, ky}, 1));
  }
};
TORCH_MODULE(ImageEncoder);

// The whole policy network.
struct PolicyNetImpl : torch::nn::Module {
  ImageEncoder encoder{nullptr};
  Unet unet{nullptr};
  PolicyConfig cfg;
  explicit PolicyNetImpl(const PolicyConfig& c) : cfg(c) {
    encoder = register_module("encoder", ImageEncoder(c));
    unet = register_module("unet", Unet(c));
  }
  // images: float [B, obs_horizon, 3, crop, crop]; lowdim: normalised [B, obs_horizon, lowdim_dim].
  torch::Tensor condition(const torch::Tensor& images, const torch::Tensor& lowdim) {
    const auto B = images.size(0);
    const torch::Tensor f =
        encoder(images.reshape({B * cfg.obs_horizon, 3, images.size(3), images.size(4)}))
            .reshape({B, cfg.obs_horizon, cfg.image_feature_dim});
    return torch::cat({f, lowdim}, 2).reshape({B, cfg.cond_dim()});
  }
};
TORCH_MODULE(PolicyNet);

// Writes / reads the named parameters under a prefix.
inline void write_params(torch::serialize::OutputArchive& a, torch::nn::Module& m,
                         const std::string& prefix) {
  for (const auto& p : m.named_parameters()) a.write(prefix + p.key(), p.value());
}

inline torch::Tensor vec_tensor(const std::vector<float>& v) {
  return torch::from_blob(const_cast<float*>(v.data()), {static_cast<long>(v.size())},
                          torch::kFloat32)
      .clone();
}
inline std::vector<float> tensor_vec(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous().to(torch::kFloat32);
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// Inference checkpoint: format tag, config text, normaliser, weights.
inline void save_policy(const std::string& path, PolicyNetImpl& net, const Normalizer& n) {
  torch::serialize::OutputArchive a;
  a.write("format", c10::IValue(std::string("amflow.diffusion_policy")));
  a.write("format_version", c10::IValue(static_cast<int64_t>(1)));
  a.write("config", c10::IValue(net.cfg.to_text()));
  a.write("normalizer.lowdim_scale", vec_tensor(n.lowdim_scale));
  a.write("normalizer.lowdim_offset", vec_tensor(n.lowdim_offset));
  a.write("normalizer.action_scale", vec_tensor(n.action_scale));
  a.write("normalizer.action_offset", vec_tensor(n.action_offset));
  std::vector<float> constant = n.action_constant;
  constant.resize(n.action_scale.size(), 0.0f);
  a.write("normalizer.action_constant", vec_tensor(constant));
  write_params(a, net, "model.");
  a.save_to(path);
}

}  // namespace amflow::policy::nets
