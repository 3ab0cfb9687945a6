// Identity checks of the cycle model against the functional one, for the tests: the
// architectural configurations the identity must hold over, and a scene check that runs the
// chip over all of them and compares its image (read back from the modelled board memory)
// with render_functional's, digest against digest (gtest assertions).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pipelines/datapath.h"
#include "sim/scene.h"

namespace vpsim::cycle_check {

// 30 configurations: pipelines 1, 2, 4, 8; channels 4, 8, 12, 16; DDR-266 -75E/-75Z and
// DDR-333; sections auto, 16, 32, 64; two buffer sizes; both schedulers and row policies;
// short queues; heavy back-pressure; every unit built with single-ported buffers; every
// sample's arithmetic computed (sim.inert_samples=compute).
std::vector<std::vector<std::string>> configurations();

// For every configuration: the chip's image digest (with the written depth buffers' codes)
// equals the functional one, and so do the processed and ERT-skipped sample counts (with depth
// tests: the samples failed, the rays stopped and the sum of positions skipped by termination
// and by depth); positions are conserved. With depth tests and leaping (the bitmap, or cut
// planes) the chip's depth counts are at most the functional ones (left-out positions are not
// depth-tested) and the sum of processed and skipped samples agrees. Space leaping is left out
// for a scene whose depth-unit programming it cannot leave samples out of exactly
// (sequencer::leap_depth_conflict: the chip refuses the pair). Returns the runs made.
int check_scene(const Scene& s, const pipelines::DatapathConfig& dp = {});
// The same over configurations()[i] for each i of `which` only (cheap tests); the written
// depth buffers are compared code for code too (check_scene does as well).
int check_scene(const Scene& s, const pipelines::DatapathConfig& dp,
                const std::vector<std::size_t>& which);

// The scene with early ray termination switched on (front-to-back scenes; threshold 0.9) so
// that identity runs exercise the termination bitmap and section ends; other blend modes
// unchanged.
Scene with_termination(const Scene& s);

// The regression scenes under testbench/regress (scene.yaml paths), sorted.
std::vector<std::filesystem::path> regress_scenes(const std::filesystem::path& root);

// Checks every regression scene (only those of at most 128² pixels when small_only), as it
// is and with early termination; returns how many scenes ran. Missing data: the scene is
// skipped, or with CI=true the check fails naming the path.
int check_regress_scenes(const std::filesystem::path& root, bool small_only);

}  // namespace vpsim::cycle_check
