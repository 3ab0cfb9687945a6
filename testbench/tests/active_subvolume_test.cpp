// The active sub-volume (docs/scene.md, "Active sub-volume") in the three tiers. Its exact
// definition: rendering a volume with the active sub-volume lo..hi equals rendering a copy of
// voxels lo..hi (made here by a plain loop, not by any tier's code) placed where the box was,
// i.e. with the voxel -> object matrix C·translate(lo) (the same world placement as
// translating the model matrix by C's image of lo; the test volumes' C is diagonal, so every
// product here is exact in double). The box acts as the volume at its faces: border and
// gradients see no voxel outside it, as for the copy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sim/error.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

// A 32³ phantom, 48² image, an oblique view, shaded (gradients at the box's faces), a border
// value that is not zero (so the border, not the neighbour outside the box, shows).
std::vector<std::string> base(const std::vector<std::string>& more) {
  std::vector<std::string> o = {"volume.phantom.size=[32,32,32]", "camera.image=[48,48]",
                                "camera.azimuth=30", "camera.elevation=20",
                                "early_ray_termination.enabled=false"};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

std::string box(std::array<int, 3> lo, std::array<int, 3> hi) {
  return "active_subvolume={lo: [" + std::to_string(lo[0]) + ", " + std::to_string(lo[1]) + ", " +
         std::to_string(lo[2]) + "], hi: [" + std::to_string(hi[0]) + ", " + std::to_string(hi[1]) +
         ", " + std::to_string(hi[2]) + "]}";
}

// The reference: a plain copy of the box's voxels, the correction translated by lo, no box.
Scene extracted(const Scene& s) {
  const Volume& v = *s.volume;
  auto sub = std::make_shared<Volume>(v);
  const auto lo = s.active.lo, hi = s.active.hi;
  sub->dims = {hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
  sub->words.clear();
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x)
        sub->words.push_back(v.words[(std::size_t(z) * std::size_t(v.dims[1]) + std::size_t(y)) *
                                         std::size_t(v.dims[0]) +
                                     std::size_t(x)]);
  Scene r = s;
  r.volume = sub;
  dmat4 t(1.0);
  t[3] = dvec4(lo[0], lo[1], lo[2], 1.0);
  r.correction = s.correction * t;
  r.active = {};
  return r;
}

double max_abs_diff(const Image& a, const Image& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, std::abs(a.rgba[i] - b.rgba[i]));
  return m;
}

CycleOptions quiet() {
  CycleOptions o;
  o.quiet = true;
  o.progress = false;
  return o;
}

// Boxes: aligned (even lo), odd and unaligned on every axis (lo odd: the box straddles 2x2x2
// mini-blocks and fetch units), and one touching the volume's far faces.
const std::vector<std::pair<std::array<int, 3>, std::array<int, 3>>> kBoxes = {
    {{4, 6, 2}, {25, 23, 29}}, {{3, 5, 1}, {26, 22, 28}}, {{7, 1, 11}, {31, 31, 31}}};

TEST(ActiveSubVolume, FunctionalEqualsTheExtractedTranslatedVolumeBitForBit) {
  for (const auto& [lo, hi] : kBoxes)
    for (const char* border : {"border={mode: value, value: 90}", "border={mode: edge}"}) {
      const Scene s = default_scene(base({box(lo, hi), border}));
      const FunctionalResult a = render_functional(s, {});
      const FunctionalResult b = render_functional(extracted(s), {});
      EXPECT_EQ(a.digest, b.digest) << box(lo, hi) << " " << border;
      // The box changes the image (the test would pass trivially otherwise).
      EXPECT_NE(a.digest, render_functional(default_scene(base({border})), {}).digest);
    }
}

// The golden renders both scenes with the same double operations on the same voxel values,
// so they agree within the golden's own exactness: its two renderers' agreement bound,
// 1e-9 (docs/golden.md), taken as is, before the result was seen.
TEST(ActiveSubVolume, GoldenEqualsTheExtractedTranslatedVolume) {
  for (const auto& [lo, hi] : kBoxes) {
    const Scene s = default_scene(base({box(lo, hi), "border={mode: value, value: 90}"}));
    const Scene r = extracted(s);
    const double d = max_abs_diff(render_golden(s), render_golden(r));
    const double dr = max_abs_diff(render_raycast(s), render_raycast(r));
    std::printf("[ figures  ] %s: golden max |d| %.3g, raycast %.3g\n", box(lo, hi).c_str(), d, dr);
    EXPECT_LE(d, 1e-9) << box(lo, hi);
    EXPECT_LE(dr, 1e-9) << box(lo, hi);
  }
}

