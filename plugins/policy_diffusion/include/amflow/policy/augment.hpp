#pragma once
/// @file
/// Colour augmentation of training images (no libtorch): the ColorJitter of
/// torchvision that UMI trains its policies with (brightness 0.3, contrast
/// 0.4, saturation 0.5, hue 0.08), so that a policy trained under one
/// lighting does not depend on its exact colours. Applied in a fixed order
/// (brightness, contrast, saturation, hue) to float CHW images in [0, 1].

#include <cstdint>

namespace amflow::policy {

/// Jitter ranges: each factor is drawn uniformly from [max(0, 1 - r), 1 + r]
/// (hue: a shift uniform in [-hue, hue] of a full turn). All 0: no change.
struct ColorJitter {
  double brightness = 0.0;
  double contrast = 0.0;
  double saturation = 0.0;
  double hue = 0.0;  ///< at most 0.5
  bool enabled() const { return brightness > 0 || contrast > 0 || saturation > 0 || hue > 0; }
};

/// One draw of the factors (brightness, contrast, saturation: multipliers;
/// hue_shift: fraction of a turn).
struct JitterFactors {
  double brightness = 1.0, contrast = 1.0, saturation = 1.0, hue_shift = 0.0;
};

/// Draws factors from `u`, which returns uniform numbers in [0, 1).
template <class Uniform>
JitterFactors draw_jitter(const ColorJitter& j, Uniform&& u) {
  auto factor = [&](double r) {
    const double lo = r > 1.0 ? 0.0 : 1.0 - r;
    return lo + (1.0 + r - lo) * u();
  };
  JitterFactors f;
  f.brightness = factor(j.brightness);
  f.contrast = factor(j.contrast);
  f.saturation = factor(j.saturation);
  f.hue_shift = -j.hue + 2.0 * j.hue * u();
  return f;
}

/// Applies `f` in place to one image, float planes R, G, B of h * w values
/// each (CHW), values in [0, 1]; results are clamped to [0, 1] after each
/// stage as torchvision does. Grey is ITU-R 601 luma (0.299, 0.587, 0.114);
/// contrast blends with the image's mean grey, saturation with each pixel's
/// grey, hue rotates the HSV hue.
void apply_color_jitter(float* chw, int h, int w, const JitterFactors& f);

/// The HSV <-> RGB conversions used for the hue shift (h, s, v in [0, 1]).
void rgb_to_hsv(float r, float g, float b, float* h, float* s, float* v);
void hsv_to_rgb(float h, float s, float v, float* r, float* g, float* b);

}  // namespace amflow::policy
