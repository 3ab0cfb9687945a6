#include "testbench/cycle/check/identity_check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "sequencer/chip.h"
#include "sequencer/space_leaping.h"
#include "sim/error.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"

namespace vpsim::cycle_check {

using sequencer::ChipConfig;

std::vector<std::vector<std::string>> configurations() {
  return {
      {},
      {"pipelines=1"},
      {"pipelines=2"},
      {"pipelines=8"},
      {"memory.channels=4"},
      {"memory.channels=16"},
      {"memory.part=DDR-333-6T"},
      {"memory.part=DDR-266-75Z"},
      {"section.width=16", "section.height=16"},
      {"section.width=32", "section.height=32"},
      {"section.width=64", "section.height=64", "buffers.voxel_slice_bytes=393216",
       "buffers.zslice_entries=65536"},
      {"buffers.voxel_slice_bytes=393216", "buffers.slabs_ahead=6"},
      {"memory.scheduler=fcfs"},
      {"memory.row_policy=closed"},
      {"memory.scheduler=fcfs", "memory.row_policy=closed"},
      {"pipelines=1", "memory.channels=4", "memory.part=DDR-333-6T"},
      {"pipelines=8", "memory.channels=16", "section.width=16", "section.height=16"},
      {"pipelines=2", "memory.channels=4", "memory.scheduler=fcfs"},
      {"pipelines=8", "memory.part=DDR-333-6T", "memory.row_policy=closed"},
      {"pipelines=4", "memory.channels=16", "memory.part=DDR-333-6T", "memory.scheduler=fcfs"},
      {"pipelines=2", "section.width=64", "section.height=64", "buffers.voxel_slice_bytes=393216",
       "buffers.zslice_entries=65536", "memory.channels=8"},
      {"pipelines=1", "section.width=16", "section.height=16", "memory.row_policy=closed"},
      {"pipelines=8", "memory.channels=4", "buffers.slabs_ahead=6",
       "buffers.voxel_slice_bytes=393216"},
      {"core_mhz=200", "memory.part=DDR-333-6T", "memory.channels=16"},
      {"voxel_stepper.request_queue=8", "memory.queue_depth=4"},
      {"memory.channels=12"},
      {"pipelines=2", "memory.channels=12", "memory.part=DDR-333-6T"},
      // Back-pressure: one accumulator bank per set, so pipelines stall behind the compositor.
      {"pipelines=8", "buffers.accumulator_banks=1"},
      // Every unit built (gradients fetched, z-interpolated and corrected even when unshaded)
      // and single-ported voxel slice buffers.
      {"units=all", "buffers.voxel_slice_write_ports=1", "buffers.voxel_slice_read_ports=1"},
      // Every sample's arithmetic computed (no inert-sample skipping): the chip's full
      // datapath against the functional model, which skips zero-alpha samples itself.
      {"sim.inert_samples=compute"},
      // Content-based space leaping (not in the VP1000): rows and slices whose samples all lie
      // in blocks the host's bitmap marks clear are left out.
      {"space_leaping.block=8"},
  };
}

int check_scene(const Scene& s, const pipelines::DatapathConfig& dp) {
  std::vector<std::size_t> all(configurations().size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return check_scene(s, dp, all);
}

int check_scene(const Scene& s, const pipelines::DatapathConfig& dp,
                const std::vector<std::size_t>& which) {
  const std::vector<std::vector<std::string>> configs = configurations();
  const FunctionalResult f = render_functional(s, dp);
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  int runs = 0;
  const sequencer::DatapathSetup setup = sequencer::chip_setup(s, dp);
  const bool depth_tests = setup.depth.testing();
  const std::string leap_conflict =
      sequencer::leap_depth_conflict(setup, sequencer::depth_inputs(s, setup).colour_in);
  for (const std::size_t i : which) {
    if (i >= configs.size())
      fail("BadParam", "identity check: configuration {} of {}", i, configs.size());
    const std::vector<std::string>& o = configs[i];
    const bool bitmap = std::find(o.begin(), o.end(), "space_leaping.block=8") != o.end();
    // The bitmap with a depth-unit programming it cannot leave samples out of exactly
    // (sequencer::leap_depth_conflict): the chip refuses the pair.
    if (bitmap && !leap_conflict.empty()) continue;
    // Leaping with depth tests (docs/cycle-model.md, "Leaping and the depth tests"): a
    // left-out position is not depth-tested, so the chip's failed samples and stopped rays are
    // those it tested (at most the functional tier's), and a ray stopped later counts the
    // positions in between as processed rather than skipped by depth.
    const bool untested = depth_tests && (bitmap || setup.cut_planes > 0);
    std::string name;
    for (const auto& k : o) name += k + " ";
    SCOPED_TRACE(s.name + ": " + (name.empty() ? "defaults" : name));
    const ChipConfig cfg = ChipConfig::load("", o);
    const CycleRun r = run_cycle(s, cfg, quiet, dp);
    EXPECT_EQ(digest_hex(r.result.digest), digest_hex(f.digest));
    // Written depth buffers, as the host read them back (also in the digest).
    for (int k = 0; k < 2; ++k)
      EXPECT_EQ(r.result.depth_written[k], f.depth_written[k]) << "D" << k;
    if (untested) {
      EXPECT_GE(r.report.samples, f.stats.samples);
      EXPECT_EQ(r.report.samples + r.report.skipped_ert + r.report.skipped_depth,
                f.stats.samples + f.stats.samples_skipped_ert + f.stats.samples_skipped_depth);
      EXPECT_LE(r.report.samples_failed_depth, f.stats.samples_failed_depth);
      EXPECT_LE(r.report.rays_stopped_depth, f.stats.rays_stopped_depth);
    } else {
      EXPECT_EQ(r.report.samples, f.stats.samples);
      // Positions of depth-stopped rays: the functional tier counts each one as skipped by
      // depth; the chip counts those its stepper passes so, and a section ended early counts
      // the rest of its positions by the section's cause (depth when the stop rule ended one
      // of its rays, else termination). Their sum agrees.
      EXPECT_EQ(r.report.skipped_ert + r.report.skipped_depth,
                f.stats.samples_skipped_ert + f.stats.samples_skipped_depth);
      EXPECT_EQ(r.report.samples_failed_depth, f.stats.samples_failed_depth);
      EXPECT_EQ(r.report.rays_stopped_depth, f.stats.rays_stopped_depth);
    }
    if (!depth_tests) {
      EXPECT_EQ(r.report.skipped_ert, f.stats.samples_skipped_ert);
    }
    // Near-bound skipping: the positions it leaves out are failed samples the chip did not
    // examine, counted as processed and failed like the ones it did (docs/cycle-model.md
    // "Near-bound skipping"), so the comparisons above hold as they are.
    EXPECT_LE(r.report.near_samples, r.report.samples_failed_depth);
    EXPECT_EQ(r.report.rays_terminated, f.stats.rays_terminated);
    EXPECT_EQ(r.report.shaded_zero_gradient, f.stats.shaded_zero_gradient);
    EXPECT_EQ(
        r.report.samples + r.report.skipped_ert + r.report.skipped_depth + r.report.skipped_leap,
        r.report.positions);
    EXPECT_GT(r.report.cycles, 0u);
    ++runs;
  }
  return runs;
}

Scene with_termination(const Scene& s) {
  Scene t = s;
  if (t.blend.mode == BlendMode::FrontToBack && !t.ert.enabled) {
    t.ert.enabled = true;
    t.ert.threshold = 0.9;
    t.name += " (ERT 0.9)";
  }
  return t;
}

std::vector<std::filesystem::path> regress_scenes(const std::filesystem::path& root) {
  std::vector<std::filesystem::path> v;
  for (const auto& e : std::filesystem::directory_iterator(root / "testbench" / "regress"))
    if (std::filesystem::exists(e.path() / "scene.yaml")) v.push_back(e.path() / "scene.yaml");
  std::sort(v.begin(), v.end());
  return v;
}

int check_regress_scenes(const std::filesystem::path& root, bool small_only) {
  int ran = 0;
  const bool ci = std::getenv("CI") && std::string(std::getenv("CI")) == "true";
  for (const auto& p : regress_scenes(root)) {
    Scene s;
    try {
      s = load_scene(p);
    } catch (const Error& e) {
      const bool missing = e.code() == "FileNotFound" || e.code() == "MissingFile" ||
                           std::string(e.what()).find("not found") != std::string::npos;
      if (!missing) throw;
      if (ci) ADD_FAILURE() << "CI=true: data of " << p << " is missing: " << e.what();
      continue;
    }
    if (small_only && std::uint64_t(s.camera.width) * std::uint64_t(s.camera.height) > 128 * 128)
      continue;
    check_scene(s);
    const Scene t = with_termination(s);
    if (t.ert.enabled != s.ert.enabled) check_scene(t);
    ++ran;
  }
  return ran;
}

}  // namespace vpsim::cycle_check
