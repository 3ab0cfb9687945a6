// Near-bound skipping (docs/cycle-model.md "Near-bound skipping"): the Sequencer leaves out
// the leading slices of a section whose every inside sample fails the depth tests against the
// section's depth bounds, and the rows of its later slices that do. The range rule
// (pipelines::depth_range_fails) against every sample and entry of small ranges under every test,
// combine and direction; on neghip with a near bound at a quarter and at half depth, fewer cycles
// and voxel bursts than the chip without the skipping (ChipFaults::depth_near_off), the image
// identical to it and to the functional tier's, the near counters equal to what the frame did not
// read; a per-pixel D0 (the first-hit depth of a functional render, the back layer of
// phantom_colour_layers) too. Rows: fewer cycles than the leading slices alone
// (ChipFaults::depth_near_rows_off), the same image and counts. Faults injected to show the tests
// fail: ChipFaults::depth_near_one_more (one slice more left out: the failed-sample count differs
// from the functional tier's on neghip, the image on the per-pixel case),
// ChipFaults::depth_near_row_one_more (one row more: likewise); the range rule's `greater` taken as
// passing only from max code > hi (RangeRuleIsSufficient fails).
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pipelines/depth_test.h"
#include "sequencer/chip.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

// Every (sample, b0, b1) of the ranges, over codes 0..5 and every range in them, under every
// pair of tests, combine and direction: a range the rule skips holds only samples whose
// verdict is Fail (never Pass, never Stop). And the rule skips something for a near bound.
TEST(DepthNear, RangeRuleIsSufficient) {
  const DepthTest tests[] = {DepthTest::Never,    DepthTest::Less,    DepthTest::LessEqual,
                             DepthTest::Equal,    DepthTest::Greater, DepthTest::GreaterEqual,
                             DepthTest::NotEqual, DepthTest::Always};
  const DepthCombine combines[] = {DepthCombine::All, DepthCombine::And, DepthCombine::Or,
                                   DepthCombine::Xor};
  constexpr uint32_t kN = 5;
  std::uint64_t skipped = 0;
  for (const DepthTest t0 : tests)
    for (const DepthTest t1 : tests)
      for (const DepthCombine c : combines)
        for (const bool grows : {true, false}) {
          pipelines::DepthTestConfig k;
          k.test[0] = t0;
          k.test[1] = t1;
          k.combine = c;
          k.depth_grows = grows;
          for (uint32_t lo = 0; lo <= kN; ++lo)
            for (uint32_t hi = lo; hi <= kN; hi += 2)
              for (uint32_t a = 0; a <= kN; a += 2)
                for (uint32_t b = a; b <= kN; b += 3)
                  for (uint32_t e = 0; e <= kN; e += 2) {
                    const uint32_t blo[2] = {a, e}, bhi[2] = {b, std::min(kN, e + 1)};
                    if (!pipelines::depth_range_fails(k, lo, hi, blo, bhi)) continue;
                    ++skipped;
                    for (uint32_t s = lo; s <= hi; ++s)
                      for (uint32_t b0 = blo[0]; b0 <= bhi[0]; ++b0)
                        for (uint32_t b1 = blo[1]; b1 <= bhi[1]; ++b1)
                          ASSERT_EQ(pipelines::depth_verdict(k, s, b0, b1),
                                    pipelines::DepthVerdict::Fail)
                              << int(t0) << " " << int(t1) << " " << int(c) << " " << grows << " s "
                              << s << " b " << b0 << " " << b1;
                  }
        }
  EXPECT_GT(skipped, 0u);
  // A near bound: D0 greater, samples in front of every entry.
  pipelines::DepthTestConfig near;
  near.test[0] = DepthTest::Greater;
  const uint32_t blo[2] = {10, 0}, bhi[2] = {20, 0};
  EXPECT_TRUE(pipelines::depth_range_fails(near, 0, 10, blo, bhi));
  EXPECT_FALSE(pipelines::depth_range_fails(near, 0, 11, blo, bhi));
  // Behind a far bound the stop rule decides: not skipped.
  pipelines::DepthTestConfig far;
  far.test[1] = DepthTest::Less;
  EXPECT_FALSE(pipelines::depth_range_fails(far, 30, 40, blo, bhi));
}

// `cfg` with one test-only fault switched on.
sequencer::ChipConfig with_fault(sequencer::ChipConfig cfg, bool sequencer::ChipFaults::*fault) {
  cfg.faults.*fault = true;
  return cfg;
}

