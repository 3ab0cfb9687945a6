// Gradient-magnitude modulation and sample filters: the golden extension (shear-image and
// raycast agree) and the functional datapath against it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "sim/error.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

Scene scene(const std::string& extra) {
  const std::string text = R"(name: modulation
volume:
  phantom: {kind: marschner-lobb, size: [33, 33, 33], bits: 8}
camera: {image: [64, 64], azimuth: 31, elevation: 17, zoom: 1.1}
classification:
  table:
    size: 4096
    points: [[0, 0, 0, 0, 0], [0.4, 0.3, 0.6, 1.0, 0.3], [1.0, 1.0, 0.8, 0.3, 0.7]]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.3, diffuse: 0.6, specular: 0.4, exponent: 10}
blend: {mode: front_to_back}
)" + extra;
  return parse_scene(text, "<modulation test>", ".");
}

struct Err {
  double max = 0.0, rmse = 0.0, over4 = 0.0;
};

Err error(const Image& f, const Image& g) {
  Err e;
  double s2 = 0.0;
  std::size_t over = 0;
  const std::size_t n = f.rgba.size() / 4;
  for (std::size_t i = 0; i < n; ++i) {
    double pm = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double d = std::abs(f.rgba[4 * i + k] - g.rgba[4 * i + k]) * 255.0;
      pm = std::max(pm, d);
      s2 += d * d;
    }
    e.max = std::max(e.max, pm);
    if (pm > 4.0) ++over;
  }
  e.rmse = std::sqrt(s2 / (4.0 * n));
  e.over4 = static_cast<double>(over) / n;
  return e;
}

const char* kCases[] = {
    // modulation of each term, then all of them (the Marschner-Lobb signal's world gradient
    // magnitude reaches about 0.1 per world unit at this size)
    "gradient_modulation: {opacity: true, full_scale: 0.08}\n",
    "gradient_modulation: {emissive: true, diffuse: true, full_scale: 0.08, table: [0.2, 1.0]}\n",
    "gradient_modulation: {specular: true, full_scale: 0.05, table: [0, 0.3, 1, 1]}\n",
    "gradient_modulation: {opacity: true, emissive: true, diffuse: true, specular: true, "
    "full_scale: 0.1}\n",
    // filters
    "filters: {sample_alpha: [0.05, 1.0]}\n", "filters: {accumulated_alpha: [0.0, 0.6]}\n",
    "filters: {gradient_magnitude: [0.02, 1.0]}\n",
    "filters: {gradient_magnitude: [0.0, 0.05]}\n",              // MIP
    "gradient_modulation: {opacity: true, full_scale: 0.08}\n",  // sum and count
};

Scene case_scene(int i) {
  Scene s = scene(kCases[i]);
  if (i == 7) s.blend.mode = BlendMode::Mip;
  if (i == 8) {
    s.blend.mode = BlendMode::SumAndCount;
    s.shading.enabled = false;
  }
  return s;
}

class Modulation : public ::testing::TestWithParam<int> {};

TEST_P(Modulation, GoldenRenderersAgree) {
  const Scene s = case_scene(GetParam());
  const Image a = render_golden(s), b = render_raycast(s);
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
    ASSERT_NEAR(a.rgba[i], b.rgba[i], 1e-6 * std::max(1.0, std::abs(a.rgba[i]))) << i;
}

TEST_P(Modulation, FunctionalWithinBudget) {
  const Scene s = case_scene(GetParam());
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  const Image g = render_golden(s);
  if (s.blend.mode == BlendMode::SumAndCount) {
    // sum within 1/4095 per sample plus the 256-entry modulation table (≤ 1/510 per sample)
    for (std::size_t i = 0; i < g.rgba.size(); i += 4) {
      ASSERT_EQ(f.image.rgba[i + 1], g.rgba[i + 1]);
      ASSERT_LE(std::abs(f.image.rgba[i] - g.rgba[i]),
                g.rgba[i + 1] * (1.0 / 4095 + 1.0 / 510) + 1e-9);
    }
    return;
  }
  // The feature changes the picture (against the same scene without it).
  Scene plain = case_scene(GetParam());
  plain.gradient_modulation = GradientModulation{};
  plain.filters = SampleFilters{};
  EXPECT_GT(error(render_golden(plain), g).max, 8.0) << "case " << GetParam() << " has no effect";
  const Err e = error(f.image, g);
  std::printf("[ figures  ] case %d: max %.3f LSB rmse %.4f LSB over4 %.4f\n", GetParam(), e.max,
              e.rmse, e.over4);
  // Modulation: within the composite budget plus the modulation table's resolution. Filters:
  // a sample within rounding of a bound can pass in one and fail in the other, so only the
  // share of such pixels is bounded.
  const bool filtered = s.filters.any();
  if (!filtered) {
    EXPECT_LE(e.max, 6.0);
    EXPECT_LE(e.rmse, 0.5);
  } else {
    EXPECT_LE(e.over4, 0.03);
    EXPECT_LE(e.rmse, 2.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, Modulation, ::testing::Range(0, 9));

TEST(Modulation, ParsedFromTheSceneFile) {
  const Scene s = scene(
      "gradient_modulation: {opacity: true, specular: true, full_scale: 2, table: [0, 1]}\n"
      "filters: {sample_alpha: [0.1, 0.9], accumulated_alpha: [0, 0.5], "
      "gradient_magnitude: [0.5, 3]}\n");
  EXPECT_TRUE(s.gradient_modulation.opacity);
  EXPECT_TRUE(s.gradient_modulation.specular);
  EXPECT_FALSE(s.gradient_modulation.diffuse);
  EXPECT_EQ(s.gradient_modulation.full_scale, 2.0);
  EXPECT_TRUE(s.filters.sample_alpha.enabled);
  EXPECT_EQ(s.filters.accumulated_alpha.hi, 0.5);
  EXPECT_EQ(s.filters.gradient_magnitude.lo, 0.5);
  EXPECT_THROW(scene("gradient_modulation: {full_scale: 0}\n"), Error);
  EXPECT_THROW(scene("gradient_modulation: {table: [0, 2]}\n"), Error);
  EXPECT_THROW(scene("filters: {sample_alpha: [0.5, 0.1]}\n"), Error);
  EXPECT_THROW(scene("filters: {nonsense: [0, 1]}\n"), Error);
}

}  // namespace
}  // namespace vpsim
