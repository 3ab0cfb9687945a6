// Heavy (label "heavy", skipped unless VPSIM_HEAVY=1; run: VPSIM_HEAVY=1 ctest -L heavy):
// functional vs golden on the large regression scenes (512² images, 256³ and DICOM volumes,
// sheared and anisotropic corrections) within the documented budgets (docs/datapath.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

struct HeavyCase {
  const char* dataset;
  double max_lsb;
  double rmse;
};
void PrintTo(const HeavyCase& c, std::ostream* os) {
  *os << c.dataset;
}

class FunctionalHeavy : public ::testing::TestWithParam<HeavyCase> {};

TEST_P(FunctionalHeavy, LargeScenesWithinBudget) {
  if (!std::getenv("VPSIM_HEAVY")) GTEST_SKIP() << "heavy: run with VPSIM_HEAVY=1 ctest -L heavy";
  const HeavyCase& c = GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir() / c.dataset);
  const Scene s =
      load_scene(test::source_root() / "testbench" / "regress" / c.dataset / "scene.yaml");
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  const ErrorStats e = compare_images(f.image, render_golden(s), 8, false);
  std::printf("[ figures  ] %s: max %.3f LSB rmse %.4f LSB psnr %.2f dB\n", c.dataset, e.max_lsb,
              e.rmse, e.psnr);
  EXPECT_LE(e.max_lsb, c.max_lsb);
  EXPECT_LE(e.rmse, c.rmse);
}

// The composite budget (4 LSB, 0.35 RMSE, docs/datapath.md) on every scene. Two causes had
// kept two scenes outside it, each fixed at its cause: the boundary knife-edge (a sample within
// the DDA drift of a face inside for one tier and outside for the other; gone with the border,
// bonsai 7.4 -> 0.73 LSB) and 16-bit CT coded as value + 32768 (16 HU per table entry; coded
// from the data's minimum in 12 bits, the gantry-tilted head 22.3 -> 2.85 LSB).
INSTANTIATE_TEST_SUITE_P(
    Scenes, FunctionalHeavy,
    ::testing::Values(HeavyCase{"aneurism", 4.0, 0.35}, HeavyCase{"bonsai", 4.0, 0.35},
                      HeavyCase{"engine", 4.0, 0.35}, HeavyCase{"ct_head_gantry_tilt", 4.0, 0.35},
                      HeavyCase{"ct_head_pitch", 4.0, 0.35}, HeavyCase{"ct_lung_lidc2", 4.0, 0.35},
                      HeavyCase{"mri_pd_aniso", 4.0, 0.35}),
    [](const auto& info) { return std::string(info.param.dataset); });

// The check can fail: the gantry-tilted head with its CT recoded as value + 32768 (the coding
// before the data-sized field, volume.code_offset -32768: 16 value bits, a 4096-entry table of
// 16 HU per entry) misses the composite budget through classification alone.
TEST(FunctionalHeavyCoding, CtCodedAsOffsetBinaryMissesTheBudget) {
  if (!std::getenv("VPSIM_HEAVY")) GTEST_SKIP() << "heavy: run with VPSIM_HEAVY=1 ctest -L heavy";
  VPSIM_REQUIRE_DATA(test::data_dir() / "ct_head_gantry_tilt");
  const Scene s =
      load_scene(test::source_root() / "testbench" / "regress" / "ct_head_gantry_tilt" /
                     "scene.yaml",
                 {"volume.code_offset=-32768"});
  EXPECT_EQ(s.volume->value_bits, 16);
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  const ErrorStats e = compare_images(f.image, render_golden(s), 8, false);
  std::printf("[ figures  ] gantry tilt, value + 32768: max %.3f LSB rmse %.4f LSB\n", e.max_lsb,
              e.rmse);
  EXPECT_GT(e.max_lsb, 4.0);
}

}  // namespace
}  // namespace vpsim
