// Crop algebra and cut planes (docs/scene.md "Crop", "Cut planes"; docs/datapath.md "Crop and
// cut planes") in the three tiers: the presets' truth tables against their definitions, the
// functional image against the golden computed in double from the scene, the cycle-accurate
// chip bit-identical to the functional model, the Sequencer's geometry-based space leaping
// over what the crop excludes and over cut-plane weight 0, and the refusals of values the
// registers cannot hold. Fault injected: the planner leaving out one sample of weight > 0 per
// shortened row (ChipFaults::cut_leap_one_more: TheSequencerLeapsOverCutPlaneWeightZero checks
// that it changes the image).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "pipelines/cut_plane.h"
#include "pipelines/dda.h"
#include "sequencer/chip.h"
#include "sequencer/host/datapath_setup.h"
#include "sequencer/sample_geometry.h"
#include "sequencer/section_plan.h"
#include "sim/error.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/exact_view.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

const char* const kPresets[] = {"sub_volume",          "cross",          "fence",
                                "inverted_sub_volume", "inverted_cross", "inverted_fence"};

// A preset's inside test by its definition: how many of the three slabs hold the sample.
bool by_definition(const std::string& preset, int slabs_in) {
  const bool inverted = preset.starts_with("inverted_");
  const std::string base = inverted ? preset.substr(9) : preset;
  const int need = base == "sub_volume" ? 3 : base == "cross" ? 2 : 1;
  return (slabs_in >= need) != inverted;
}

