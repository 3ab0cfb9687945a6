// Content-based space leaping (space_leaping.block, docs/cycle-model.md "Space leaping"): the
// block size is validated; with leaping on, the chip's image, depth and sample counters equal
// the functional model's and the chip's with leaping off, on every bit-true regression case
// at several block sizes (cycle_identity_test and the heavy tests also run every identity
// scene with space_leaping.block=8 among their configurations); on a scene with empty space
// it saves frame cycles and voxel bursts, and none with the bitmap forced all-ones; a block
// marked empty that is not is caught by the image identity.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sequencer/chip.h"
#include "sequencer/space_leaping.h"
#include "sim/error.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/bittrue_cases.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;
using sequencer::Chip;
using sequencer::ChipConfig;

CycleOptions quiet() {
  CycleOptions q;
  q.quiet = true;
  q.progress = false;
  return q;
}

TEST(CycleLeap, BlockSizeIsOffOrAPowerOfTwoFrom2To64) {
  EXPECT_EQ(ChipConfig::load("").space_leaping_block, 0);  // the VP1000: off
  EXPECT_EQ(ChipConfig::load("", {"space_leaping.block=off"}).space_leaping_block, 0);
  for (int b : {2, 4, 8, 16, 32, 64})
    EXPECT_EQ(
        ChipConfig::load("", {"space_leaping.block=" + std::to_string(b)}).space_leaping_block, b);
  for (const char* bad : {"0", "1", "3", "12", "128", "-8", "eight", "8.0", ""}) {
    SCOPED_TRACE(bad);
    try {
      ChipConfig::load("", {std::string("space_leaping.block=") + bad});
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), "BadParam");
      const std::string m = e.what();
      EXPECT_NE(m.find("space_leaping.block"), std::string::npos) << m;
      EXPECT_NE(m.find("[2, 64]"), std::string::npos) << m;
    }
  }
}

// Leaping on (blocks of 4, 8, 32 cells) against the functional model and the chip with
// leaping off: digest (every colour and depth code), processed and terminated samples.
class CycleLeapBitTrue : public ::testing::TestWithParam<std::string> {};

