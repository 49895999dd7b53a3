#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "amflow/policy/augment.hpp"

using namespace amflow::policy;

namespace {
// A 2x2 image: red, green, blue and a dark orange, CHW.
std::vector<float> sample_image() {
  const float px[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.6f, 0.3f, 0.1f}};
  std::vector<float> img(12);
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c) img[static_cast<std::size_t>(c * 4 + i)] = px[i][c];
  return img;
}
float at(const std::vector<float>& img, int c, int i) {
  return img[static_cast<std::size_t>(c * 4 + i)];
}
}  // namespace

TEST(ColorJitter, HsvMatchesPythonColorsys) {
  // Reference values: Python's colorsys.rgb_to_hsv.
  float h, s, v;
  rgb_to_hsv(0.2f, 0.4f, 0.6f, &h, &s, &v);
  EXPECT_NEAR(h, 0.5833333, 1e-6);
  EXPECT_NEAR(s, 0.6666667, 1e-6);
  EXPECT_NEAR(v, 0.6, 1e-6);
  rgb_to_hsv(0.9f, 0.1f, 0.5f, &h, &s, &v);
  EXPECT_NEAR(h, 0.9166667, 1e-6);
  EXPECT_NEAR(s, 0.8888889, 1e-6);
  rgb_to_hsv(0.3f, 0.3f, 0.3f, &h, &s, &v);
  EXPECT_EQ(s, 0.0f);
  EXPECT_NEAR(v, 0.3, 1e-7);
}

TEST(ColorJitter, HsvRoundTrips) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int k = 0; k < 1000; ++k) {
    const float r = u(gen), g = u(gen), b = u(gen);
    float h, s, v, r2, g2, b2;
    rgb_to_hsv(r, g, b, &h, &s, &v);
    hsv_to_rgb(h, s, v, &r2, &g2, &b2);
    EXPECT_NEAR(r2, r, 2e-6);
    EXPECT_NEAR(g2, g, 2e-6);
    EXPECT_NEAR(b2, b, 2e-6);
  }
}

TEST(ColorJitter, IdentityFactorsChangeNothing) {
  std::vector<float> img = sample_image();
  const std::vector<float> before = img;
  apply_color_jitter(img.data(), 2, 2, JitterFactors{});
  EXPECT_EQ(img, before);
}

TEST(ColorJitter, BrightnessScalesAndClamps) {
  std::vector<float> img = sample_image();
  apply_color_jitter(img.data(), 2, 2, JitterFactors{.brightness = 1.5});
  EXPECT_FLOAT_EQ(at(img, 0, 0), 1.0f);  // 1.5 clamped
  EXPECT_FLOAT_EQ(at(img, 0, 3), 0.9f);
  EXPECT_FLOAT_EQ(at(img, 1, 3), 0.45f);
  EXPECT_FLOAT_EQ(at(img, 2, 3), 0.15f);
}

TEST(ColorJitter, ZeroContrastGivesTheMeanGreyAndZeroSaturationEachPixelsGrey) {
  std::vector<float> img = sample_image();
  apply_color_jitter(img.data(), 2, 2, JitterFactors{.contrast = 0.0});
  // Mean of the lumas 0.299, 0.587, 0.114 and 0.6*0.299 + 0.3*0.587 + 0.1*0.114.
  const float mean = (0.299f + 0.587f + 0.114f + 0.3669f) / 4.0f;
  for (float x : img) EXPECT_NEAR(x, mean, 1e-6);

  img = sample_image();
  apply_color_jitter(img.data(), 2, 2, JitterFactors{.saturation = 0.0});
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(at(img, c, 0), 0.299f, 1e-6);
    EXPECT_NEAR(at(img, c, 3), 0.3669f, 1e-6);
  }
}

TEST(ColorJitter, HueShiftOfAThirdTurnMapsRedToGreenToBlue) {
  std::vector<float> img = sample_image();
  apply_color_jitter(img.data(), 2, 2, JitterFactors{.hue_shift = 1.0 / 3.0});
  EXPECT_NEAR(at(img, 1, 0), 1.0f, 1e-5);  // red -> green
  EXPECT_NEAR(at(img, 0, 0), 0.0f, 1e-5);
  EXPECT_NEAR(at(img, 2, 1), 1.0f, 1e-5);  // green -> blue
  EXPECT_NEAR(at(img, 0, 2), 1.0f, 1e-5);  // blue -> red
  // The orange keeps its value and saturation.
  float h0, s0, v0, h1, s1, v1;
  rgb_to_hsv(0.6f, 0.3f, 0.1f, &h0, &s0, &v0);
  rgb_to_hsv(at(img, 0, 3), at(img, 1, 3), at(img, 2, 3), &h1, &s1, &v1);
  EXPECT_NEAR(v1, v0, 1e-6);
  EXPECT_NEAR(s1, s0, 1e-6);
  EXPECT_NEAR(h1, h0 + 1.0 / 3.0, 1e-6);
}

TEST(ColorJitter, DrawsWithinTheRanges) {
  const ColorJitter j{.brightness = 0.3, .contrast = 0.4, .saturation = 1.5, .hue = 0.08};
  EXPECT_TRUE(j.enabled());
  EXPECT_FALSE(ColorJitter{}.enabled());
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double lo = 10, hi = -10;
  for (int k = 0; k < 2000; ++k) {
    const JitterFactors f = draw_jitter(j, [&] { return u(gen); });
    EXPECT_GE(f.brightness, 0.7);
    EXPECT_LE(f.brightness, 1.3);
    EXPECT_GE(f.contrast, 0.6);
    EXPECT_LE(f.contrast, 1.4);
    EXPECT_GE(f.saturation, 0.0);  // range > 1: the lower end is 0
    EXPECT_LE(f.saturation, 2.5);
    lo = std::min(lo, f.hue_shift);
    hi = std::max(hi, f.hue_shift);
  }
  EXPECT_GE(lo, -0.08);
  EXPECT_LE(hi, 0.08);
  EXPECT_LT(lo, -0.07);  // the whole range is used
  EXPECT_GT(hi, 0.07);
}