struct ChipRun {
  sequencer::FrameReport r;
  std::vector<uint64_t> codes;
  std::uint64_t bursts = 0, zslices = 0, zvoxels = 0, zbusy = 0;
};

ChipRun run_chip(const Scene& s, const sequencer::ChipConfig& cfg,
                 std::unique_ptr<sequencer::Chip>* keep = nullptr) {
  auto c = std::make_unique<sequencer::Chip>(s, cfg, pipelines::DatapathConfig{});
  ChipRun out;
  out.r = c->run();
  out.codes = c->image().codes;
  auto v = [&](const char* k) { return c->stats().value(c->frame_stats(), k); };
  out.bursts = v("chip.voxel_stepper.bursts");
  out.zslices = v("chip.zinterp.slices");
  out.zvoxels = v("chip.zinterp.voxels");
  out.zbusy = v("chip.zinterp.busy");
  if (keep) *keep = std::move(c);
  return out;
}

// neghip (128², four 64×64 sections, no ERT) with D0 greater at a quarter and at half depth:
// the chip leaves out the slices in front of each section's bound. Against the same chip
// without the skipping: fewer cycles and bursts, the same image, processed and failed counts;
// the bursts, z-interpolated slices, voxels and busy cycles it does not spend are the near
// counters (no section ends early: nothing else differs). Identical to the functional tier
// over every identity configuration at half depth. Rows of the later slices left out too:
// fewer cycles than the leading slices alone, the same image and counts. One slice or one row
// more left out (depth_near_one_more, depth_near_row_one_more) counts passing samples as failed.
TEST(DepthChip, ANearBoundSkipsTheSlicesInFrontOfIt) {
  VPSIM_REQUIRE_DATA(test::data_dir() / "neghip" / "neghip.slc");
  const auto path = test::source_root() / "testbench" / "regress" / "neghip" / "scene.yaml";
  const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {});
  const sequencer::ChipConfig off = with_fault(cfg, &sequencer::ChipFaults::depth_near_off);
  const sequencer::ChipConfig more = with_fault(cfg, &sequencer::ChipFaults::depth_near_one_more);
  const sequencer::ChipConfig slices_only =
      with_fault(cfg, &sequencer::ChipFaults::depth_near_rows_off);
  const sequencer::ChipConfig row_more =
      with_fault(cfg, &sequencer::ChipFaults::depth_near_row_one_more);
  for (const char* clear : {"4194304", "8388608"}) {
    SCOPED_TRACE(clear);
    const Scene s = load_scene(
        path, {"depth_buffers.d0.test=greater", std::string("depth_buffers.d0.clear=") + clear});
    ASSERT_FALSE(s.ert.enabled);
    std::unique_ptr<sequencer::Chip> chip;
    const ChipRun on = run_chip(s, cfg, &chip);
    const ChipRun without = run_chip(s, off);
    const ChipRun slices = run_chip(s, slices_only);
    auto v = [&](const char* k) { return chip->stats().value(chip->frame_stats(), k); };
    auto fv = [&](const char* k) {
      return static_cast<uint64_t>(chip->stats().formula_value(chip->frame_stats(), k));
    };
    EXPECT_LT(on.r.cycles, without.r.cycles);
    EXPECT_LT(on.bursts, without.bursts);
    EXPECT_EQ(on.codes, without.codes);
    // Rows of the kept slices: fewer cycles than the leading slices alone, the same slices
    // left out, the same image and counts.
    EXPECT_GT(on.r.near_rows, 0u);
    EXPECT_EQ(slices.r.near_rows, 0u);
    EXPECT_EQ(on.r.near_slices, slices.r.near_slices);
    EXPECT_LT(on.r.cycles, slices.r.cycles);
    EXPECT_LE(on.bursts, slices.bursts);
    EXPECT_EQ(on.codes, slices.codes);
    EXPECT_EQ(on.r.samples, slices.r.samples);
    EXPECT_EQ(on.r.samples_failed_depth, slices.r.samples_failed_depth);
    EXPECT_GT(on.r.near_samples, slices.r.near_samples);
    EXPECT_EQ(on.r.samples, without.r.samples);
    EXPECT_EQ(on.r.samples_failed_depth, without.r.samples_failed_depth);
    EXPECT_EQ(on.r.rays_stopped_depth, 0u);
    EXPECT_EQ(on.r.samples + on.r.skipped_ert + on.r.skipped_depth + on.r.skipped_leap,
              on.r.positions);
    EXPECT_EQ(without.r.near_samples, 0u);
    EXPECT_FALSE(
        sequencer::Chip(s, off, pipelines::DatapathConfig{}).stats().has("chip.depth.near_slices"));
    // What the frame did not read or make.
    EXPECT_GT(v("chip.depth.near_slices"), 0u);
    EXPECT_EQ(v("chip.depth.near_slices"), fv("chip.depth.near_planned_slices"));
    EXPECT_EQ(v("chip.depth.near_slices"), without.zslices - on.zslices);
    EXPECT_EQ(fv("chip.depth.near_bursts_skipped"), without.bursts - on.bursts);
    EXPECT_EQ(fv("chip.depth.near_bytes_saved"),
              fv("chip.depth.near_bursts_skipped") * cfg.memory.geometry().burst_bytes());
    EXPECT_EQ(fv("chip.depth.near_zinterp_voxels_saved"), without.zvoxels - on.zvoxels);
    EXPECT_EQ(fv("chip.depth.near_zinterp_cycles_saved"), without.zbusy - on.zbusy);
    // Every left-out position is a failed sample of a live ray (no colour_in layer, no ERT)
    // and the samples the chip examined and failed are the rest.
    EXPECT_GT(on.r.near_samples, 0u);
    EXPECT_EQ(v("chip.depth.near_rows"), fv("chip.depth.near_planned_rows"));
    EXPECT_EQ(on.r.near_samples, fv("chip.depth.near_planned_positions") +
                                     fv("chip.depth.near_planned_row_positions"));
    EXPECT_LE(on.r.near_samples, on.r.samples_failed_depth);
    EXPECT_EQ(fv("chip.sram.depth_bounds.bits"), 4u * 2u * 24u);
    const FunctionalResult f = render_functional(s, {});
    EXPECT_EQ(on.codes, f.codes);
    EXPECT_EQ(on.r.samples, f.stats.samples);
    EXPECT_EQ(on.r.samples_failed_depth, f.stats.samples_failed_depth);
    // The fault: one slice (with inside samples) more left out in front. That slice holds a
    // sample that passes (the rule stopped there), counted as failed: the identity check's
    // failed-sample comparison catches it even where the passing samples have alpha 0 (the
    // image is then unchanged; the per-pixel case below shows an image caught).
    const ChipRun bad = run_chip(s, more);
    EXPECT_GT(bad.r.samples_failed_depth, f.stats.samples_failed_depth);
    // One row more left out after each slice's first near row: a row the rule keeps holds a
    // sample that may pass, counted as failed.
    const ChipRun bad_row = run_chip(s, row_more);
    EXPECT_GT(bad_row.r.samples_failed_depth, f.stats.samples_failed_depth);
    if (std::string(clear) == "8388608") {
      EXPECT_GT(cycle_check::check_scene(s), 0);
    }
  }
}

