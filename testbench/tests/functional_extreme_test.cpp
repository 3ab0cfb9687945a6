// Stiff and extreme cases of the functional renderer (issue list in docs/datapath.md,
// "Extreme cases"): alpha at 0 and 1 and one LSB away, sampling factors 0.5 and 8 with
// near-opaque tables, saturating accumulations, zero and maximal gradients, 4- and 16-bit
// fields, table ends, early-ray-termination thresholds 0 and 1; the sphere's flat core
// magnified (zero gradients: counted, and continuous under gradient-magnitude modulation).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

using pipelines::DatapathConfig;

Scene base_scene(const std::string& extra = "", const std::vector<std::string>& overrides = {}) {
  const std::string text = R"(name: extreme
volume:
  phantom: {kind: sphere, size: [24, 24, 24], bits: 8, radius: 0.7}
camera: {image: [48, 48], azimuth: 27, elevation: 14, zoom: 1.2}
classification:
  table:
    size: 4096
    points: [[0, 0, 0, 0, 0], [0.3, 0.2, 0.5, 1.0, 0.2], [1.0, 1.0, 0.9, 0.4, 0.8]]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
)" + extra;
  return parse_scene(text, "<extreme test>", ".", overrides);
}

void set_uniform_table(Scene& s, uint8_t r, uint8_t g, uint8_t b, uint16_t a) {
  for (auto& e : s.classification.table.entries) e = {r, g, b, a};
}

double max_lsb(const Image& f, const Image& g) {
  double m = 0.0;
  for (std::size_t i = 0; i < f.rgba.size(); ++i)
    m = std::max(m, std::abs(f.rgba[i] - g.rgba[i]) * 255.0);
  return m;
}

TEST(FunctionalExtreme, AlphaZeroGivesAnEmptyImageAsTheGolden) {
  Scene s = base_scene();
  set_uniform_table(s, 255, 255, 255, 0);
  const FunctionalResult f = render_functional(s, DatapathConfig{});
  for (double v : f.image.rgba) ASSERT_EQ(v, 0.0);
  EXPECT_EQ(max_lsb(f.image, render_golden(s)), 0.0);
}

TEST(FunctionalExtreme, AlphaOneAndOneLsbAway) {
  for (uint16_t a : {uint16_t{1}, uint16_t{4094}, uint16_t{4095}}) {
    Scene s = base_scene();
    set_uniform_table(s, 200, 100, 50, a);
    const FunctionalResult f = render_functional(s, DatapathConfig{});
    const Image g = render_golden(s);
    EXPECT_LE(max_lsb(f.image, g), 2.0) << "alpha code " << a;
  }
}

TEST(FunctionalExtreme, SamplingHalfAndEightWithNearOpaqueTables) {
  for (const char* zs : {"0.5", "8"})
    for (uint16_t a : {uint16_t{3900}, uint16_t{4094}, uint16_t{1}}) {
      Scene s = base_scene(std::string("z_sampling: ") + zs + "\n");
      set_uniform_table(s, 255, 128, 0, a);
      const FunctionalResult f = render_functional(s, DatapathConfig{});
      const Image g = render_golden(s);
      EXPECT_LE(max_lsb(f.image, g), 4.0) << "z_sampling " << zs << " alpha " << a;
    }
}

TEST(FunctionalExtreme, SaturatingAccumulations) {
  // Colour not weighted by alpha: C += (1 - A) c overshoots 1 and saturates at 1.0.
  Scene s = base_scene("z_sampling: 4\n");
  set_uniform_table(s, 255, 255, 255, 40);
  s.blend.opacity_weighted = false;
  s.shading.enabled = false;
  const FunctionalResult f = render_functional(s, DatapathConfig{});
  double top = 0.0;
  for (std::size_t i = 0; i < f.image.rgba.size(); i += 4) top = std::max(top, f.image.rgba[i]);
  EXPECT_EQ(top, 1.0);
  // Sum-and-count with a 12-bit sum register saturates at 4095.
  Scene t = base_scene("z_sampling: 8\n");
  set_uniform_table(t, 0, 0, 0, 4095);
  t.blend.mode = BlendMode::SumAndCount;
  DatapathConfig c;
  c.sum_bits = 12;
  const FunctionalResult r = render_functional(t, c);
  uint64_t top_sum = 0;
  for (std::size_t i = 0; i < r.codes.size(); i += 5) top_sum = std::max(top_sum, r.codes[i]);
  EXPECT_EQ(top_sum, 4095u);
}

