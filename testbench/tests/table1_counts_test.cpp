// Table 1 of the paper (interpolation multiplies per component per sample), as counted by
// the instrumented renderers: the chip's z-interpolator and sample-stepper lerp counters,
// the golden ray caster's counting switch, the shear-warp variant. Each count is checked
// against what the renderer's structure gives by construction, derived independently of the
// counter: docs/exploration.md, "Table 1".
#include <gtest/gtest.h>

#include <memory>

#include "sequencer/chip.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

using sequencer::Chip;
using sequencer::ChipConfig;

// A small copy of the default scene (classify-first, shaded, oblique, z sampling 2).
Scene small(std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {"volume.phantom.size=[40,40,40]", "camera.image=[48,48]"};
  o.insert(o.end(), extra.begin(), extra.end());
  return default_scene(o);
}

struct ChipCounts {
  std::uint64_t samples = 0, z_lerps = 0, xy_lerps = 0, zvoxels = 0, slices_skipped = 0;
  std::uint64_t odd_slice_voxels = 0, all_slice_voxels = 0;  // from the plan
  double per_sample = 0.0;
};

ChipCounts run_chip(const Scene& s, bool skip_inert = true) {
  ChipConfig cfg;
  cfg.skip_inert = skip_inert;
  Chip chip(s, cfg, pipelines::DatapathConfig{});
  chip.run();
  const auto& st = chip.stats();
  auto v = [&](const char* n) { return st.value(chip.frame_stats(), n); };
  ChipCounts c;
  c.samples = v("chip.samples.processed");
  c.z_lerps = v("chip.zinterp.lerps");
  c.xy_lerps = v("chip.sample_stepper.lerps");
  c.zvoxels = v("chip.zinterp.voxels");
  c.slices_skipped = v("chip.ert.slices_skipped");
  c.per_sample = st.formula_value(chip.frame_stats(), "chip.interp_multiplies_per_sample");
  for (const auto& sec : chip.plan().sections)
    for (const auto& w : sec.slices) {
      c.all_slice_voxels += w.voxels;
      if (w.zs % 2 == 1) c.odd_slice_voxels += w.voxels;
    }
  return c;
}

// Record channels (docs/datapath.md, "Storage formats"): the field value, RGBA (classify
// first) or four field values, then three gradient channels when the scene needs gradients.
struct Case {
  const char* name;
  std::vector<std::string> p;
  std::uint64_t channels;
};
const Case kCases[] = {
    {"classify-first shaded", {}, 7},
    {"interpolate-first shaded", {"classification.order=interpolate_first"}, 4},
    {"interpolate-first unshaded",
     {"classification.order=interpolate_first", "shading.enabled=false"},
     1},
};

// x-y: the sample stepper's bilinear interpolation makes 2 lerps in x and 1 in y for every
// channel of the record of every processed sample; inert samples (whose colour channels the
// model does not interpolate) are counted as the hardware makes them, so skip = compute.
TEST(Table1, ChipXyLerpsAreThreePerChannelPerSample) {
  for (const Case& k : kCases) {
    for (bool skip : {true, false}) {
      const ChipCounts c = run_chip(small(k.p), skip);
      ASSERT_GT(c.samples, 0u) << k.name;
      EXPECT_EQ(c.xy_lerps, 3 * k.channels * c.samples) << k.name << (skip ? " skip" : " compute");
    }
  }
}

// z at z sampling 2: z_v = z_s / 2 (origin 0, dz_v/dz_s = 1/2 exactly in the DDA register),
// so even slices lie on voxel slices (records as they are, no lerp) and odd slices are halfway
// between two (one lerp per channel of every footprint cell). No early termination here (the
// default scene has none; slices_skipped = 0 is checked), so every planned slice is made.
TEST(Table1, ChipZLerpsAreTheFootprintsOfSlicesBetweenVoxelSlices) {
  for (const Case& k : kCases) {
    const ChipCounts c = run_chip(small(k.p));
    ASSERT_EQ(c.slices_skipped, 0u) << k.name;
    ASSERT_GT(c.odd_slice_voxels, 0u) << k.name;
    EXPECT_EQ(c.zvoxels, c.all_slice_voxels) << k.name;
    EXPECT_EQ(c.z_lerps, k.channels * c.odd_slice_voxels) << k.name;
    // The formula: (z + x-y lerps) / channels / samples.
    const double expect =
        double(k.channels * c.odd_slice_voxels + 3 * k.channels * c.samples) /
        double(k.channels * c.samples);
    EXPECT_NEAR(c.per_sample, expect, 1e-12 * expect) << k.name;  // one division apart
  }
}

