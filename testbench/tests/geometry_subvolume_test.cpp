// Embedded polygons with an active sub-volume (testbench/geometry/scenes/phantom_quads_subvolume):
// the multi-pass sequence (docs/geometry.md) in the functional tier has the recorded pass
// digests, the chip's passes equal them, and the final image is within the multi-pass budget
// of the golden's.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "sequencer/chip_config.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/geometry/geometry.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

// The functional tier's pass digests (vpsim render SCENE --mode functional, the "pass k" lines),
// checked against the golden within the budget below when recorded.
const char* const kPassDigests[] = {"130ea4f8ae8157e0", "ecdd84eb301f33c4", "91506f0ed647512d"};

TEST(GeometrySubVolume, PassesHaveTheirDigestsChipEqualsFunctionalGoldenWithinBudget) {
  const Scene s = load_scene(test::source_root() / "testbench" / "geometry" / "scenes" /
                             "phantom_quads_subvolume" / "scene.yaml");
  ASSERT_TRUE(s.active.enabled);
  const geometry::Layers layers = geometry::scene_layers(s);
  const auto f = geometry::render_passes(s, layers, [](const Scene& p, int) {
    const FunctionalResult r = render_functional(p, {});
    return geometry::PassRender{r.image, r.stats.samples, {}, digest_hex(r.digest)};
  });
  const auto c = geometry::render_passes(s, layers, [](const Scene& p, int) {
    CycleOptions o;
    o.quiet = true;
    o.progress = false;
    const CycleRun r = run_cycle(p, sequencer::ChipConfig::load(""), o, {});
    return geometry::PassRender{r.result.image, r.report.samples, r.report.cycles,
                                digest_hex(r.result.digest)};
  });
  const auto g = geometry::render_passes(s, layers, [](const Scene& p, int) {
    GoldenStats st;
    Image img = render_golden(p, &st);
    return geometry::PassRender{std::move(img), st.samples, {}, {}};
  });
  ASSERT_EQ(f.passes.size(), std::size(kPassDigests));
  ASSERT_EQ(c.passes.size(), f.passes.size());
  for (std::size_t k = 0; k < f.passes.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(f.passes[k].digest, kPassDigests[k]);
    EXPECT_EQ(c.passes[k].digest, f.passes[k].digest);
    EXPECT_EQ(c.passes[k].samples, f.passes[k].samples);
    // The quads lie half a voxel off the slices: no sample is within a code of a layer, so
    // both tiers keep the same samples.
    EXPECT_EQ(g.passes[k].samples, f.passes[k].samples);
  }
  // Budget: each pass adds at most the composite budget of docs/datapath.md (4 LSB per
  // channel, RMSE 0.35 LSB) to the error of the image it starts from, which reaches its
  // result with weight <= 1 (the ray's transmittance), so three passes stay within 12 LSB and
  // RMSE 1.05 LSB (RMS errors add at most linearly).
  const double n = double(f.passes.size());
  const ErrorStats e = compare_images(f.image, g.image, 8, false);
  EXPECT_LE(e.max_lsb, 4.0 * n);
  EXPECT_LE(e.rmse, 0.35 * n);
  std::printf("phantom_quads_subvolume: functional vs golden max %.3f LSB, RMSE %.4f LSB\n",
              e.max_lsb, e.rmse);
  // The chip's box base one voxel off along x changes a pass's digest (the check can fail).
  sequencer::ChipConfig bad = sequencer::ChipConfig::load("");
  bad.faults.subvolume_base_x = true;
  CycleOptions o;
  o.quiet = true;
  o.progress = false;
  const Scene p0 = geometry::pass_scene(s, layers, 0, nullptr);
  EXPECT_NE(digest_hex(run_cycle(p0, bad, o, {}).result.digest), kPassDigests[0]);
}

}  // namespace
}  // namespace vpsim
