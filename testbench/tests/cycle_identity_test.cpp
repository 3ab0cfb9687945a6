// Bit-identity of the cycle-accurate chip and the functional model on the regression
// scenes, over the architectural configurations of cycle_check::configurations() (pipelines
// 1, 2, 4, 8; channels 4, 8, 12, 16; DDR-266 -75E/-75Z and DDR-333; sections auto, 16, 32, 64;
// two buffer sizes; both schedulers and row policies; short queues; back-pressure; every unit
// built): the chip computes its image from the bytes in its modelled memories and the host
// reads it back from board memory; its digest, processed and ERT-skipped samples must equal
// render_functional's. Each scene also runs with early ray termination on, so that the
// termination bitmap and sections ended early are exercised. (cycle_heavy_test covers every
// regression scene.)
#include <gtest/gtest.h>

#include "pipelines/datapath.h"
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
  const Scene s = default_scene({"camera.image=[128,128]"});
  cycle_check::check_scene(s);
  cycle_check::check_scene(cycle_check::with_termination(s));
}

TEST(CycleIdentity, BackToFrontCroppedAndThinSlicesOverArchitecturalConfigurations) {
  cycle_check::check_scene(default_scene({"volume.phantom.size=[64,64,64]", "camera.image=[80,80]",
                                          "blend.mode=back_to_front", "crop.lo=[8,4,10]",
                                          "crop.hi=[50,60,40]", "z_sampling=0.7"}));
  cycle_check::check_scene(
      default_scene({"volume.phantom.size=[48,40,56]", "camera.image=[72,64]", "camera.azimuth=160",
                     "camera.elevation=70", "z_sampling=3", "shading.enabled=false"}));
}

// The image buffers' other pixel formats: 64-bit pixels of 16-bit fields (output_bits 16,
// with 16-bit depth codes) and the sum-and-count pixel; forward differences.
TEST(CycleIdentity, PixelFormatsAndDatapathWidthsOverArchitecturalConfigurations) {
  pipelines::DatapathConfig wide;
  wide.output_bits = 16;
  wide.depth_bits = 16;
  cycle_check::check_scene(default_scene({"volume.phantom.size=[48,44,40]", "camera.image=[64,64]",
                                          "gradient_filter=forward"}),
                           wide);
  pipelines::DatapathConfig twelve;
  twelve.output_bits = 12;
  cycle_check::check_scene(default_scene({"volume.phantom.size=[40,40,40]", "camera.image=[56,56]",
                                          "blend.mode=sum_and_count", "shading.enabled=false"}),
                           twelve);
}

// Border handling: the edge mode (cell indices clamped to the edge voxel) and a border word
// that classifies opaque (the border register's record drawn around the volume).
TEST(CycleIdentity, BorderModesOverArchitecturalConfigurations) {
  cycle_check::check_scene(default_scene({"volume.phantom.size=[40,36,44]", "camera.image=[56,56]",
                                          "border.mode=edge", "camera.azimuth=45",
                                          "camera.elevation=35.2643896828"}));
  cycle_check::check_scene(default_scene({"volume.phantom.size=[36,40,32]", "camera.image=[52,52]",
                                          "border.value=255", "camera.azimuth=-60"}));
}

}  // namespace
}  // namespace vpsim
