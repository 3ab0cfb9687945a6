// What makes cycle images bit-identical to functional ones, checked over the regression
// scenes and 26 architectural configurations (pipelines 1, 2, 4, 8; channels 4, 8, 12, 16;
// DDR-266 -75E/-75Z and DDR-333; sections 16, 32, 64; two buffer sizes; both schedulers and
// row policies): the chip hands exactly the functional model's inside samples to the
// datapath payload, each once, and every ray's samples in slice order. A recording payload
// digests, per ray, the sequence of slices it saw; the digest and the sample count must not
// depend on the configuration, and the count must equal the functional renderer's.
// (cycle_heavy_test covers every regression scene.)
#include <gtest/gtest.h>

#include "testbench/cycle/check/identity_check.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

TEST(CycleIdentity, SmallRegressionScenesOverArchitecturalConfigurations) {
  if (cycle_check::check_regress_scenes(test::source_root(), true) == 0)
    GTEST_SKIP() << "no regression scene data found";
}

TEST(CycleIdentity, EmbeddedDefaultSceneOverArchitecturalConfigurations) {
  cycle_check::check_scene(default_scene({"camera.image=[128,128]"}));
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

TEST(CycleIdentity, BackToFrontCroppedAndThinSlicesOverArchitecturalConfigurations) {
  cycle_check::check_scene(default_scene({"volume.phantom.size=[64,64,64]", "camera.image=[80,80]",
                                          "blend.mode=back_to_front", "crop.lo=[8,4,10]",
                                          "crop.hi=[50,60,40]", "z_sampling=0.7"}));
  cycle_check::check_scene(
      default_scene({"volume.phantom.size=[48,40,56]", "camera.image=[72,64]", "camera.azimuth=160",
                     "camera.elevation=70", "z_sampling=3", "shading.enabled=false"}));
}

}  // namespace
}  // namespace vpsim