TEST(FunctionalExtreme, ZeroGradientLightsOnlyTheEmissiveTerm) {
  Scene s = base_scene();
  auto vol = std::make_shared<Volume>(*s.volume);
  std::fill(vol->words.begin(), vol->words.end(), uint16_t{200});
  s.volume = vol;
  const FunctionalResult f = render_functional(s, DatapathConfig{});
  const Image g = render_golden(s);
  EXPECT_LE(max_lsb(f.image, g), 1.0);
  EXPECT_GT(f.stats.shaded, 0u);
}

TEST(FunctionalExtreme, MaximalGradientsAreFiniteAndWithinBudget) {
  Scene s = base_scene();
  auto vol = std::make_shared<Volume>(*s.volume);
  for (int z = 0; z < vol->dims[2]; ++z)
    for (int y = 0; y < vol->dims[1]; ++y)
      for (int x = 0; x < vol->dims[0]; ++x)
        vol->words[vol->index(x, y, z)] = ((x / 2 + y / 2 + z / 2) & 1) ? 255 : 0;
  s.volume = vol;
  const FunctionalResult f = render_functional(s, DatapathConfig{});
  for (double v : f.image.rgba) ASSERT_TRUE(std::isfinite(v));
  // Gradients flip between neighbouring voxels: shading is steep, so the budget is the
  // reflectance-map resolution (diffuse · h / 2 ≈ 6 LSB) on top of the composite one.
  EXPECT_LE(max_lsb(f.image, render_golden(s)), 10.0);
}

TEST(FunctionalExtreme, FourAndSixteenBitFields) {
  // 16-bit words; field A = top 4 bits, field B = all 16 bits.
  Scene s = base_scene();
  auto vol = std::make_shared<Volume>(*s.volume);
  vol->word_bits = 16;
  vol->value_bits = 16;
  for (auto& w : vol->words) w = static_cast<uint16_t>(w * 257);
  s.volume = vol;
  s.fields = {Field{12, 4, FieldFormat::UnsignedFraction},
              Field{0, 16, FieldFormat::UnsignedFraction}};
  // Unshaded: the sphere's plateau has exactly-zero gradients next to tiny ones, where the
  // golden normalises any non-zero gradient and a 12-bit weight may round the tiny
  // contribution away (docs/datapath.md, "Zero and tiny gradients").
  s.shading.enabled = false;
  for (int field : {0, 1}) {
    s.classification.field = field;
    const FunctionalResult f = render_functional(s, DatapathConfig{});
    EXPECT_LE(max_lsb(f.image, render_golden(s)), 4.0) << "field " << field;
  }
}

TEST(FunctionalExtreme, TableEndsAreExact) {
  // Values 0 and 255 only, unshaded MIP: each pixel shows exactly entry 0 or entry 4095.
  Scene s = base_scene();
  auto vol = std::make_shared<Volume>(*s.volume);
  for (auto& w : vol->words) w = w > 127 ? 255 : 0;
  s.volume = vol;
  set_uniform_table(s, 10, 20, 30, 0);
  s.classification.table.entries.front() = {1, 2, 3, 7};
  s.classification.table.entries.back() = {251, 252, 253, 4090};
  s.shading.enabled = false;
  s.blend.mode = BlendMode::Mip;
  const FunctionalResult f = render_functional(s, DatapathConfig{});
  bool saw_end = false;
  for (std::size_t i = 0; i < f.codes.size(); i += 5) {
    if (f.codes[i] == 251) {
      saw_end = true;
      EXPECT_EQ(f.codes[i + 1], 252u);
      EXPECT_EQ(f.codes[i + 3], 255u);  // round(4090 / 4095 · 255) = round(254.69)
    }
  }
  EXPECT_TRUE(saw_end);
}

