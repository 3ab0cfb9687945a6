// Heavy (label "heavy", skipped unless VPSIM_HEAVY=1): the default board (8 channels of
// 512 Mb x16 DDR, 512 MiB) holds a 512^3 16-bit volume (256 MiB as mini-blocks) and the image
// buffers, and the chip renders it bit-identically to the functional model.
#include <gtest/gtest.h>

#include <cstdlib>

#include "sequencer/chip.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

TEST(CycleBoardHeavy, A512CubedSixteenBitVolumeRendersOnTheDefaultBoard) {
  if (!std::getenv("VPSIM_HEAVY")) GTEST_SKIP() << "heavy: run with VPSIM_HEAVY=1 ctest -L heavy";
  // Zoomed in (the view still crosses all 512 slices) so that the frame stays short; 1.9
  // voxels per pixel, inside the hardware's 2.
  const Scene s = default_scene({"volume.phantom.kind=sphere", "volume.phantom.size=[512,512,512]",
                                 "volume.phantom.bits=16", "camera.image=[232,232]",
                                 "camera.azimuth=0", "camera.elevation=0", "camera.zoom=2",
                                 "shading.enabled=false", "z_sampling=1"});
  // The volume is placed directly (host.timed_load=false): 16.7 M write bursts through the
  // DDR model would only make the test slow.
  const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {"host.timed_load=false"});
  EXPECT_EQ(cfg.memory.geometry().total_bytes(), std::uint64_t(512) << 20);
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  const CycleRun r = run_cycle(s, cfg, quiet);
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  std::printf("512^3 16-bit: %llu samples, %llu cycles, %llu bytes read, frame %.2f s CPU\n",
              (unsigned long long)r.report.samples, (unsigned long long)r.report.cycles,
              (unsigned long long)r.report.bytes_read, r.cpu_seconds);
  EXPECT_EQ(digest_hex(r.result.digest), digest_hex(f.digest));
  EXPECT_EQ(r.report.samples, f.stats.samples);
  EXPECT_EQ(r.report.load.bytes, std::uint64_t(256) << 20);
}

}  // namespace
}  // namespace vpsim