// The small scene of these tests: a 32³ phantom, composite unshaded.
std::vector<std::string> base(const std::vector<std::string>& more) {
  std::vector<std::string> o = {"volume.phantom.size=[32,32,32]", "camera.image=[48,48]",
                                "shading.enabled=false", "early_ray_termination.enabled=false"};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

TEST(CropFunction, EveryPresetsTruthTableIsItsDefinition) {
  for (const char* p : kPresets) {
    const Scene s = default_scene(
        base({std::string("crop.preset=") + p, "crop.lo=[8,8,8]", "crop.hi=[20,20,20]"}));
    const sequencer::DatapathSetup d = sequencer::make_datapath_setup(s, {});
    for (int e = 0; e < 8; ++e) {
      const int n = (e & 1) + ((e >> 1) & 1) + ((e >> 2) & 1);
      EXPECT_EQ(((d.crop_function >> e) & 1) != 0, by_definition(p, n)) << p << " entry " << e;
    }
  }
  // Custom: slab x inverted, AND AND = (not X) and Y and Z.
  const Scene c = default_scene(base({"crop.preset=custom", "crop.invert_x=true"}));
  EXPECT_EQ(sequencer::make_datapath_setup(c, {}).crop_function, 0x40);
}

// A view whose sample positions are exact in the DDA registers (axis-aligned, one sample per
// voxel, pixel centres on voxel centres): both tiers test the same positions, so a slab test
// cannot differ between them. Budget: the documented composite budget (docs/datapath.md,
// "Image-level budget": every channel <= 4 LSB, RMSE <= 0.35 LSB), since cropping adds no
// error source when the positions are exact.
std::vector<std::string> exact_view(const std::vector<std::string>& more) {
  std::vector<std::string> o = {"shading.enabled=false"};
  o.insert(o.end(), more.begin(), more.end());
  return test::exact_view(o);
}

struct Figures {
  double max = 0.0, rmse = 0.0;
};
Figures against_golden(const Scene& s, const FunctionalResult& f) {
  const ErrorStats e = compare_images(f.image, render_golden(s), 8, false);
  return {e.max_lsb, e.rmse};
}

TEST(CropFunction, EveryPresetAgainstTheGoldenWithinTheCompositeBudget) {
  const std::vector<std::string> slabs = {"crop.lo=[6,9,5]", "crop.hi=[21,24,18]"};
  const Scene plain = default_scene(exact_view({}));
  // The precondition of the derivation: the DDA registers hold the view exactly.
  ASSERT_TRUE(test::exact_registers(plain));
  const FunctionalResult none = render_functional(plain, {});
  std::vector<std::uint64_t> digests;
  for (const char* p : kPresets) {
    std::vector<std::string> o = slabs;
    o.push_back(std::string("crop.preset=") + p);
    const Scene s = default_scene(exact_view(o));
    const FunctionalResult f = render_functional(s, {});
    const Figures e = against_golden(s, f);
    std::printf("[ figures  ] %s: max %.3f LSB, rmse %.4f LSB\n", p, e.max, e.rmse);
    EXPECT_LE(e.max, 4.0) << p;
    EXPECT_LE(e.rmse, 0.35) << p;
    // The crop changes the image, and each preset differently.
    EXPECT_NE(f.digest, none.digest) << p;
    for (std::uint64_t other : digests) EXPECT_NE(f.digest, other) << p;
    digests.push_back(f.digest);
  }
}

// Cut planes with falloff at an oblique view: the weight is continuous in the position, so
// the tiers differ only by the registers' rounding. Derivation: the unit normal's components
// are rounded to 2^-21, the distance and positions to 2^-21 voxel plus the DDA drift
// ((1 + x_s + y_s + z_s)·2^-21 ≤ 2^-14 here), so |Δs| ≤ 3·2^-21·48 + 2^-20 + 2^-14 < 1.4e-4
// voxel; with falloff f ≥ 2 voxels the weight moves by < 1.4e-4 / 2 + 2^-17 < 8e-5 per
// sample, and a ray of ≤ 64 samples accumulates < 64 · 8e-5 = 0.005 of alpha = 1.3 LSB. The
// budget is the composite budget plus that: 5.3 LSB max, RMSE 0.35 + 1.3.
TEST(CutPlane, FalloffAgainstTheGoldenWithinTheDerivedBudget) {
  const std::vector<std::vector<std::string>> cases = {
      {"cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 4, falloff: 3}]"},
      {"cut_planes=[{plane: [0.2, -1, 0.4, 15], thickness: 2, falloff: 2, keep: outside}]"},
      {"cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 20, falloff: 3}, "
       "{plane: [0, 1, 1, -30], thickness: 12, falloff: 5, keep: outside}]"}};
  const FunctionalResult none = render_functional(default_scene(base({"camera.azimuth=30"})), {});
  for (const auto& c : cases) {
    std::vector<std::string> o = {"camera.azimuth=30", "camera.elevation=20"};
    o.insert(o.end(), c.begin(), c.end());
    const Scene s = default_scene(base(o));
    const FunctionalResult f = render_functional(s, {});
    const Figures e = against_golden(s, f);
    std::printf("[ figures  ] %s: max %.3f LSB, rmse %.4f LSB\n", c[0].c_str(), e.max, e.rmse);
    EXPECT_LE(e.max, 5.3) << c[0];
    EXPECT_LE(e.rmse, 1.65) << c[0];
    EXPECT_NE(f.digest, none.digest) << c[0];
  }
}

TEST(CutPlane, WeightRampsOverTheFalloffAndKeepOutsideIsItsComplement) {
  pipelines::CutPlaneRegisters c;
  const int pf = 20, f = 16;
  const std::int64_t one = std::int64_t{1} << f, v = std::int64_t{1} << pf;
  c.n[2] = std::int64_t{1} << pipelines::CutPlaneRegisters::kNormalFrac;  // plane z = 0
  c.t = 2 * v;                                                            // slab 0 <= z <= 2
  c.r = pipelines::register_code(1.0 / 4.0, pipelines::CutPlaneRegisters::kInvFalloffFrac);
  auto w = [&](double z) { return pipelines::cut_weight(c, std::int64_t(z * v), pf, f); };
  EXPECT_EQ(w(0.0), one);
  EXPECT_EQ(w(2.0), one);
  EXPECT_EQ(w(3.0), one * 3 / 4);  // 1 voxel into a 4-voxel falloff
  EXPECT_EQ(w(-2.0), one / 2);
  EXPECT_EQ(w(6.0), 0);
  EXPECT_EQ(w(-100.0), 0);
  c.keep_inside = false;
  EXPECT_EQ(w(1.0), 0);
  EXPECT_EQ(w(3.0), one / 4);
  EXPECT_EQ(w(7.0), one);
  c.r = 0;  // no falloff: a hard edge
  c.keep_inside = true;
  EXPECT_EQ(w(2.0), one);
  EXPECT_EQ(w(2.0 + 1.0 / 1024), 0);
}

// The new regression scenes of testbench/regress_bittrue, and cut planes in every blend mode:
// the chip ≡ the functional model over the architectural configurations.
TEST(CutCropCycle, ChipIsBitIdenticalToFunctional) {
  for (const char* c :
       {"phantom_cross_crop", "phantom_fence_inverted_cut", "ct_head_oblique_cut"}) {
    const auto dir = test::source_root() / "testbench" / "regress_bittrue" / c;
    Scene s;
    try {
      s = load_scene(dir / "scene.yaml");
    } catch (const Error& e) {
      if (test::in_ci()) throw;
      GTEST_SKIP() << "data missing: " << e.what();
    }
    cycle_check::check_scene(s);
  }
  for (const char* mode : {"back_to_front", "mip", "minip", "sum_and_count"})
    cycle_check::check_scene(default_scene(
        base({std::string("blend.mode=") + mode, "crop.preset=inverted_cross", "crop.lo=[4,6,8]",
              "crop.hi=[24,22,20]",
              "cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 6, falloff: 2}]"})));
}

// Geometry-based space leaping (paper §6): the chip does not visit positions the crop
// excludes. Counted: positions leaped (chip.samples.skipped_leap) and processed samples; the
// crop keeps fewer than half of the volume's positions here, so the chip processes fewer
// samples in fewer cycles, and every position is either processed or leaped.
TEST(CutCropCycle, TheSequencerLeapsOverWhatTheCropExcludes) {
  const Scene plain = default_scene(base({"camera.azimuth=25", "camera.elevation=15"}));
  const Scene cropped =
      default_scene(base({"camera.azimuth=25", "camera.elevation=15", "crop.preset=cross",
                          "crop.lo=[12,12,12]", "crop.hi=[19,19,19]"}));
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {});
  const CycleRun a = run_cycle(plain, cfg, quiet, {});
  const CycleRun b = run_cycle(cropped, cfg, quiet, {});
  std::printf(
      "[ figures  ] plain: %llu samples, %llu leaped, %llu cycles; cross: %llu samples, "
      "%llu leaped, %llu cycles\n",
      (unsigned long long)a.report.samples, (unsigned long long)a.report.skipped_leap,
      (unsigned long long)a.report.cycles, (unsigned long long)b.report.samples,
      (unsigned long long)b.report.skipped_leap, (unsigned long long)b.report.cycles);
  EXPECT_EQ(b.report.samples, render_functional(cropped, {}).stats.samples);
  EXPECT_LT(2 * b.report.samples, a.report.samples);
  EXPECT_GT(b.report.skipped_leap, a.report.skipped_leap + a.report.samples / 2);
  EXPECT_LT(b.report.cycles, a.report.cycles);
  EXPECT_EQ(b.report.samples + b.report.skipped_ert + b.report.skipped_leap, b.report.positions);
  // The row spans the Sequencer visits are exactly the positions the crop function keeps.
  const sequencer::DatapathSetup d = sequencer::make_datapath_setup(cropped, {});
  const sequencer::SampleGeometry g(d);
  for (int zs = 0; zs < g.slices(); zs += 3)
    for (int ys = 0; ys <= g.height(); ++ys) {
      const sequencer::RowSpans sp = g.row_spans(zs, ys, 0, g.width());
      int k = 0;
      for (int xs = 0; xs <= g.width(); ++xs) {
        const std::int64_t xv = g.xv(xs, ys, zs), yv = g.yv(xs, ys, zs);
        const bool in = xv >= d.xlo && xv <= d.xhi && yv >= d.ylo && yv <= d.yhi &&
                        d.inside_crop(xv, yv, g.zv(zs));
        while (k < sp.n && sp.span[k].last < xs) ++k;
        const bool listed = k < sp.n && sp.span[k].first <= xs;
        ASSERT_EQ(in, listed) << "slice " << zs << " row " << ys << " column " << xs;
      }
    }
}