TEST_P(CycleLeapBitTrue, LeapingOnEqualsLeapingOffAndFunctional) {
  const fs::path dir = test::bittrue_dir() / GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir());
  const pipelines::DatapathConfig dp = test::bittrue_datapath(dir);
  const Scene s = load_scene(dir / "scene.yaml");
  const FunctionalResult f = render_functional(s, dp);
  const CycleRun off = run_cycle(s, ChipConfig::load(""), quiet(), dp);
  EXPECT_EQ(digest_hex(off.result.digest), digest_hex(f.digest));
  const sequencer::DatapathSetup setup = sequencer::chip_setup(s, dp);
  const std::vector<std::int64_t> colour_in = sequencer::depth_inputs(s, setup).colour_in;
  if (!sequencer::leap_depth_conflict(setup, colour_in).empty()) {
    // A depth-unit programming a left-out sample could change: refused, naming both keys.
    test::expect_error("NotSupported", {"space_leaping.block", "depth_buffers.d"}, [&] {
      (void)run_cycle(s, ChipConfig::load("", {"space_leaping.block=8"}), quiet(), dp);
    });
    return;
  }
  if (setup.depth.testing() || setup.depth.writing()) {
    // Exact with depth tests and written buffers (docs/cycle-model.md, "Leaping and the depth
    // tests"): the image and the written codes equal the functional tier's and the chip's
    // without leaping; left-out positions are not depth-tested. The chip driven directly gives
    // the leaping's counters at blocks of 4 and 8 (blocks of 32 hold the 24^3 and 40^3
    // volumes in one or two blocks per axis, none of them clear).
    for (const char* b : {"4", "8", "32"}) {
      SCOPED_TRACE(std::string("space_leaping.block=") + b);
      const ChipConfig cfg = ChipConfig::load("", {std::string("space_leaping.block=") + b});
      const CycleRun on = run_cycle(s, cfg, quiet(), dp);
      EXPECT_EQ(digest_hex(on.result.digest), digest_hex(f.digest));
      EXPECT_EQ(on.result.codes, off.result.codes);
      for (int k = 0; k < 2; ++k) {
        EXPECT_EQ(on.result.depth_written[k], f.depth_written[k]) << "D" << k;
        EXPECT_EQ(on.result.depth_written[k], off.result.depth_written[k]) << "D" << k;
      }
      EXPECT_LE(on.report.samples_failed_depth, f.stats.samples_failed_depth);
      EXPECT_LE(on.report.rays_stopped_depth, f.stats.rays_stopped_depth);
      EXPECT_EQ(on.report.rays_terminated, f.stats.rays_terminated);
      EXPECT_EQ(on.report.samples + on.report.skipped_ert + on.report.skipped_depth,
                f.stats.samples + f.stats.samples_skipped_ert + f.stats.samples_skipped_depth);
      if (!setup.depth.testing()) {
        EXPECT_EQ(on.report.samples, f.stats.samples);
      }
      if (std::string(b) != "32" &&
          sequencer::leap_rule(setup) != sequencer::LeapBitmap::Rule::None) {
        Chip chip(s, cfg, dp);
        chip.run();
        EXPECT_EQ(chip.image().codes, f.codes);
        for (int k = 0; k < 2; ++k)
          EXPECT_EQ(chip.depth_written(k), f.depth_written[k]) << "D" << k;
        // Samples are left out where the bitmap has clear blocks (the written case has; the
        // depth-tested phantoms' tables give alpha 0 only to the value 0, so no block of
        // theirs is clear and they are leaped with nothing left out).
        const sequencer::LeapBitmap& m = chip.leap_bitmap();
        if (GetParam() == "phantom_depth_first_hit_write") {
          EXPECT_LT(m.set, m.size());
        }
        if (m.set < m.size()) {
          EXPECT_GT(chip.stats().value(chip.frame_stats(), "chip.leap.samples_skipped"), 0u);
        }
      }
    }
    return;
  }
  for (const char* b : {"4", "8", "32"}) {
    SCOPED_TRACE(std::string("space_leaping.block=") + b);
    const CycleRun on =
        run_cycle(s, ChipConfig::load("", {std::string("space_leaping.block=") + b}), quiet(), dp);
    EXPECT_EQ(digest_hex(on.result.digest), digest_hex(f.digest));
    EXPECT_EQ(on.result.codes, off.result.codes);
    EXPECT_EQ(on.report.samples, f.stats.samples);
    EXPECT_EQ(on.report.skipped_ert, f.stats.samples_skipped_ert);
    EXPECT_EQ(on.report.rays_terminated, f.stats.rays_terminated);
    EXPECT_EQ(on.report.shaded_zero_gradient, f.stats.shaded_zero_gradient);
    EXPECT_EQ(on.report.skipped_leap, off.report.skipped_leap);
    EXPECT_EQ(on.report.samples + on.report.skipped_ert + on.report.skipped_leap,
              on.report.positions);
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, CycleLeapBitTrue, ::testing::ValuesIn(test::bittrue_cases()),
                         [](const auto& info) { return info.param; });

struct Frame {
  sequencer::FrameReport report;
  std::uint64_t bursts = 0, leap_samples = 0, leap_rows = 0;
  double planned_bursts_skipped = 0;
  int rule = -1;
  std::vector<std::uint64_t> codes;
};

Frame run_chip(const Scene& s, const ChipConfig& cfg) {
  Chip chip(s, cfg, pipelines::DatapathConfig{});
  Frame fr;
  fr.report = chip.run();
  const auto& st = chip.stats();
  fr.bursts = st.value(chip.frame_stats(), "chip.voxel_stepper.bursts");
  if (cfg.space_leaping_block) {
    fr.leap_samples = st.value(chip.frame_stats(), "chip.leap.samples_skipped");
    fr.leap_rows = st.value(chip.frame_stats(), "chip.leap.rows_skipped");
    fr.planned_bursts_skipped = st.formula_value(chip.frame_stats(), "chip.leap.bursts_skipped");
    fr.rule = static_cast<int>(st.formula_value(chip.frame_stats(), "chip.leap.rule"));
  }
  fr.codes = chip.image().codes;
  return fr;
}

// The embedded phantom in a larger image: empty margins around the head, empty space inside.
Scene empty_space_scene() {
  return default_scene(
      {"volume.phantom.size=[64,64,64]", "camera.image=[96,96]", "camera.azimuth=30"});
}