// The cycle-accurate chip fetches the box from the whole volume in board memory (base offset,
// odd bases straddling mini-blocks): bit-identical to the functional tier over architectural
// configurations, and fewer voxel bursts and bytes than the whole volume's frame.
TEST(ActiveSubVolumeCycle, EqualsFunctionalAndFetchesLessThanTheWholeVolume) {
  const std::vector<std::vector<std::string>> configs = {
      {}, {"pipelines=2", "section.width=8", "section.height=8"}, {"memory.channels=4"}};
  const Scene whole = default_scene(base({}));
  const CycleRun w = run_cycle(whole, sequencer::ChipConfig::load("", {}), quiet(), {});
  for (std::size_t k = 1; k < kBoxes.size() + 1; ++k) {
    const auto& [lo, hi] = kBoxes[k - 1];
    const Scene s = default_scene(base({box(lo, hi), "border={mode: value, value: 90}"}));
    const FunctionalResult f = render_functional(s, {});
    for (const auto& c : configs) {
      const CycleRun r = run_cycle(s, sequencer::ChipConfig::load("", c), quiet(), {});
      EXPECT_EQ(r.result.digest, f.digest) << box(lo, hi) << " config " << c.size();
      if (c.empty()) {
        std::printf("[ figures  ] %s: %llu voxel bursts, %llu bytes (whole volume %llu, %llu)\n",
                    box(lo, hi).c_str(), (unsigned long long)r.report.voxel_bursts,
                    (unsigned long long)r.report.bytes_read,
                    (unsigned long long)w.report.voxel_bursts,
                    (unsigned long long)w.report.bytes_read);
        EXPECT_LT(r.report.voxel_bursts, w.report.voxel_bursts) << box(lo, hi);
        EXPECT_LT(r.report.bytes_read, w.report.bytes_read) << box(lo, hi);
      }
    }
  }
}

// Space leaping builds its bitmap over the box: still bit-identical.
TEST(ActiveSubVolumeCycle, WithSpaceLeapingEqualsFunctional) {
  const auto& [lo, hi] = kBoxes[1];
  const Scene s = default_scene(base({box(lo, hi), "shading.enabled=false"}));
  const CycleRun r =
      run_cycle(s, sequencer::ChipConfig::load("", {"space_leaping.block=8"}), quiet(), {});
  EXPECT_EQ(r.result.digest, render_functional(s, {}).digest);
}

// The fault the cycle check exists for: the chip's base one voxel off along x.
TEST(ActiveSubVolumeCycle, ABaseOffByOneVoxelIsCaught) {
  const auto& [lo, hi] = kBoxes[1];  // hi x = 26: the shifted box is still in the volume
  const Scene s = default_scene(base({box(lo, hi), "border={mode: value, value: 90}"}));
  sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {});
  cfg.faults.subvolume_base_x = true;
  const CycleRun r = run_cycle(s, cfg, quiet(), {});
  EXPECT_NE(r.result.digest, render_functional(s, {}).digest);
}

// The bit-true case phantom_active_subvolume_depth (a box inside a depth slab, D0 written):
// the chip's base off by a voxel, or its depth write-back one pixel off or missing a burst,
// changes the digest the regression loops check (image and written codes).
TEST(ActiveSubVolumeCycle, TheDepthCaseCatchesBoxAndWriteBackFaults) {
  const std::filesystem::path dir = std::filesystem::path(VPSIM_SOURCE_ROOT) / "testbench" /
                                    "regress_bittrue" / "phantom_active_subvolume_depth";
  const Scene s = load_scene(dir / "scene.yaml");
  const uint64_t good = render_functional(s, {}).digest;
  EXPECT_EQ(run_cycle(s, sequencer::ChipConfig::load("", {}), quiet(), {}).result.digest, good);
  for (int f = 0; f < 3; ++f) {
    sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {});
    (f == 0   ? cfg.faults.subvolume_base_x
     : f == 1 ? cfg.faults.depth_write_shift
              : cfg.faults.depth_write_drop) = true;
    EXPECT_NE(run_cycle(s, cfg, quiet(), {}).result.digest, good) << "fault " << f;
  }
}

std::string refusal(const std::vector<std::string>& o) {
  try {
    (void)default_scene(base(o));
  } catch (const Error& e) {
    return e.code() + ": " + e.what();
  }
  return "accepted";
}

TEST(ActiveSubVolume, ImpossibleBoxesAreRefusedNamingTheKeyAndTheRange) {
  const std::vector<std::string> bad = {
      box({4, 4, 4}, {3, 10, 10}),                          // reversed (empty) along x
      box({0, 0, 0}, {31, 32, 31}),                         // outside the volume along y
      box({-1, 0, 0}, {10, 10, 10}),                        // negative
      box({40, 0, 0}, {41, 10, 10}),                        // both beyond the volume
      "active_subvolume={lo: [0, 0], hi: [1, 1, 1]}",       // two coordinates
      "active_subvolume={lo: [0.5, 0, 0], hi: [9, 9, 9]}",  // not a voxel index
      "active_subvolume={lo: [0, 0, 0]}",                   // no hi
      "active_subvolume={lo: [0, 0, 0], hi: [9, 9, 9], size: [1, 1, 1]}"};  // unknown key
  for (const std::string& o : bad) {
    const std::string m = refusal({o});
    EXPECT_NE(m, "accepted") << o;
    EXPECT_NE(m.find("active_subvolume"), std::string::npos) << o << " -> " << m;
    EXPECT_TRUE(m.starts_with("BadValue") || m.starts_with("UnknownKey")) << o << " -> " << m;
  }
  // The range is in the message.
  EXPECT_NE(refusal({box({0, 0, 0}, {31, 32, 31})}).find("31"), std::string::npos);
  // A one-voxel box and the whole volume are accepted.
  EXPECT_EQ(refusal({box({5, 6, 7}, {5, 6, 7})}), "accepted");
  EXPECT_EQ(refusal({box({0, 0, 0}, {31, 31, 31})}), "accepted");
}

}  // namespace
}  // namespace vpsim