TEST(FunctionalExtreme, EarlyRayTerminationThresholdsZeroAndOne) {
  Scene s = base_scene("early_ray_termination: {enabled: true, threshold: 0}\n");
  GoldenStats gs;
  const Image g = render_golden(s, &gs);
  const FunctionalResult f = render_functional(s, DatapathConfig{});
  EXPECT_EQ(f.stats.rays_terminated, gs.rays_terminated);  // every ray after one sample
  EXPECT_EQ(f.stats.samples_skipped_ert, gs.samples_skipped_ert);
  EXPECT_LE(max_lsb(f.image, g), 4.0);
  Scene t = base_scene("early_ray_termination: {enabled: true, threshold: 1}\n");
  set_uniform_table(t, 255, 255, 255, 4095);
  GoldenStats gt;
  const Image g1 = render_golden(t, &gt);
  const FunctionalResult f1 = render_functional(t, DatapathConfig{});
  EXPECT_EQ(f1.stats.rays_terminated, gt.rays_terminated);  // alpha 1 reaches A = 1 exactly
  EXPECT_LE(max_lsb(f1.image, g1), 1.0);
}

TEST(FunctionalExtreme, DigestIsStableAndDatapathSensitive) {
  const Scene s = base_scene();
  const FunctionalResult a = render_functional(s, DatapathConfig{});
  const FunctionalResult b = render_functional(s, DatapathConfig{});
  EXPECT_EQ(a.digest, b.digest);
  DatapathConfig c;
  c.weight_bits = 6;
  EXPECT_NE(render_functional(s, c).digest, a.digest);
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

TEST(FunctionalGradientFilter, ForwardDifferenceAgainstTheGolden) {
  Scene s = base_scene("gradient_filter: forward\n");
  ASSERT_EQ(s.gradient_filter, GradientFilter::ForwardDifference);
  s.gradient_modulation.opacity = true;  // exercises the magnitude scale of the filter
  s.gradient_modulation.full_scale = 0.05;
  const Image g = render_golden(s);
  EXPECT_LE(max_lsb(render_functional(s, DatapathConfig{}).image, g), 4.0);
  Scene c = s;
  c.gradient_filter = GradientFilter::CentralDifference;
  EXPECT_GT(max_lsb(render_golden(c), g), 4.0);  // the filter matters
  EXPECT_LE(max_lsb(render_functional(c, DatapathConfig{}).image, render_golden(c)), 4.0);
}

// The sphere at about 21 pixels per voxel (zoom 10 on 96²): its flat core covers many pixels,
// and there a sample's gradient is exactly zero in one tier and a tiny fraction of an LSB in
// the other (docs/datapath.md, "Zero and tiny gradients"; docs/functional.md, "Numerics at
// extremes"). Phong with a normalised gradient is discontinuous at g = 0, so the unmodulated
// render is outside the composite budget; the bit-true tier counts the samples concerned.
// Modulating diffuse and specular by the gradient magnitude with a ramp that reaches 1 at
// full_scale = 0.001 (value per mm: a quarter of an 8-bit code per voxel, a gradient 8-bit
// data cannot resolve; steeper gradients are shaded exactly as before) makes the shading
// continuous at g = 0: the composite budget (every channel ≤ 4 LSB, RMSE ≤ 0.35 LSB,
// docs/datapath.md) then holds, and no sample is counted (factor 0 at g = 0).
Scene magnified_sphere(bool modulated) {
  return base_scene(
      modulated ? "gradient_modulation: {diffuse: true, specular: true, full_scale: 0.001}\n" : "",
      {"camera.image=[96,96]", "camera.zoom=10"});
}

double rmse_lsb(const Image& f, const Image& g) {
  double s2 = 0.0;
  for (std::size_t i = 0; i < f.rgba.size(); ++i) {
    const double d = (f.rgba[i] - g.rgba[i]) * 255.0;
    s2 += d * d;
  }
  return std::sqrt(s2 / static_cast<double>(f.rgba.size()));
}

TEST(FunctionalExtreme, MagnifiedFlatCoreZeroGradientsAreCountedAndModulationMakesThemContinuous) {
  const Scene plain = magnified_sphere(false);
  const FunctionalResult f = render_functional(plain, DatapathConfig{});
  EXPECT_GT(f.stats.shaded_zero_gradient, 0u);
  EXPECT_LE(f.stats.shaded_zero_gradient, f.stats.shaded);
  // The discontinuity is real: outside the budget without modulation (so the check below can
  // fail, and the counter flags something that matters).
  EXPECT_GT(max_lsb(f.image, render_golden(plain)), 4.0);

  const Scene mod = magnified_sphere(true);
  const FunctionalResult fm = render_functional(mod, DatapathConfig{});
  const Image gm = render_golden(mod);
  EXPECT_EQ(fm.stats.shaded_zero_gradient, 0u);
  EXPECT_LE(max_lsb(fm.image, gm), 4.0);
  EXPECT_LE(rmse_lsb(fm.image, gm), 0.35);
}

// A volume opaque up to its faces (every voxel 200 of 255: alpha 0.71 in this table) at a
// near-tie view (azimuth 45°, elevation 35.2643896828°), where rays run along faces for many
// slices: with the default border (word 0, transparent) a sample's contribution is continuous
// across a face and the composite budget (4 LSB, RMSE 0.35) holds. (The real-data case that
// missed it before the border, carotid at a tie view by 19 LSB, is in functional_budget_test.)
// A border word that classifies opaque is drawn: the border samples (the same positions) grow
// more opaque at the silhouette, in both tiers alike.
TEST(FunctionalExtreme, BorderKeepsFacesContinuousAndAnOpaqueBorderWordIsDrawn) {
  auto scene = [](const std::string& border) {
    Scene s = parse_scene(R"(name: extreme-faces
volume:
  phantom: {kind: sphere, size: [24, 24, 24], bits: 8}
camera: {image: [96, 96], azimuth: 45, elevation: 35.2643896828, zoom: 1.2}
classification:
  table:
    size: 4096
    points: [[0, 0, 0, 0, 0], [0.3, 0.2, 0.5, 1.0, 0.2], [1.0, 1.0, 0.9, 0.4, 0.8]]
blend: {mode: front_to_back}
)" + border,
                          "<extreme test>", ".");
    auto vol = std::make_shared<Volume>(*s.volume);
    for (auto& w : vol->words) w = 200;
    s.volume = vol;
    return s;
  };
  auto alpha_sum = [](const Image& im) {
    double a = 0.0;
    for (std::size_t i = 3; i < im.rgba.size(); i += 4) a += im.rgba[i];
    return a;
  };
  const Scene v = scene("");
  const FunctionalResult fv = render_functional(v, DatapathConfig{});
  const Image gv = render_golden(v);
  EXPECT_LE(max_lsb(fv.image, gv), 4.0);
  EXPECT_LE(rmse_lsb(fv.image, gv), 0.35);
  const Scene o = scene("border: {value: 200}\n");
  const FunctionalResult fo = render_functional(o, DatapathConfig{});
  const Image go = render_golden(o);
  EXPECT_EQ(fo.stats.samples, fv.stats.samples);  // the inside test does not read the word
  EXPECT_GT(alpha_sum(fo.image), alpha_sum(fv.image) + 1.0);  // border samples more opaque
  EXPECT_GT(alpha_sum(go), alpha_sum(gv) + 1.0);
  EXPECT_LE(max_lsb(fo.image, go), 4.0);
}