// The planner's cut-plane bound (sequencer::cut_plane_keep) against every sample: on a 32³
// oblique view, every inside sample of a row outside the part it keeps has product weight 0
// (pipelines::cut_weight at its DDA position, the chip's own arithmetic), so leaving them out
// changes nothing; and with one plane the bound is tight: the first and last kept samples have
// weight > 0. Cases: a hard-edged thin slab, a falloff, keep outside, two planes.
TEST(CutPlaneLeap, TheBoundLeavesOutOnlyWeightZeroAndIsTightForOnePlane) {
  const std::vector<std::pair<std::string, bool>> cases = {
      {"cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 2}]", true},
      {"cut_planes=[{plane: [0.2, -1, 0.4, 15], thickness: 3, falloff: 4}]", true},
      {"cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 30, keep: outside}]", true},
      {"cut_planes=[{plane: [0.2, -1, 0.4, 15], thickness: 2, falloff: 2, keep: outside}]", true},
      {"cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 6, falloff: 3}, "
       "{plane: [0, 1, 1, -30], thickness: 12, keep: outside}]",
       false}};
  for (const auto& [c, one_plane] : cases) {
    const Scene scene =
        default_scene(base({"camera.azimuth=25", "camera.elevation=15", c}));
    const sequencer::DatapathSetup d = sequencer::make_datapath_setup(scene, {});
    const sequencer::SampleGeometry g(d);
    std::uint64_t inside = 0, left_out = 0;
    for (int zs = 0; zs < g.slices(); ++zs)
      for (int ys = 0; ys <= g.height(); ++ys) {
        const sequencer::RowSpan sp = g.row_span(zs, ys, 0, g.width());
        if (sp.empty()) continue;
        const sequencer::RowSpan k = sequencer::cut_plane_keep(g, d, zs, ys, sp);
        auto w = [&](int xs) { return d.cut_weight(g.xv(xs, ys, zs), g.yv(xs, ys, zs), g.zv(zs)); };
        inside += std::uint64_t(sp.size());
        for (int xs = sp.first; xs <= sp.last; ++xs) {
          if (!k.empty() && xs >= k.first && xs <= k.last) continue;
          ++left_out;
          ASSERT_EQ(w(xs), 0) << c << ": slice " << zs << " row " << ys << " column " << xs;
        }
        if (one_plane && !k.empty()) {
          EXPECT_GT(w(k.first), 0) << c << ": slice " << zs << " row " << ys;
          EXPECT_GT(w(k.last), 0) << c << ": slice " << zs << " row " << ys;
        }
      }
    std::printf("[ figures  ] %s: %llu of %llu inside samples left out\n", c.c_str(),
                (unsigned long long)left_out, (unsigned long long)inside);
    EXPECT_GT(left_out, 0u) << c << ": the case must leave samples out";
  }
}