// z sampling 1: every z_v = z_s is a voxel slice, so the z-interpolator makes no lerp and the
// figure is exactly the bilinear 3; z sampling 1.5: z_v = 2 z_s / 3 is between voxel slices
// except at z_s = 0 (and near multiples of 3, where the rounded DDA may land on one), so the
// z lerps are strictly between none and one per channel of every cell.
TEST(Table1, ChipZLerpsFollowTheZSampling) {
  const ChipCounts one = run_chip(small({"z_sampling=1"}));
  EXPECT_EQ(one.z_lerps, 0u);
  EXPECT_EQ(one.per_sample, 3.0);  // 3 c s / (c s), exact in double
  const ChipCounts c = run_chip(small({"z_sampling=1.5"}));
  EXPECT_GT(c.z_lerps, 0u);
  EXPECT_LT(c.z_lerps, 7 * c.zvoxels);
}

// Full image order: the ray caster's trilinear interpolation makes 4 lerps in x, 2 in y and 1
// in z for each of its kChannels = 8 record channels at every processed sample, and counting
// does not change the image.
TEST(Table1, RaycastCountsSevenLerpsPerChannelPerSample) {
  for (const auto& p : std::vector<std::vector<std::string>>{
           {}, {"classification.order=interpolate_first", "shading.enabled=false"},
           {"early_ray_termination.enabled=true", "early_ray_termination.threshold=0.5"}}) {
    const Scene s = small(p);
    GoldenStats off, on, on2;
    const Image a = render_raycast(s, &off);
    const Image b = render_raycast_counting_lerps(s, &on, 1);
    const Image b2 = render_raycast_counting_lerps(s, &on2, 2);  // two bands: the counts add up
    EXPECT_EQ(off.lerps, 0u);
    ASSERT_GT(on.samples, 0u);
    EXPECT_EQ(on.lerp_channels, 8);
    EXPECT_EQ(on.lerps, 7u * 8u * on.samples);
    EXPECT_EQ(on2.lerps, on.lerps);
    EXPECT_EQ(on.samples, off.samples);
    EXPECT_EQ(a.rgba, b.rgba);
    EXPECT_EQ(a.depth, b.depth);
  }
}

// Shear-warp: 2 lerps in x and 1 in y per channel per sample, none in z; on an axis-aligned
// view the rays are not sheared and the base plane's rays meet every voxel of every slice
// once: samples = the volume's voxels.
TEST(Table1, ShearWarpCountsThreeLerpsPerChannelPerSample) {
  for (const auto& p : std::vector<std::vector<std::string>>{
           {"z_sampling=1"},
           {"z_sampling=1", "classification.order=interpolate_first", "shading.enabled=false"}}) {
    ShearWarpStats st;
    render_shear_warp(small(p), &st);
    ASSERT_GT(st.golden.samples, 0u);
    EXPECT_EQ(st.golden.lerp_channels, 8);
    EXPECT_EQ(st.golden.lerps, 3u * 8u * st.golden.samples);
    EXPECT_EQ(st.warp_lerps, 3u * 4u * 48u * 48u);
  }
  ShearWarpStats axis;
  render_shear_warp(small({"z_sampling=1", "camera.azimuth=0", "camera.elevation=0"}), &axis);
  EXPECT_EQ(axis.golden.samples, 40u * 40u * 40u);
  EXPECT_EQ(axis.golden.lerps, 3u * 8u * 40u * 40u * 40u);
}

TEST(Table1, ShearWarpRefusesAZSamplingOtherThanOne) {
  test::expect_error("BadSamplingFactor", {"shear-warp", "z sampling factor 2", "must be 1"},
                     [] { render_shear_warp(small()); });
}

}  // namespace
}  // namespace vpsim
