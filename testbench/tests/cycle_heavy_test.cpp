// Heavy (label "heavy", skipped unless VPSIM_HEAVY=1; run: VPSIM_HEAVY=1 ctest -L heavy):
// the image identity of cycle_identity_test on every regression scene, one test per scene
// (so that ctest -j runs them side by side), over every identity configuration (the five
// costliest scenes over half of them each, every configuration on two or three of those five:
// large_scene_configurations below). Front-to-back
// scenes run with early ray termination on (threshold 0.9), so that the termination bitmap
// and sections ending early are in the check; cycle_identity_test runs the small scenes both
// with and without it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "sim/error.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

class CycleHeavy : public ::testing::TestWithParam<std::string> {};

// The five regression scenes that take 40 s or more over all the configurations (measured on
// 2 cores: bonsai 103 s, ct_lung_lidc2 96 s, aneurism 91 s, ct_head_gantry_tilt 82 s, engine
// 42 s; every other one 16 s or less) run half of them, to keep CI inside its time budget:
// configuration i on the scene of rank r in this list when i % 2 == r % 2. So each
// configuration still runs on two (odd i) or three (even i) of these five real volumes, and
// on every other regression scene. Returns the indices for `scene`, all for the others.
std::vector<std::size_t> large_scene_configurations(const std::string& scene, std::size_t n) {
  static const std::vector<std::string> large = {"aneurism", "bonsai", "ct_head_gantry_tilt",
                                                 "ct_lung_lidc2", "engine"};
  const auto it = std::find(large.begin(), large.end(), scene);
  std::vector<std::size_t> which;
  for (std::size_t i = 0; i < n; ++i)
    if (it == large.end() || i % 2 == std::size_t(it - large.begin()) % 2) which.push_back(i);
  return which;
}

TEST_P(CycleHeavy, RegressionSceneOverArchitecturalConfigurations) {
  if (!std::getenv("VPSIM_HEAVY")) GTEST_SKIP() << "heavy: run with VPSIM_HEAVY=1 ctest -L heavy";
  const auto path = test::source_root() / "testbench" / "regress" / GetParam() / "scene.yaml";
  Scene s;
  try {
    s = load_scene(path);
  } catch (const Error& e) {
    if (test::in_ci()) FAIL() << "CI=true: " << path << ": " << e.what();
    GTEST_SKIP() << path << ": " << e.what();
  }
  const std::vector<std::size_t> which =
      large_scene_configurations(GetParam(), cycle_check::configurations().size());
  // Every configuration runs but the space-leaping one where the chip refuses it with the
  // scene's depth tests (check_scene skips it).
  EXPECT_GE(cycle_check::check_scene(cycle_check::with_termination(s), {}, which),
            int(which.size()) - 1);
}

std::vector<std::string> scene_names() {
  std::vector<std::string> v;
  for (const auto& p : cycle_check::regress_scenes(test::source_root()))
    v.push_back(p.parent_path().filename().string());
  return v;
}

INSTANTIATE_TEST_SUITE_P(Scenes, CycleHeavy, ::testing::ValuesIn(scene_names()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vpsim