// Cut-plane leaping in the chip: a thin oblique slab (an MPR, hard edges) keeps few samples,
// and the Sequencer leaves out the rest (row ends, whole rows and slices): fewer cycles and
// fewer voxel bursts than the same chip with the leap switched off (ChipFaults::cut_leap_off,
// every weight-0 sample stepped and dropped), both bit-identical to the
// functional tier with the same processed and skipped counts. Leaving out one sample more at
// each shortened row (ChipFaults::cut_leap_one_more, a sample of weight > 0) changes the image.
TEST(CutCropCycle, TheSequencerLeapsOverCutPlaneWeightZero) {
  const Scene s = default_scene(base({"camera.azimuth=25", "camera.elevation=15",
                                      "cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 2}]"}));
  const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {});
  sequencer::ChipConfig off = cfg;
  off.faults.cut_leap_off = true;
  const FunctionalResult f = render_functional(s, {});
  sequencer::Chip a(s, cfg, pipelines::DatapathConfig{});
  sequencer::Chip b(s, off, pipelines::DatapathConfig{});
  const sequencer::FrameReport ra = a.run(), rb = b.run();
  auto v = [](const sequencer::Chip& c, const char* k) {
    return c.stats().value(c.frame_stats(), k);
  };
  const std::uint64_t left_out = v(a, "chip.leap.cut_plane_positions");
  std::printf(
      "[ figures  ] leap: %llu cycles, %llu bursts, %llu of %llu samples left out; off: %llu "
      "cycles, %llu bursts\n",
      (unsigned long long)ra.cycles, (unsigned long long)v(a, "chip.voxel_stepper.bursts"),
      (unsigned long long)left_out, (unsigned long long)ra.samples,
      (unsigned long long)rb.cycles, (unsigned long long)v(b, "chip.voxel_stepper.bursts"));
  for (const sequencer::Chip* c : {&a, &b}) EXPECT_EQ(c->image().codes, f.codes);
  for (const sequencer::FrameReport* r : {&ra, &rb}) {
    EXPECT_EQ(r->samples, f.stats.samples);
    EXPECT_EQ(r->skipped_ert, f.stats.samples_skipped_ert);
    EXPECT_EQ(r->samples + r->skipped_ert + r->skipped_leap, r->positions);
  }
  EXPECT_GT(2 * left_out, ra.samples);  // most inside positions are left out
  EXPECT_EQ(v(a, "chip.leap.samples_skipped"), left_out);  // every one for its weight 0
  EXPECT_EQ(a.stats().formula_value(a.frame_stats(), "chip.leap.cut_plane_planned_positions"),
            double(left_out));
  EXPECT_LT(ra.cycles, rb.cycles);
  EXPECT_LT(v(a, "chip.voxel_stepper.bursts"), v(b, "chip.voxel_stepper.bursts"));
  EXPECT_LT(v(a, "chip.zinterp.voxels"), v(b, "chip.zinterp.voxels"));
  EXPECT_FALSE(b.stats().has("chip.leap.cut_plane_positions"));
  // Through the command stream too (the chip built from the configuration alone).
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  EXPECT_EQ(digest_hex(run_cycle(s, cfg, quiet, {}).result.digest), digest_hex(f.digest));
  sequencer::ChipConfig more = cfg;
  more.faults.cut_leap_one_more = true;
  sequencer::Chip m(s, more, pipelines::DatapathConfig{});
  m.run();
  EXPECT_NE(m.image().codes, f.codes);
}

