// Image-level error budget: functional (bit-true) against the golden on the small datasets of
// ../shared/data, at several views and in every mode (docs/datapath.md, "Image-level budget").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "sequencer/host/view_setup.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

struct Case {
  std::string dataset;
  std::vector<std::string> overrides;
};
// ctest listings show the dataset, not the bytes of the parameter.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.dataset;
}

// Per-channel error figures of one functional image against the golden, in 8-bit LSB.
struct ChannelErrors {
  double max[4] = {0, 0, 0, 0};
  double rmse = 0.0;
  double frac_over_4 = 0.0;     // fraction of pixels with some channel off by more than 4 LSB
  double count_mismatch = 0.0;  // sum-and-count: fraction of pixels whose count differs
  double sum_rel = 0.0;         // sum-and-count: largest |Δsum| / max(1, count)
};

ChannelErrors measure(const Image& f, const Image& g, bool sum) {
  ChannelErrors e;
  const std::size_t n = static_cast<std::size_t>(f.width) * f.height;
  double s2 = 0.0;
  std::size_t over = 0, cmis = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bool o = false;
    if (sum) {
      const double ds = std::abs(f.rgba[4 * i] - g.rgba[4 * i]);
      if (f.rgba[4 * i + 1] != g.rgba[4 * i + 1]) {
        ++cmis;
        continue;
      }
      e.sum_rel = std::max(e.sum_rel, ds / std::max(1.0, g.rgba[4 * i + 1]));
      continue;
    }
    for (int k = 0; k < 4; ++k) {
      const double d = std::abs(f.rgba[4 * i + k] - g.rgba[4 * i + k]) * 255.0;
      e.max[k] = std::max(e.max[k], d);
      s2 += d * d;
      o = o || d > 4.0;
    }
    if (o) ++over;
  }
  e.rmse = std::sqrt(s2 / (4.0 * n));
  e.frac_over_4 = static_cast<double>(over) / n;
  e.count_mismatch = static_cast<double>(cmis) / n;
  return e;
}

// The documented budget of scene `s`'s blend mode, for the functional render with `cfg`.
void expect_within_budget(const Scene& s, const pipelines::DatapathConfig& cfg,
                          const std::string& what) {
  const FunctionalResult fr = render_functional(s, cfg);
  const Image g = render_golden(s);
  const BlendMode m = s.blend.mode;
  const ChannelErrors e = measure(fr.image, g, m == BlendMode::SumAndCount);
  std::printf(
      "[ figures  ] %s: max %.3f %.3f %.3f %.3f rmse %.4f over4 %.4f count_mismatch %.4f "
      "sum_rel %.3g\n",
      what.c_str(), e.max[0], e.max[1], e.max[2], e.max[3], e.rmse, e.frac_over_4, e.count_mismatch,
      e.sum_rel);
  switch (m) {
    case BlendMode::FrontToBack:
    case BlendMode::BackToFront:
      // Composite modes: every channel within 4 LSB, RMSE within 0.35 LSB.
      for (int k = 0; k < 4; ++k) EXPECT_LE(e.max[k], 4.0) << what << " channel " << k;
      EXPECT_LE(e.rmse, 0.35) << what;
      break;
    case BlendMode::Mip:
    case BlendMode::MinIp:
      // MIP / MinIP: the extremum (alpha) is a continuous function of the samples and stays
      // within 2 LSB. Unshaded, the kept colour is the table colour of that alpha: within
      // 2 LSB as well. Shaded, the colour is that of the arg-max sample, which can switch
      // between samples of (near-)equal alpha and different normals: only the share of such
      // pixels (> 4 LSB) is bounded, by 3 %.
      EXPECT_LE(e.max[3], 2.0) << what;
      if (s.shading.enabled) {
        EXPECT_LE(e.frac_over_4, 0.03) << what;
      } else {
        for (int k = 0; k < 3; ++k) EXPECT_LE(e.max[k], 2.0) << what << " channel " << k;
      }
      break;
    case BlendMode::SumAndCount:
      // Counts equal except where a sample sits on the volume boundary within the DDA drift
      // (at most 1 % of the pixels); where they agree the sum is within 1/4095 per sample:
      // 1/2 of the 12-bit alpha rounding plus at most 1/2 code of nearest-entry lookup.
      EXPECT_LE(e.count_mismatch, 0.01) << what;
      EXPECT_LE(e.sum_rel, 1.0 / 4095.0) << what;
      break;
    case BlendMode::None:
      // The clear colour in both tiers, exactly.
      for (int k = 0; k < 4; ++k) EXPECT_EQ(e.max[k], 0.0) << what << " channel " << k;
      break;
    case BlendMode::Replace:
      // One sample's colour, chosen by hard decisions at the ray's far end: budgeted only at
      // the exact views of blend_none_replace_test; no case here uses it.
      ADD_FAILURE() << what << ": replace has no budget at arbitrary views";
      break;
  }
}

std::filesystem::path scene_file(const std::string& dataset) {
  return test::source_root() / "testbench" / "regress" / dataset / "scene.yaml";
}

