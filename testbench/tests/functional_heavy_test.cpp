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

// Composite budget (4 LSB, 0.35 RMSE) except where the DDA drift moves a sample across the
// volume boundary (the golden's inside test decides within 1e-9 voxel, the datapath's on its
// drifted position): bonsai 7.4 LSB at one pixel (0.57 with exact positions) and the
// gantry-tilted head, a sheared 28-slice volume, 40 LSB at a few pixels (12 with exact
// positions).
INSTANTIATE_TEST_SUITE_P(
    Scenes, FunctionalHeavy,
    ::testing::Values(HeavyCase{"aneurism", 4.0, 0.35}, HeavyCase{"bonsai", 10.0, 0.35},
                      HeavyCase{"engine", 4.0, 0.35}, HeavyCase{"ct_head_gantry_tilt", 48.0, 0.5},
                      HeavyCase{"ct_head_pitch", 4.0, 0.35}, HeavyCase{"ct_lung_lidc2", 4.0, 0.35},
                      HeavyCase{"mri_pd_aniso", 4.0, 0.35}),
    [](const auto& info) { return std::string(info.param.dataset); });

}  // namespace
}  // namespace vpsim
