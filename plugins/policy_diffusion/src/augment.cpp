#include "amflow/policy/augment.hpp"

#include <algorithm>
#include <cmath>

namespace amflow::policy {
namespace {
inline float clamp01(float x) { return std::clamp(x, 0.0f, 1.0f); }
inline float grey(float r, float g, float b) { return 0.299f * r + 0.587f * g + 0.114f * b; }
}  // namespace

void rgb_to_hsv(float r, float g, float b, float* h, float* s, float* v) {
  const float mx = std::max({r, g, b}), mn = std::min({r, g, b}), d = mx - mn;
  *v = mx;
  *s = mx > 0.0f ? d / mx : 0.0f;
  if (d <= 0.0f) {
    *h = 0.0f;
    return;
  }
  float hh;
  if (mx == r)
    hh = (g - b) / d;
  else if (mx == g)
    hh = 2.0f + (b - r) / d;
  else
    hh = 4.0f + (r - g) / d;
  hh /= 6.0f;
  *h = hh - std::floor(hh);
}

void hsv_to_rgb(float h, float s, float v, float* r, float* g, float* b) {
  const float h6 = (h - std::floor(h)) * 6.0f;
  const int sector = std::min(5, static_cast<int>(h6));
  const float f = h6 - static_cast<float>(sector);
  const float p = v * (1.0f - s), q = v * (1.0f - s * f), t = v * (1.0f - s * (1.0f - f));
  switch (sector) {
    case 0:
      *r = v, *g = t, *b = p;
      break;
    case 1:
      *r = q, *g = v, *b = p;
      break;
    case 2:
      *r = p, *g = v, *b = t;
      break;
    case 3:
      *r = p, *g = q, *b = v;
      break;
    case 4:
      *r = t, *g = p, *b = v;
      break;
    default:
      *r = v, *g = p, *b = q;
      break;
  }
}

void apply_color_jitter(float* chw, int h, int w, const JitterFactors& f) {
  const int n = h * w;
  float* R = chw;
  float* G = chw + n;
  float* B = chw + 2 * n;
  if (f.brightness != 1.0) {
    const float k = static_cast<float>(f.brightness);
    for (int i = 0; i < 3 * n; ++i) chw[i] = clamp01(chw[i] * k);
  }
  if (f.contrast != 1.0) {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += grey(R[i], G[i], B[i]);
    const float mean = static_cast<float>(sum / n), k = static_cast<float>(f.contrast);
    for (int i = 0; i < 3 * n; ++i) chw[i] = clamp01(k * chw[i] + (1.0f - k) * mean);
  }
  if (f.saturation != 1.0) {
    const float k = static_cast<float>(f.saturation);
    for (int i = 0; i < n; ++i) {
      const float gr = grey(R[i], G[i], B[i]);
      R[i] = clamp01(k * R[i] + (1.0f - k) * gr);
      G[i] = clamp01(k * G[i] + (1.0f - k) * gr);
      B[i] = clamp01(k * B[i] + (1.0f - k) * gr);
    }
  }
  if (f.hue_shift != 0.0) {
    const float dh = static_cast<float>(f.hue_shift);
    for (int i = 0; i < n; ++i) {
      float hh, s, v;
      rgb_to_hsv(R[i], G[i], B[i], &hh, &s, &v);
      hsv_to_rgb(hh + dh, s, v, &R[i], &G[i], &B[i]);
    }
  }
}

}  // namespace amflow::policy
