// Heavy (label "heavy", skipped unless VPSIM_HEAVY=1; run: VPSIM_HEAVY=1 ctest -L heavy):
// the image identity of cycle_identity_test on every regression scene, one test per scene
// (so that ctest -j runs them side by side), over every identity configuration. Front-to-back
// scenes run with early ray termination on (threshold 0.9), so that the termination bitmap
// and sections ending early are in the check; cycle_identity_test runs the small scenes both
// with and without it.
#include <gtest/gtest.h>

#include <cstdlib>

#include "sim/error.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

class CycleHeavy : public ::testing::TestWithParam<std::string> {};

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
  EXPECT_GE(cycle_check::check_scene(cycle_check::with_termination(s)), 30);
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