// A per-pixel D0: the first-hit depth (the EXR's Z channel) of the functional render behind
// phantom_colour_layers' back layer, D0 greater, in 8×8 sections, with the case's colour
// layers: each section's bound is its own least entry. Identical to the functional tier
// and to the chip without the skipping, slices and rows left out (fewer cycles than the slices
// alone), the faults caught.
TEST(DepthChip, APerPixelNearBoundIsExact) {
  const auto path = test::source_root() / "testbench" / "regress_bittrue" /
                    "phantom_colour_layers" / "scene.yaml";
  const Scene s =
      load_scene(path, {"depth_buffers.d0.test=greater", "depth_buffers.d0.file=layer_back.exr"});
  const sequencer::ChipConfig cfg =
      sequencer::ChipConfig::load("", {"section.width=8", "section.height=8"});
  const sequencer::ChipConfig off = with_fault(cfg, &sequencer::ChipFaults::depth_near_off);
  const sequencer::ChipConfig more = with_fault(cfg, &sequencer::ChipFaults::depth_near_one_more);
  const sequencer::ChipConfig slices_only =
      with_fault(cfg, &sequencer::ChipFaults::depth_near_rows_off);
  const FunctionalResult f = render_functional(s, {});
  const ChipRun on = run_chip(s, cfg), without = run_chip(s, off), bad = run_chip(s, more);
  const ChipRun slices = run_chip(s, slices_only);
  EXPECT_GT(on.r.near_slices, 0u);
  // Rows of kept slices are left out too; in 8×8 sections they save no frame cycle here
  // (measured: 6609 cycles with and without them), hence <=.
  EXPECT_GT(on.r.near_rows, 0u);
  EXPECT_LE(on.r.cycles, slices.r.cycles);
  EXPECT_EQ(on.codes, slices.codes);
  EXPECT_EQ(on.r.samples + on.r.skipped_ert + on.r.skipped_depth + on.r.skipped_leap,
            on.r.positions);
  EXPECT_LE(on.r.near_samples, on.r.samples_failed_depth);
  EXPECT_EQ(on.codes, f.codes);
  EXPECT_EQ(on.codes, without.codes);
  EXPECT_LT(on.bursts, without.bursts);
  EXPECT_EQ(on.r.samples, f.stats.samples);
  EXPECT_EQ(on.r.samples_failed_depth, f.stats.samples_failed_depth);
  EXPECT_EQ(on.r.skipped_ert + on.r.skipped_depth,
            f.stats.samples_skipped_ert + f.stats.samples_skipped_depth);
  EXPECT_NE(bad.codes, f.codes);
}