// A volume one voxel thick along an in-plane axis (x_v here, the view along z): every sample
// lies within a voxel of both x faces, so each one interpolates towards the border, in every
// tier alike. (The bit-true cell weights once forced weight 0 on one-voxel axes, which is right
// without a border but drops the border's share: 172.8 LSB against the golden.)
TEST(FunctionalExtreme, OneVoxelThickVolumeInterpolatesTowardsTheBorderLikeTheGolden) {
  const auto dir = std::filesystem::temp_directory_path() / "vpsim_extreme_thin";
  std::filesystem::create_directories(dir);
  {
    std::ofstream raw(dir / "thin.raw", std::ios::binary);
    const std::string bytes(64, char(200));
    raw.write(bytes.data(), std::streamsize(bytes.size()));
  }
  const Scene s = parse_scene(R"(name: extreme-thin
volume:
  raw: {files: [thin.raw], dims: [1, 8, 8], type: uint8}
camera: {image: [32, 32], azimuth: 10, elevation: 10, zoom: 0.8}
classification:
  table: {size: 4096, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 0.8]]}
)",
                              "<extreme test>", dir);
  const FunctionalResult f = render_functional(s, DatapathConfig{});
  const Image g = render_golden(s);
  EXPECT_LE(max_lsb(f.image, g), 4.0);
  EXPECT_LE(rmse_lsb(f.image, g), 0.35);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vpsim
