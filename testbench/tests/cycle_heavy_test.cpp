// Heavy (label "heavy", skipped unless VPSIM_HEAVY=1; run: VPSIM_HEAVY=1 ctest -L heavy):
// the image identity of cycle_identity_test over every regression scene.
#include <gtest/gtest.h>

#include <cstdlib>

#include "testbench/cycle/check/identity_check.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

TEST(CycleHeavy, AllRegressionScenesOverArchitecturalConfigurations) {
  if (!std::getenv("VPSIM_HEAVY")) GTEST_SKIP() << "heavy: run with VPSIM_HEAVY=1 ctest -L heavy";
  if (cycle_check::check_regress_scenes(test::source_root(), false) == 0)
    GTEST_SKIP() << "no regression scene data found";
}

}  // namespace
}  // namespace vpsim