TEST(CycleLeap, SavesCyclesAndBurstsOnAnEmptySpaceSceneAndNoneWithAnAllOnesBitmap) {
  const Scene s = empty_space_scene();
  const Frame off = run_chip(s, ChipConfig::load(""));
  ChipConfig on_cfg = ChipConfig::load("", {"space_leaping.block=8"});
  const Frame on = run_chip(s, on_cfg);
  EXPECT_EQ(on.codes, off.codes);
  EXPECT_EQ(on.report.samples, off.report.samples);
  EXPECT_EQ(on.rule, 1);  // zero alpha: front to back, opacity-weighted
  EXPECT_GT(on.leap_samples, 0u);
  EXPECT_GT(on.leap_rows, 0u);
  // Strictly fewer: the left-out rows are neither stepped nor fetched.
  EXPECT_LT(on.report.cycles, off.report.cycles);
  EXPECT_LT(on.bursts, off.bursts);
  EXPECT_LT(on.report.bytes_read, off.report.bytes_read);
  // The planned saving is what the VoxelStepper did not fetch (no early termination here).
  EXPECT_EQ(double(off.bursts - on.bursts), on.planned_bursts_skipped);
  // The savings come from the bitmap: with every bit set nothing is left out, and the frame
  // is the one without leaping, cycle for cycle.
  ChipConfig ones = on_cfg;
  ones.faults.leap_all_ones = true;
  const Frame all = run_chip(s, ones);
  EXPECT_EQ(all.codes, off.codes);
  EXPECT_EQ(all.leap_samples, 0u);
  EXPECT_EQ(all.report.cycles, off.report.cycles);
  EXPECT_EQ(all.bursts, off.bursts);
}

// MIP (bit-true case hydrogen_mip's datapath rule): rows are left out only after each of their
// rays holds a sample; the image is the functional one (CycleLeapBitTrue) and rows are left
// out, so that rule is exercised.
TEST(CycleLeap, MipLeavesOutRowsOfRaysThatHoldASample) {
  const fs::path dir = test::bittrue_dir() / "hydrogen_mip";
  VPSIM_REQUIRE_DATA(test::data_dir());
  const Scene s = load_scene(dir / "scene.yaml");
  ASSERT_EQ(s.blend.mode, BlendMode::Mip);
  const Frame on = run_chip(s, ChipConfig::load("", {"space_leaping.block=4"}));
  EXPECT_EQ(on.rule, 2);
  EXPECT_GT(on.leap_samples, 0u);
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  EXPECT_EQ(on.report.samples, f.stats.samples);
}

// A block marked empty that is not (the host's bitmap with one set bit cleared): the samples
// in it at the ends of rows are left out, and the image identity catches it. A 16^3 phantom in
// blocks of 8: each of its 8 blocks holds a visible octant of the head.
TEST(CycleLeap, ABlockMarkedEmptyThatIsNotIsCaughtByTheImageIdentity) {
  const Scene s = default_scene(
      {"volume.phantom.size=[16,16,16]", "camera.image=[32,32]", "camera.azimuth=30"});
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  ChipConfig cfg = ChipConfig::load("", {"space_leaping.block=8"});
  const Frame clean = run_chip(s, cfg);
  EXPECT_EQ(clean.codes, f.codes);
  Chip probe(s, cfg, pipelines::DatapathConfig{});
  const std::int64_t set = static_cast<std::int64_t>(probe.leap_bitmap().set);
  ASSERT_GT(set, 0);
  for (std::int64_t k = 0; k < set; ++k) {
    SCOPED_TRACE(k);
    cfg.faults.leap_clear_block = k;
    const Frame bad = run_chip(s, cfg);
    EXPECT_NE(bad.codes, f.codes);
  }
}

// Leaping with written depth buffers (bit-true case phantom_depth_first_hit_write, blocks of
// 8): a block marked empty that is not leaves out samples of alpha > 0 that the write filters
// would have recorded, and the written codes catch it (for some of the blocks: the others are
// caught by the image alone, or hold no ray's first hit).
TEST(CycleLeap, ABlockMarkedEmptyThatIsNotIsCaughtByTheWrittenDepthCodes) {
  const fs::path dir = test::bittrue_dir() / "phantom_depth_first_hit_write";
  VPSIM_REQUIRE_DATA(test::data_dir());
  const pipelines::DatapathConfig dp = test::bittrue_datapath(dir);
  const Scene s = load_scene(dir / "scene.yaml");
  const FunctionalResult f = render_functional(s, dp);
  ChipConfig cfg = ChipConfig::load("", {"space_leaping.block=8"});
  Chip probe(s, cfg, dp);
  const std::int64_t set = static_cast<std::int64_t>(probe.leap_bitmap().set);
  ASSERT_GT(set, 0);
  int caught = 0;
  for (std::int64_t k = 0; k < set; ++k) {
    cfg.faults.leap_clear_block = k;
    Chip bad(s, cfg, dp);
    bad.run();
    caught +=
        bad.depth_written(0) != f.depth_written[0] || bad.depth_written(1) != f.depth_written[1];
  }
  EXPECT_GT(caught, 0);
}

}  // namespace
}  // namespace vpsim
