// Heavy (label "heavy", skipped unless VPSIM_HEAVY=1; run: VPSIM_HEAVY=1 ctest -L heavy):
// content-based space leaping on the real benchmark volumes (aneurism shaded, engine
// composite, bonsai MIP; ../shared/data): with blocks of 4, 8, 16 and 32 cells the chip's
// image and depth codes equal the functional model's and the chip's with leaping off, and so
// do its processed and terminated sample counts; each frame leaves samples out and reads fewer
// voxel bytes than the frame without leaping.
#include <gtest/gtest.h>

#include <cstdlib>

#include "sequencer/chip.h"
#include "sim/error.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

using sequencer::ChipConfig;

class CycleLeapHeavy : public ::testing::TestWithParam<std::string> {};

TEST_P(CycleLeapHeavy, LeapingOnEqualsLeapingOffAndFunctionalOnARealVolume) {
  if (!std::getenv("VPSIM_HEAVY")) GTEST_SKIP() << "heavy: run with VPSIM_HEAVY=1 ctest -L heavy";
  const auto path = test::source_root() / "testbench" / "regress" / GetParam() / "scene.yaml";
  Scene s;
  try {
    s = load_scene(path);
  } catch (const Error& e) {
    if (test::in_ci()) FAIL() << "CI=true: " << path << ": " << e.what();
    GTEST_SKIP() << path << ": " << e.what();
  }
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  const CycleRun off = run_cycle(s, ChipConfig::load(""), quiet);
  EXPECT_EQ(digest_hex(off.result.digest), digest_hex(f.digest));
  for (const char* b : {"4", "8", "16", "32"}) {
    SCOPED_TRACE(std::string("space_leaping.block=") + b);
    const ChipConfig cfg = ChipConfig::load("", {std::string("space_leaping.block=") + b});
    sequencer::Chip chip(s, cfg, pipelines::DatapathConfig{});
    const sequencer::FrameReport r = chip.run();
    const auto img = chip.image();
    EXPECT_EQ(img.codes, f.codes);
    EXPECT_EQ(r.samples, f.stats.samples);
    EXPECT_EQ(r.skipped_ert, f.stats.samples_skipped_ert);
    EXPECT_EQ(r.rays_terminated, f.stats.rays_terminated);
    EXPECT_EQ(r.shaded_zero_gradient, f.stats.shaded_zero_gradient);
    EXPECT_EQ(r.samples + r.skipped_ert + r.skipped_leap, r.positions);
    EXPECT_GT(chip.stats().value(chip.frame_stats(), "chip.leap.samples_skipped"), 0u);
    EXPECT_LT(r.bytes_read, off.report.bytes_read);
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, CycleLeapHeavy,
                         ::testing::Values("aneurism", "engine", "bonsai"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vpsim
