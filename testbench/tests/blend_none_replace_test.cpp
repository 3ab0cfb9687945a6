// Blend modes none and replace (VLI kVLIBlendNone, kVLIBlendReplace; docs/golden.md
// "Compositing", docs/datapath.md "Blend-mode rules") in the three tiers: the compositor's
// rule on single samples, the functional image against the golden computed in double from
// the scene, the cycle-accurate chip bit-identical to the functional model, and the scene and
// register names.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "pipelines/compositor.h"
#include "pipelines/dda.h"
#include "sequencer/host/datapath_setup.h"
#include "sim/error.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/exact_view.h"

namespace vpsim {
namespace {

using pipelines::CompositorConfig;
using pipelines::RayAccumulator;
using pipelines::Rgba;

// ---------------------------------------------------------------------------------------
// The compositor on single samples (U1.16).

TEST(BlendNone, TheAccumulatorNeverChangesAndDepthIsTheFirstNonZero) {
  CompositorConfig k;
  k.mode = BlendMode::None;
  RayAccumulator px;
  EXPECT_FALSE(pipelines::composite(px, Rgba{100, 200, 300, 0}, int64_t{1} << 38, k));
  EXPECT_FALSE(px.have_depth);  // alpha 0 records no depth
  EXPECT_FALSE(pipelines::composite(px, Rgba{65536, 65536, 65536, 40000}, int64_t{1} << 39, k));
  EXPECT_FALSE(pipelines::composite(px, Rgba{65536, 65536, 65536, 65536}, int64_t{3} << 38, k));
  for (int c = 0; c < 4; ++c) EXPECT_EQ(px.c[c], 0) << c;
  ASSERT_TRUE(px.have_depth);
  EXPECT_EQ(px.depth, pipelines::depth_code(int64_t{1} << 39, k));  // the first alpha > 0
  k.depth_mode = DepthOutput::Termination;
  pipelines::composite(px, Rgba{0, 0, 0, 0}, int64_t{3} << 38, k);
  EXPECT_EQ(px.depth, pipelines::depth_code(int64_t{3} << 38, k));  // the last processed
}

TEST(BlendReplace, TheLastSampleWinsWeightedOrNot) {
  CompositorConfig k;
  k.mode = BlendMode::Replace;
  RayAccumulator px;
  pipelines::composite(px, Rgba{65536, 32768, 0, 65536}, 0, k);
  pipelines::composite(px, Rgba{40000, 65536, 3, 32769}, 0, k);
  // Weighted: C = RHE(a·c / 2^16): 40000·32769 / 65536 = 20000.6103..., 65536·32769 / 65536,
  // 3·32769 / 65536 = 1.50001... -> 2.
  EXPECT_EQ(px.c[0], 20001);
  EXPECT_EQ(px.c[1], 32769);
  EXPECT_EQ(px.c[2], 2);
  EXPECT_EQ(px.c[3], 32769);
  // A sample of alpha 0 replaces too: weighted it leaves transparent black.
  pipelines::composite(px, Rgba{65536, 65536, 65536, 0}, 0, k);
  for (int c = 0; c < 4; ++c) EXPECT_EQ(px.c[c], 0) << c;
  k.weighted = false;
  RayAccumulator q;
  pipelines::composite(q, Rgba{1, 2, 3, 4}, 0, k);
  pipelines::composite(q, Rgba{7, 8, 9, 0}, 0, k);
  EXPECT_EQ(q.c[0], 7);
  EXPECT_EQ(q.c[1], 8);
  EXPECT_EQ(q.c[2], 9);
  EXPECT_EQ(q.c[3], 0);
}

// ---------------------------------------------------------------------------------------
// Images. The view of cut_crop_test's exact-view tests: axis-aligned, one sample per voxel,
// pixel centres on voxel centres and half-voxels, so every sample position is exact in the DDA
// registers (asserted below) and both tiers interpolate, classify and filter the same values:
// a filter or the choice of the last sample cannot differ between them. Budget: the documented
// composite budget (docs/datapath.md "Image-level budget": every channel <= 4 LSB, RMSE <= 0.35
// LSB): replace outputs one sample's colour, whose error is one sample's share of that budget.
using test::exact_view;

struct Figures {
  double max = 0.0, rmse = 0.0;
};
Figures against_golden(const Scene& s, const FunctionalResult& f) {
  const ErrorStats e = compare_images(f.image, render_golden(s), 8, false);
  return {e.max_lsb, e.rmse};
}

TEST(BlendReplace, AgainstTheGoldenWithinTheCompositeBudget) {
  ASSERT_TRUE(test::exact_registers(default_scene(exact_view({}))));
  const std::vector<std::vector<std::string>> cases = {
      {"blend.mode=replace", "filters.sample_alpha=[0.3, 1.0]", "shading.enabled=false"},
      {"blend.mode=replace", "filters.sample_alpha=[0.2, 0.7]"},
      {"blend.mode=replace", "blend.opacity_weighted=false", "filters.sample_alpha=[0.25, 1]",
       "shading.enabled=false"},
      {"blend.mode=replace", "shading.enabled=false"}};
  const FunctionalResult mip =
      render_functional(default_scene(exact_view({"blend.mode=mip", "shading.enabled=false"})), {});
  for (const auto& c : cases) {
    std::vector<std::string> o = exact_view(c);
    const Scene s = default_scene(o);
    const FunctionalResult f = render_functional(s, {});
    const Figures e = against_golden(s, f);
    std::printf("[ figures  ] %s %s: max %.3f LSB, rmse %.4f LSB\n", c[0].c_str(),
                c.size() > 1 ? c[1].c_str() : "", e.max, e.rmse);
    EXPECT_LE(e.max, 4.0) << c[1];
    EXPECT_LE(e.rmse, 0.35) << c[1];
    EXPECT_NE(f.digest, mip.digest);
  }
}

// None: the colour is the clear colour (0) exactly, in both tiers; the depth is the
// first-non-zero depth of the same samples, which MIP (no opacity correction either, the same
// filters, the same depth rule) also records: the functional depth codes of the two modes are
// equal, and so are the golden's depths.
TEST(BlendNone, ImageIsClearAndDepthIsMipsInBothTiers) {
  for (const char* filt : {"filters.sample_alpha=[0, 1]", "filters.sample_alpha=[0.3, 1]"}) {
    const Scene s = default_scene(exact_view({"blend.mode=none", filt}));
    const Scene m = default_scene(exact_view({"blend.mode=mip", filt}));
    const FunctionalResult fn = render_functional(s, {}), fm = render_functional(m, {});
    const Image gn = render_golden(s), gm = render_golden(m);
    std::size_t with_depth = 0;
    for (std::size_t p = 0; p < fn.codes.size() / 5; ++p) {
      for (int c = 0; c < 4; ++c) ASSERT_EQ(fn.codes[5 * p + c], 0u) << p;
      ASSERT_EQ(fn.codes[5 * p + 4], fm.codes[5 * p + 4]) << p;
      for (int c = 0; c < 4; ++c) ASSERT_EQ(gn.rgba[4 * p + c], 0.0) << p;
      ASSERT_EQ(gn.depth[p], gm.depth[p]) << p;
      with_depth += fn.codes[5 * p + 4] != fn.codes[4];  // pixel 0 is background here
    }
    EXPECT_GT(with_depth, fn.codes.size() / 5 / 20) << filt;  // depth is produced
  }
}

// The cycle-accurate chip over the architectural configurations: bit-identical to the
// functional model (identity_check), at an oblique view with shading and a filter.
TEST(CycleIdentity, NoneAndReplaceOverArchitecturalConfigurations) {
  for (const char* mode : {"blend.mode=none", "blend.mode=replace"})
    EXPECT_GT(cycle_check::check_scene(default_scene(
                  {"volume.phantom.size=[36,32,40]", "camera.image=[48,48]", "camera.azimuth=30",
                   "camera.elevation=20", "early_ray_termination.enabled=false", mode,
                   "filters.sample_alpha=[0.25, 1]"})),
              0);
}

// Names: the scene keys parse and print back, early termination is refused with them (named),
// and the BLEND_MODE register takes 5 and 6.
TEST(BlendNoneReplace, SceneKeysAndRefusals) {
  const std::string small = "volume.phantom.size=[8,8,8]";
  EXPECT_EQ(default_scene({small, "blend.mode=none"}).blend.mode, BlendMode::None);
  EXPECT_EQ(default_scene({small, "blend.mode=replace"}).blend.mode, BlendMode::Replace);
  EXPECT_EQ(to_string(BlendMode::None), "none");
  EXPECT_EQ(to_string(BlendMode::Replace), "replace");
  try {
    default_scene({small, "blend.mode=replace", "early_ray_termination.enabled=true"});
    ADD_FAILURE() << "early termination with replace was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "ErtNeedsFrontToBack") << e.what();
  }
}

}  // namespace
}  // namespace vpsim