class FunctionalBudget : public ::testing::TestWithParam<Case> {};

TEST_P(FunctionalBudget, WithinTheDocumentedBudget) {
  const Case& c = GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir() / c.dataset);
  std::string what = c.dataset;
  for (const auto& o : c.overrides) what += " " + o;
  expect_within_budget(load_scene(scene_file(c.dataset), c.overrides), pipelines::DatapathConfig{},
                       what);
}

std::vector<Case> cases() {
  std::vector<Case> v;
  const char* datasets[] = {"neghip", "ironprot", "hydrogen", "tooth", "ct_head_headsq", "carotid"};
  const std::vector<std::vector<std::string>> modes = {
      {"blend.mode=front_to_back", "shading.enabled=true"},
      {"blend.mode=front_to_back", "shading.enabled=false", "camera.azimuth=-50",
       "camera.elevation=35"},
      {"blend.mode=back_to_front", "classification.order=classify_first",
       "classification.opacity_weighted=true"},
      {"blend.mode=mip", "shading.enabled=false"},
      {"blend.mode=minip", "shading.enabled=false", "camera.azimuth=70"},
      {"blend.mode=sum_and_count", "shading.enabled=false"},
      {"blend.mode=mip", "shading.enabled=true"}};
  for (const char* d : datasets)
    for (const auto& m : modes) v.push_back({d, m});
  return v;
}

std::string name(const ::testing::TestParamInfo<Case>& info) {
  static const char* modes[] = {"shaded", "unshaded_oblique", "btf_classify_first", "mip",
                                "minip",  "sum_and_count",    "mip_shaded"};
  return info.param.dataset + "_" + modes[info.index % 7];
}

INSTANTIATE_TEST_SUITE_P(SmallDatasets, FunctionalBudget, ::testing::ValuesIn(cases()), name);


// ---- Numerics at extremes (docs/functional.md) -------------------------------------------

class FunctionalExtremeViews : public ::testing::TestWithParam<std::string> {};

std::string fmt_double(double v) {  // round-trip precision: a tie view stays exactly a tie
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// 256 pixels per voxel: the zoom is set from the view at zoom 1 (voxels per pixel step scale
// as 1/zoom; these scenes set no zoom), each scene in its own mode and view, the datapath at
// its defaults.
TEST_P(FunctionalExtremeViews, MagnifiedTo256PixelsPerVoxelWithinTheBudget) {
  const std::string& d = GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir() / d);
  const Scene s1 = load_scene(scene_file(d), {});
  const double zoom = 256.0 * derive_view(s1).voxels_per_pixel;  // the six scenes use zoom 1
  const std::string o = "camera.zoom=" + fmt_double(zoom);
  expect_within_budget(load_scene(scene_file(d), {o}), pipelines::DatapathConfig{}, d + " " + o);
}

// The eight views where all three axes tie (azimuth ±45°/±135°, elevation ±35.264°: exactly,
// and as typed to ten digits, a near-tie), composite shaded. At defaults a few miss the budget
// (docs/functional.md lists them) through two causes, each shown there by attribution:
// (1) zero gradients on flat regions, (2) the 32² reflectance map near the cube corner the
// eye looks along. (A third, the DDA drift deciding inside/outside for samples lying on a
// volume face along whole rays, is gone with the border: a sample's contribution is now
// continuous across a face, so the default 20-bit positions are used here.) With both removed
// — diffuse and specular modulated by the gradient magnitude (continuous at g = 0, full_scale
// as in functional_extreme_test) and a 64² map — every tie view is within the composite
// budget: no further cause exists (the check fails if one does).
TEST_P(FunctionalExtremeViews, ThreeAxisTieViewsWithinTheBudgetOnceTheNamedCausesAreRemoved) {
  const std::string& d = GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir() / d);
  pipelines::DatapathConfig cfg;
  cfg.rmap_size = 64;
  const double el = std::atan(1.0 / std::sqrt(2.0)) * 180.0 / 3.14159265358979323846;
  for (const double az : {45.0, -45.0, 135.0, -135.0})
    for (const double e : {el, -el, 35.2643896828, -35.2643896828}) {  // exact and as typed
      const std::vector<std::string> o = {
          "blend.mode=front_to_back",           "shading.enabled=true",
          "gradient_modulation.diffuse=true",   "gradient_modulation.specular=true",
          "gradient_modulation.full_scale=0.001", "camera.azimuth=" + fmt_double(az),
          "camera.elevation=" + fmt_double(e)};
      expect_within_budget(load_scene(scene_file(d), o), cfg,
                           d + " az " + fmt_double(az) + " el " + fmt_double(e));
    }
}

INSTANTIATE_TEST_SUITE_P(SmallDatasets, FunctionalExtremeViews,
                         ::testing::Values("neghip", "ironprot", "hydrogen", "tooth",
                                           "ct_head_headsq", "carotid"),
                         [](const auto& info) { return std::string(info.param); });

}  // namespace
}  // namespace vpsim