// MIP and MinIP give the kept sample's colour premultiplied by its alpha, as the composite
// modes do: with a white table, a ray whose kept alpha is 0 (around the object) is transparent
// black, not white, in every tier; and no colour channel exceeds alpha.
TEST(MipColour, IsPremultipliedByAlphaInEveryTier) {
  for (const char* mode : {"mip", "minip"}) {
    const Scene s = default_scene(base({std::string("blend.mode=") + mode,
                                        "classification.table.points=[[0,1,1,1,0],[1,1,1,1,1]]"}));
    const FunctionalResult f = render_functional(s, {});
    const Image g = render_golden(s);
    CycleOptions quiet;
    quiet.quiet = true;
    quiet.progress = false;
    const CycleRun c = run_cycle(s, sequencer::ChipConfig::load("", {}), quiet, {});
    EXPECT_EQ(c.result.digest, f.digest) << mode;
    int transparent = 0;
    for (std::size_t i = 0; i < f.codes.size() / 5; ++i) {
      const std::uint64_t a = f.codes[5 * i + 3];
      for (int k = 0; k < 3; ++k) {
        // RHE of c·a then RHU to 8 bits: at most one code above alpha's (c = 1.0 here).
        EXPECT_LE(f.codes[5 * i + std::size_t(k)], a + 1) << mode << " pixel " << i;
        EXPECT_LE(g.rgba[4 * i + std::size_t(k)], g.rgba[4 * i + 3] + 1e-12) << mode;
      }
      if (a == 0) {
        ++transparent;
        for (int k = 0; k < 3; ++k) EXPECT_EQ(f.codes[5 * i + std::size_t(k)], 0u) << mode;
      }
    }
    EXPECT_GT(transparent, 0) << mode << ": the test needs rays of kept alpha 0";
  }
}

TEST(CutCropErrors, ValuesTheRegistersCannotHoldAreRefusedByName) {
  auto code = [](const std::vector<std::string>& o) -> std::string {
    try {
      const Scene s = default_scene(base(o));
      (void)sequencer::make_datapath_setup(s, {});
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("cut_planes"), std::string::npos) << e.what();
      return e.code();
    }
    return "";
  };
  const std::string p = "{plane: [1, 0, 0, -5]}";
  EXPECT_EQ(code({"cut_planes=[" + p + "," + p + "," + p + "," + p + "," + p + "]"}),
            "TooManyCutPlanes");
  EXPECT_EQ(code({"cut_planes=[{plane: [0, 0, 0, 1]}]"}), "BadValue");
  EXPECT_EQ(code({"cut_planes=[{plane: [1, 0, 0, 1], falloff: 300}]"}), "BadValue");
  EXPECT_EQ(code({"cut_planes=[{plane: [1, 0, 0, 1], falloff: 0.001}]"}), "BadValue");
  EXPECT_EQ(code({"cut_planes=[{plane: [1, 0, 0, 1], thickness: -1}]"}), "BadValue");
  EXPECT_EQ(code({"cut_planes=[{plane: [1, 0, 0, 1000]}]"}), "BadValue");
  EXPECT_EQ(code({"cut_planes=[{plane: [1, 0, 0, 1], colour: 3}]"}), "UnknownKey");
  EXPECT_THROW(default_scene(base({"crop.preset=cross", "crop.invert_x=true"})), Error);
  EXPECT_THROW(default_scene(base({"crop.preset=diagonal"})), Error);
}

}  // namespace
}  // namespace vpsim