// The rule is not D0's alone: a near bound on D1 with a far bound on D0 (and), a near bound
// under or with the other buffer never, xor with D1 greater than the far plane (never passing),
// on a 32³ oblique phantom in 8×8 sections. Each identical to the functional tier (image,
// processed, failed, stopped, skipped) and to the chip without the skipping, with slices and
// rows left out (fewer cycles than the slices alone); one row more left out caught.
TEST(DepthChip, NearBoundsOnEitherBufferAndEveryCombineAreExact) {
  const std::vector<std::string> view = test::oblique_phantom_view();
  const std::vector<std::vector<std::string>> cases = {
      {"depth_buffers.d1.test=greater_equal", "depth_buffers.d1.clear=7549747",
       "depth_buffers.d0.test=less", "depth_buffers.d0.clear=10066329"},
      {"depth_buffers.d0.test=greater", "depth_buffers.d0.clear=7549747",
       "depth_buffers.d1.test=never", "depth_buffers.combine=or"},
      {"depth_buffers.d0.test=greater", "depth_buffers.d0.clear=7549747",
       "depth_buffers.d1.test=greater", "depth_buffers.d1.clear=16777215",
       "depth_buffers.combine=xor"}};
  const sequencer::ChipConfig cfg =
      sequencer::ChipConfig::load("", {"section.width=8", "section.height=8"});
  const sequencer::ChipConfig off = with_fault(cfg, &sequencer::ChipFaults::depth_near_off);
  const sequencer::ChipConfig slices_only =
      with_fault(cfg, &sequencer::ChipFaults::depth_near_rows_off);
  const sequencer::ChipConfig row_more =
      with_fault(cfg, &sequencer::ChipFaults::depth_near_row_one_more);
  for (const auto& c : cases) {
    std::vector<std::string> o = view;
    o.insert(o.end(), c.begin(), c.end());
    SCOPED_TRACE(c[0] + " " + c[2]);
    const Scene s = default_scene(o);
    const FunctionalResult f = render_functional(s, {});
    const ChipRun on = run_chip(s, cfg), without = run_chip(s, off);
    const ChipRun slices = run_chip(s, slices_only), bad_row = run_chip(s, row_more);
    EXPECT_GT(on.r.near_slices, 0u);
    EXPECT_LT(on.bursts, without.bursts);
    EXPECT_EQ(on.codes, f.codes);
    EXPECT_EQ(on.codes, without.codes);
    // Rows of the kept slices: fewer cycles than the leading slices alone, the same image;
    // one row more left out (depth_near_row_one_more) counts passing samples as failed.
    EXPECT_GT(on.r.near_rows, 0u);
    EXPECT_LT(on.r.cycles, slices.r.cycles);
    EXPECT_EQ(on.codes, slices.codes);
    EXPECT_GT(bad_row.r.samples_failed_depth, f.stats.samples_failed_depth);
    EXPECT_EQ(on.r.samples, f.stats.samples);
    EXPECT_EQ(on.r.samples_failed_depth, f.stats.samples_failed_depth);
    EXPECT_EQ(on.r.rays_stopped_depth, f.stats.rays_stopped_depth);
    EXPECT_EQ(on.r.skipped_ert + on.r.skipped_depth,
              f.stats.samples_skipped_ert + f.stats.samples_skipped_depth);
    EXPECT_EQ(on.r.samples + on.r.skipped_ert + on.r.skipped_depth + on.r.skipped_leap,
              on.r.positions);
  }
}

}  // namespace
}  // namespace vpsim
