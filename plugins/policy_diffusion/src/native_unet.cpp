#include "native_unet.hpp"

#include <cmath>
#include <stdexcept>

#include "native_gemm.hpp"

namespace amflow::policy::native {

namespace {

// As nets::groups_for (GroupNorm needs groups | channels).
int groups_for(int channels, int wanted) {
  int g = std::min(wanted, channels);
  while (channels % g) --g;
  return g;
}

// x tanh(softplus(x)) as x n / (n + 2), n = e^x (e^x + 2): the same
// function without log1p and tanh (tanh(log(1 + e^x)) = n / (n + 2)).
inline float mish(float x) {
  if (x > 20.0f) return x;  // n / (n + 2) is 1 in float; and e^2x would overflow past ~44
  const float e = std::exp(x);
  const float n = e * (e + 2.0f);
  return x * n / (n + 2.0f);
}

std::string shape_text(const std::vector<long>& s) {
  std::string r = "[";
  for (std::size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

struct Weights {
  const ParamLookup& lookup;
  std::string prefix;
  const float* get(const std::string& name, const std::vector<long>& shape, bool optional = false) {
    const Param p = lookup(prefix + name);
    if (!p.data) {
      if (optional) return nullptr;
      throw std::runtime_error("native U-Net: no parameter '" + prefix + name + "'");
    }
    if (p.shape != shape)
      throw std::runtime_error("native U-Net: parameter '" + prefix + name + "' has shape " +
                               shape_text(p.shape) + ", expected " + shape_text(shape));
    return p.data;
  }
};

// Conv1d (or ConvTranspose1d, as the convolution of the zero-stuffed input
// with the flipped, transposed kernel) as one packed product with the
// input's columns (im2col: cin * k rows, one column per output sample).
struct Conv {
  int cin = 0, cout = 0, k = 1, stride = 1, pad = 0;
  bool transpose = false;
  std::vector<float> packed, bias;

  Conv() = default;
  Conv(Weights& w, const std::string& name, int in, int out, int kernel, int s, int p, bool tr)
      : cin(in), cout(out), k(kernel), stride(s), pad(p), transpose(tr) {
    const long ci = in, co = out, kk = kernel;
    const float* W =
        w.get(name + ".weight", tr ? std::vector<long>{ci, co, kk} : std::vector<long>{co, ci, kk});
    const float* B = w.get(name + ".bias", {co});
    std::vector<float> rows(static_cast<std::size_t>(out) * in * kernel);
    for (int o = 0; o < out; ++o)
      for (int i = 0; i < in; ++i)
        for (int j = 0; j < kernel; ++j)
          rows[(static_cast<std::size_t>(o) * in + i) * kernel + j] =
              tr ? W[(static_cast<std::size_t>(i) * out + o) * kernel + (kernel - 1 - j)]
                 : W[(static_cast<std::size_t>(o) * in + i) * kernel + j];
    packed = pack_rows(rows.data(), out, in * kernel);
    bias.assign(B, B + out);
  }
  int out_len(int T) const {
    return transpose ? (T - 1) * stride - 2 * pad + k : (T + 2 * pad - k) / stride + 1;
  }
  std::size_t col_size(int T) const {
    return static_cast<std::size_t>(cin) * k * static_cast<std::size_t>(out_len(T));
  }
  // x [cin][T] -> y [cout][out_len(T)]; col holds col_size(T) floats.
  void forward(const float* x, int T, float* col, float* y) const {
    const int To = out_len(T);
    if (k == 1 && stride == 1 && pad == 0 && !transpose) {
      gemm(packed.data(), bias.data(), cout, cin, x, T, y);
      return;
    }
    float* c = col;
    for (int i = 0; i < cin; ++i) {
      const float* xi = x + static_cast<std::size_t>(i) * T;
      for (int j = 0; j < k; ++j, c += To)
        for (int t = 0; t < To; ++t) {
          float v = 0.0f;
          if (!transpose) {
            const int m = stride * t + j - pad;
            if (m >= 0 && m < T) v = xi[m];
          } else {  // zero-stuffed input, padded by k - 1 - pad
            const int m = t + j - (k - 1 - pad);
            if (m >= 0 && m % stride == 0 && m / stride < T) v = xi[m / stride];
          }
          c[t] = v;
        }
    }
    gemm(packed.data(), bias.data(), cout, cin * k, col, To, y);
  }
};

// GroupNorm (eps 1e-5, as torch's default) then Mish, in place on [c][T].
struct NormMish {
  int c = 0, groups = 1;
  std::vector<float> gamma, beta;
  NormMish() = default;
  NormMish(Weights& w, const std::string& name, int channels, int wanted)
      : c(channels), groups(groups_for(channels, wanted)) {
    const float* g = w.get(name + ".weight", {channels});
    const float* b = w.get(name + ".bias", {channels});
    gamma.assign(g, g + channels);
    beta.assign(b, b + channels);
  }
  void apply(float* x, int T) const {
    const int per = c / groups;
    const std::size_t n = static_cast<std::size_t>(per) * T;
    for (int g = 0; g < groups; ++g) {
      float* xg = x + static_cast<std::size_t>(g) * n;
      double s = 0.0, s2 = 0.0;
      for (std::size_t i = 0; i < n; ++i) s += xg[i];
      const double mean = s / static_cast<double>(n);
      for (std::size_t i = 0; i < n; ++i) {
        const double d = xg[i] - mean;
        s2 += d * d;
      }
      const float rstd = static_cast<float>(1.0 / std::sqrt(s2 / static_cast<double>(n) + 1e-5));
      const float m = static_cast<float>(mean);
      for (int ch = 0; ch < per; ++ch) {
        const int cc = g * per + ch;
        const float a = rstd * gamma[static_cast<std::size_t>(cc)];
        const float b = beta[static_cast<std::size_t>(cc)] - m * a;
        float* xc = xg + static_cast<std::size_t>(ch) * T;
        for (int t = 0; t < T; ++t) xc[t] = mish(xc[t] * a + b);
      }
    }
  }
};

// Conv1d -> GroupNorm -> Mish (nets::Conv1dBlock).
struct ConvBlock {
  Conv conv;
  NormMish norm;
  ConvBlock() = default;
  ConvBlock(Weights& w, const std::string& name, int in, int out, int k, int groups)
      : conv(w, name + ".conv", in, out, k, 1, k / 2, false),
        norm(w, name + ".norm", out, groups) {}
  void forward(const float* x, int T, float* col, float* y) const {
    conv.forward(x, T, col, y);
    norm.apply(y, T);
  }
};

// nets::CondResBlock, with its FiLM split into a timestep part (a table,
// one row per sampler timestep) and an observation part.
struct ResBlock {
  int in = 0, out = 0, T = 0;
  ConvBlock b0, b1;
  Conv skip;
  bool has_skip = false;
  std::vector<float> film_t_packed, film_c_packed, film_bias;  // [2 out] x [E] and x [cond]
  std::vector<float> film_t;                                   // [timesteps][2 out]
  std::vector<float> film_c;                                   // [2 out]
  std::vector<float> h, s;                                     // [out][T]

  ResBlock(Weights& w, const std::string& name, int in_ch, int out_ch, int embed, int cond, int k,
           int groups, int len)
      : in(in_ch),
        out(out_ch),
        T(len),
        b0(w, name + ".b0", in_ch, out_ch, k, groups),
        b1(w, name + ".b1", out_ch, out_ch, k, groups) {
    if (w.get(name + ".skip.weight", {out_ch, in_ch, 1}, true)) {
      skip = Conv(w, name + ".skip", in_ch, out_ch, 1, 1, 0, false);
      has_skip = true;
    } else if (in_ch != out_ch) {
      throw std::runtime_error("native U-Net: '" + w.prefix + name +
                               "' changes the channel count but has no skip convolution");
    }
    const int total = embed + cond;
    const float* F = w.get(name + ".film.weight", {2L * out_ch, total});
    const float* Fb = w.get(name + ".film.bias", {2L * out_ch});
    std::vector<float> ft(static_cast<std::size_t>(2 * out_ch) * embed),
        fc(static_cast<std::size_t>(2 * out_ch) * cond);
    for (int r = 0; r < 2 * out_ch; ++r) {
      for (int j = 0; j < embed; ++j)
        ft[static_cast<std::size_t>(r) * embed + j] = F[static_cast<std::size_t>(r) * total + j];
      for (int j = 0; j < cond; ++j)
        fc[static_cast<std::size_t>(r) * cond + j] =
            F[static_cast<std::size_t>(r) * total + embed + j];
    }
    film_t_packed = pack_rows(ft.data(), 2 * out_ch, embed);
    film_c_packed = pack_rows(fc.data(), 2 * out_ch, cond);
    film_bias.assign(Fb, Fb + 2 * out_ch);
    film_c.resize(static_cast<std::size_t>(2 * out_ch));
    h.resize(static_cast<std::size_t>(out_ch) * len);
    s.resize(h.size());
  }
  std::size_t col_size() const { return std::max(b0.conv.col_size(T), b1.conv.col_size(T)); }
  void forward(const float* x, int index, float* col, float* y) {
    b0.forward(x, T, col, h.data());
    const float* ft = film_t.data() + static_cast<std::size_t>(index) * 2 * out;
    for (int ch = 0; ch < out; ++ch) {
      const float scale = ft[ch] + film_c[static_cast<std::size_t>(ch)];
      const float shift = ft[out + ch] + film_c[static_cast<std::size_t>(out + ch)];
      float* hc = h.data() + static_cast<std::size_t>(ch) * T;
      for (int t = 0; t < T; ++t) hc[t] = scale * hc[t] + shift;
    }
    b1.forward(h.data(), T, col, y);
    const float* r = x;
    if (has_skip) {
      skip.forward(x, T, col, s.data());
      r = s.data();
    }
    const std::size_t n = static_cast<std::size_t>(out) * T;
    for (std::size_t i = 0; i < n; ++i) y[i] += r[i];
  }
};

}  // namespace

struct NativeUnet::Impl {
  PolicyConfig cfg;
  int embed = 0, cond = 0, horizon = 0, da = 0;
  std::vector<ResBlock> down_a, down_b, mid, up_a, up_b;
  std::vector<Conv> downs, ups;
  ConvBlock final_block;
  Conv final_conv;
  int timesteps = 0;
  // Activations: the input, each level's skip and a ping-pong pair, all
  // sized for the finest level; the concatenation; im2col scratch.
  std::vector<float> x_in, a, b, cat, col, mish_cond, y_out;
  std::vector<std::vector<float>> skips;

  template <typename F>
  void each_block(F&& f) {
    for (auto* v : {&down_a, &down_b, &mid, &up_a, &up_b})
      for (ResBlock& r : *v) f(r);
  }
};

NativeUnet::NativeUnet(const PolicyConfig& c, const ParamLookup& params)
    : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.cfg = c;
  I.embed = c.step_embed_dim;
  I.cond = c.cond_dim();
  I.horizon = c.horizon;
  I.da = c.action_dim;
  Weights w{params, ""};
  const int k = c.kernel_size, g = c.n_groups;
  std::vector<int> dims{c.action_dim};
  dims.insert(dims.end(), c.down_dims.begin(), c.down_dims.end());
  const int levels = static_cast<int>(c.down_dims.size());
  std::size_t col = 0, widest = static_cast<std::size_t>(c.action_dim) * c.horizon;
  int T = c.horizon;
  for (int i = 0; i < levels; ++i) {
    const std::string n = std::to_string(i);
    I.down_a.emplace_back(w, "down" + n + "a", dims[i], dims[i + 1], I.embed, I.cond, k, g, T);
    I.down_b.emplace_back(w, "down" + n + "b", dims[i + 1], dims[i + 1], I.embed, I.cond, k, g, T);
    col = std::max({col, I.down_a.back().col_size(), I.down_b.back().col_size()});
    widest = std::max(widest, static_cast<std::size_t>(dims[i + 1]) * T);
    I.skips.emplace_back(static_cast<std::size_t>(dims[i + 1]) * T);
    if (i + 1 < levels) {
      I.downs.emplace_back(w, "down" + n + "s", dims[i + 1], dims[i + 1], 3, 2, 1, false);
      col = std::max(col, I.downs.back().col_size(T));
      T = I.downs.back().out_len(T);
    }
  }
  const int md = dims.back();
  I.mid.emplace_back(w, "mid0", md, md, I.embed, I.cond, k, g, T);
  I.mid.emplace_back(w, "mid1", md, md, I.embed, I.cond, k, g, T);
  col = std::max({col, I.mid[0].col_size(), I.mid[1].col_size()});
  std::size_t cat = 0;
  for (int i = levels - 1, j = 0; i >= 1; --i, ++j) {
    const std::string n = std::to_string(j);
    cat = std::max(cat, static_cast<std::size_t>(2 * dims[i + 1]) * T);
    I.up_a.emplace_back(w, "up" + n + "a", 2 * dims[i + 1], dims[i], I.embed, I.cond, k, g, T);
    I.up_b.emplace_back(w, "up" + n + "b", dims[i], dims[i], I.embed, I.cond, k, g, T);
    col = std::max({col, I.up_a.back().col_size(), I.up_b.back().col_size()});
    I.ups.emplace_back(w, "up" + n + "s", dims[i], dims[i], 4, 2, 1, true);
    col = std::max(col, I.ups.back().col_size(T));
    T = I.ups.back().out_len(T);
    widest = std::max(widest, static_cast<std::size_t>(dims[i]) * T);
  }
  if (T != c.horizon)
    throw std::runtime_error("native U-Net: the up levels end at " + std::to_string(T) +
                             " samples, not the horizon " + std::to_string(c.horizon));
  I.final_block = ConvBlock(w, "final_block", dims[1], dims[1], k, g);
  I.final_conv = Conv(w, "final_conv", dims[1], c.action_dim, 1, 1, 0, false);
  col = std::max(col, I.final_block.conv.col_size(T));
  I.x_in.resize(static_cast<std::size_t>(c.action_dim) * c.horizon);
  I.y_out.resize(I.x_in.size());
  I.a.resize(widest);
  I.b.resize(widest);
  I.cat.resize(cat);
  I.col.resize(col);
  I.mish_cond.resize(static_cast<std::size_t>(std::max(I.embed, I.cond)));
}

NativeUnet::~NativeUnet() = default;

void NativeUnet::set_timesteps(const std::vector<int>& timesteps,
                               const std::vector<float>& embeddings) {
  Impl& I = *impl_;
  const std::size_t n = timesteps.size(), E = static_cast<std::size_t>(I.embed);
  if (embeddings.size() != n * E)
    throw std::invalid_argument("NativeUnet::set_timesteps: " + std::to_string(n) +
                                " timesteps need " + std::to_string(n * E) +
                                " embedding values, got " + std::to_string(embeddings.size()));
  I.timesteps = static_cast<int>(n);
  std::vector<float> m(E);
  I.each_block([&](ResBlock& r) { r.film_t.assign(n * 2 * r.out, 0.0f); });
  for (std::size_t s = 0; s < n; ++s) {
    for (std::size_t j = 0; j < E; ++j) m[j] = mish(embeddings[s * E + j]);
    I.each_block([&](ResBlock& r) {
      gemm(r.film_t_packed.data(), nullptr, 2 * r.out, I.embed, m.data(), 1,
           r.film_t.data() + s * 2 * r.out);
    });
  }
}

void NativeUnet::set_condition(const float* global_cond) {
  Impl& I = *impl_;
  for (int j = 0; j < I.cond; ++j) I.mish_cond[static_cast<std::size_t>(j)] = mish(global_cond[j]);
  I.each_block([&](ResBlock& r) {
    gemm(r.film_c_packed.data(), r.film_bias.data(), 2 * r.out, I.cond, I.mish_cond.data(), 1,
         r.film_c.data());
  });
}

void NativeUnet::eps(int index, const float* x, float* eps_out) {
  Impl& I = *impl_;
  const int H = I.horizon, D = I.da;
  for (int t = 0; t < H; ++t)  // [T][Da] -> [Da][T]
    for (int d = 0; d < D; ++d)
      I.x_in[static_cast<std::size_t>(d) * H + t] = x[static_cast<std::size_t>(t) * D + d];
  float* col = I.col.data();
  const float* cur = I.x_in.data();
  const std::size_t levels = I.down_a.size();
  for (std::size_t i = 0; i < levels; ++i) {
    I.down_a[i].forward(cur, index, col, I.a.data());
    I.down_b[i].forward(I.a.data(), index, col, I.skips[i].data());
    cur = I.skips[i].data();
    if (i < I.downs.size()) {
      I.downs[i].forward(cur, I.down_a[i].T, col, I.b.data());
      cur = I.b.data();
    }
  }
  I.mid[0].forward(cur, index, col, I.a.data());
  I.mid[1].forward(I.a.data(), index, col, I.b.data());
  cur = I.b.data();
  for (std::size_t j = 0; j < I.up_a.size(); ++j) {
    // Channel-major activations: concatenating channels is appending.
    const std::vector<float>& sk = I.skips[levels - 1 - j];
    const std::size_t n = sk.size();
    std::copy(cur, cur + n, I.cat.begin());
    std::copy(sk.begin(), sk.end(), I.cat.begin() + static_cast<long>(n));
    I.up_a[j].forward(I.cat.data(), index, col, I.a.data());
    I.up_b[j].forward(I.a.data(), index, col, I.b.data());
    I.ups[j].forward(I.b.data(), I.up_a[j].T, col, I.a.data());
    cur = I.a.data();
  }
  float* fb = cur == I.b.data() ? I.a.data() : I.b.data();  // (one level: cur is b)
  I.final_block.forward(cur, H, col, fb);
  I.final_conv.forward(fb, H, col, I.y_out.data());
  for (int t = 0; t < H; ++t)
    for (int d = 0; d < D; ++d)
      eps_out[static_cast<std::size_t>(t) * D + d] = I.y_out[static_cast<std::size_t>(d) * H + t];
}

}  // namespace amflow::policy::native
