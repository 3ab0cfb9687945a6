// Bit-identity of the cycle-accurate chip and the functional model (ARCHITECTURE §3): for
// every case of the bit-true regression set (testbench/regress_bittrue/), the image the chip
// computes from the data in its memories and writes into board memory, read back by the
// host, has exactly the functional model's digest (and therefore the case's expected digest)
// under each of the architectural configurations of cycle_check::configurations(), and with
// the case's datapath widths.
#include <gtest/gtest.h>

#include <string>

#include "testbench/cycle/check/identity_check.h"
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
  EXPECT_GE(cycle_check::check_scene(s, dp), 20);
  // The expected digest is the functional one (functional_regress_test), so the chip's is too.
  EXPECT_EQ(digest_hex(render_functional(s, dp).digest),
            test::read_text(dir / "expected_digest").substr(0, 16));
}

INSTANTIATE_TEST_SUITE_P(Cases, CycleImageIdentity, ::testing::ValuesIn(test::bittrue_cases()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vpsim
