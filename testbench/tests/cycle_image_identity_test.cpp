// Bit-identity of the cycle-accurate chip and the functional model (ARCHITECTURE §3): for
// every case of the bit-true regression set (testbench/regress_bittrue/), the image the chip
// produces — the functional datapath driven by the chip's own traversal, sections, memory
// timing and termination bitmap — has exactly the functional model's digest (and therefore
// the case's expected digest) under each of the architectural configurations of
// cycle_check::configurations(): pipelines 1/2/4/8, channels 4/8/12/16, DDR-266 -75E/-75Z
// and DDR-333, sections 16/32/64, two buffer sizes, both schedulers and both row policies.
#include <gtest/gtest.h>

#include <string>

#include "testbench/cycle/check/identity_check.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/bittrue_cases.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

class CycleImageIdentity : public ::testing::TestWithParam<std::string> {};

TEST_P(CycleImageIdentity, ChipImageEqualsFunctionalImageOverConfigurations) {
  const fs::path dir = test::bittrue_dir() / GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir());
  const pipelines::DatapathConfig dp = test::bittrue_datapath(dir);
  const Scene s = load_scene(dir / "scene.yaml");
  const FunctionalResult f = render_functional(s, dp);
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  int runs = 0;
  for (const auto& o : cycle_check::configurations()) {
    std::string name;
    for (const auto& k : o) name += k + " ";
    SCOPED_TRACE(GetParam() + ": " + (name.empty() ? "defaults" : name));
    const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", o);
    // units: all also makes the payload compute the gradient channels nothing reads.
    FunctionalPayload payload(s, dp, cfg.all_units);
    const CycleRun r = run_cycle(s, cfg, payload, quiet, dp);
    const FunctionalResult c = payload.result();
    EXPECT_EQ(digest_hex(c.digest), digest_hex(f.digest));
    EXPECT_EQ(r.report.samples, f.stats.samples);
    EXPECT_GT(r.report.cycles, 0u);
    ++runs;
  }
  EXPECT_GE(runs, 20);
}

INSTANTIATE_TEST_SUITE_P(Cases, CycleImageIdentity, ::testing::ValuesIn(test::bittrue_cases()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vpsim
