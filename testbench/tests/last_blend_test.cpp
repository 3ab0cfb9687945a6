// The last blend (sim/scene.h LastBlend; docs/scene.md "Last blend", docs/datapath.md row 28d):
// every mode against its closed form on a uniform volume and back layer (golden exactly,
// functional within the derived rounding bound), against the golden within the composite
// budget plus the row's derived extra on a shaded phantom at an oblique view, the chip bit for
// bit with the functional tier over a few architectural configurations, and the refusals.
// Faults injected to show the tests fail: the unweighted modes blended as the weighted ones in
// pipelines::last_blend (ClosedForm, Budget, fail; the chip follows the same function, so
// Cycle keeps passing), the golden's back-to-front weight 1 − A_b taken as 1 − A (ClosedForm
// and Budget fail), the pixel writer blending front to back whatever LAST_BLEND_MODE holds
// (Cycle fails in every other mode).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

constexpr LastBlend kModes[] = {LastBlend::FrontToBack, LastBlend::FrontToBackUnweighted,
                                LastBlend::BackToFront, LastBlend::BackToFrontUnweighted,
                                LastBlend::Replace,     LastBlend::None};

// A back layer over the image: alpha 0, ¼, ½, ¾, 1 by pixel, colour (0.2, 0.5, 0.9)·A_b·k
// with k = 1 (premultiplied, the pre-weighted modes' layer) or ¼ (a dim layer, for the budget).
std::vector<double> back_layer(const Scene& s, double k) {
  const std::size_t np = static_cast<std::size_t>(s.camera.width) * s.camera.height;
  std::vector<double> b(4 * np);
  for (std::size_t i = 0; i < np; ++i) {
    const double ab = 0.25 * double(i % 5);
    const double c[3] = {0.2, 0.5, 0.9};
    for (int j = 0; j < 3; ++j) b[4 * i + j] = k * c[j] * ab;
    b[4 * i + 3] = ab;
  }
  return b;
}

// A 16³ volume of one value seen along z, 8² pixels of one voxel each (every ray crosses the
// 16 slices), unshaded, no ERT or opacity correction, a white table of constant alpha a12.
Scene uniform_scene(int a12) {
  const double a = a12 / 4095.0;
  Scene s =
      default_scene({"volume.phantom.size=[16,16,16]", "camera.image=[8,8]", "camera.azimuth=0",
                     "camera.elevation=0", "camera.extent=4", "z_sampling=1", "shading.enabled=false",
                     "early_ray_termination.enabled=false", "opacity_correction.enabled=false",
                     "classification.table.points=[[0,1,1,1," + std::to_string(a) + "],[1,1,1,1," +
                         std::to_string(a) + "]]"});
  auto v = std::make_shared<Volume>(*s.volume);
  std::fill(v->words.begin(), v->words.end(), uint16_t{200});
  s.volume = v;
  s.depth.colour_back = back_layer(s, 1.0);
  return s;
}

// The closed forms of docs/scene.md's table for a ray result (C, C, C, A) (white: C = A).
void closed_form(double out[4], double a, const double* b, LastBlend m) {
  for (int k = 0; k < 4; ++k) {
    const double c = a;  // the ray's colour and alpha are equal (white table)
    const double ck = b[k], ab = b[3];
    switch (m) {
      case LastBlend::FrontToBack:
        out[k] = c + (1 - a) * ck;
        break;
      case LastBlend::FrontToBackUnweighted:
        out[k] = c + (1 - a) * (k < 3 ? ab * ck : ab);
        break;
      case LastBlend::BackToFront:
        out[k] = ck + (1 - ab) * c;
        break;
      case LastBlend::BackToFrontUnweighted:
        out[k] = (k < 3 ? ab * ck : ab) + (1 - ab) * c;
        break;
      case LastBlend::Replace:
        out[k] = ck;
        break;
      case LastBlend::None:
        out[k] = c;
        break;
    }
  }
}

// The ray result is A = 1 − (1 − α)^16 (α = a12/4095) in every channel. Functional tolerance,
// derived: the alpha code's expansion to U1.16 (≤ 2^-17, carried by t ≤ 1) and each step's RHE
// (≤ 2^-17) give the ray e_A = e_C ≤ 16·2^-16 (the colour is A exactly: white, weight·1.0);
// the last blend adds at most C_b·e_A + 2·2^-16 (row 28d; C_b ≤ 1) and the layer's RHE; with
// exact output no output rounding: within 16·2^-16·2 + 2·2^-16 = 34·2^-16.
TEST(LastBlend, UniformBackLayerMatchesTheClosedForm) {
  const int a12 = 205;
  const double ray = 1.0 - std::pow(1.0 - a12 / 4095.0, 16);
  const double tol = 34 * std::ldexp(1.0, -16);
  pipelines::DatapathConfig cfg;
  cfg.exact_output = true;
  for (LastBlend m : kModes) {
    Scene s = uniform_scene(a12);
    s.depth.last_blend = m;
    const Image g = render_golden(s);
    const FunctionalResult f = render_functional(s, cfg);
    double worst = 0.0;
    for (std::size_t i = 0; i < g.rgba.size() / 4; ++i) {
      double want[4];
      closed_form(want, ray, &s.depth.colour_back[4 * i], m);
      for (int k = 0; k < 4; ++k) {
        EXPECT_NEAR(g.rgba[4 * i + k], want[k], 1e-12) << to_string(m) << " pixel " << i;
        EXPECT_NEAR(f.image.rgba[4 * i + k], want[k], tol) << to_string(m) << " pixel " << i;
        worst = std::max(worst, std::abs(f.image.rgba[4 * i + k] - want[k]));
      }
    }
    std::printf("[ figures  ] %s: functional max |error| %.2f·2^-16\n", to_string(m).c_str(),
                std::ldexp(worst, 16));
  }
}

// A shaded 32³ phantom at an oblique view, 32² pixels, a dim back layer (colour ≤ ¼). The
// budget, derived (docs/datapath.md "Last blend (row 28d)"): the composite budget of the ray
// (every channel ≤ 4 LSB, RMSE ≤ 0.35 LSB) plus the last blend's extra, at most max(C_b) = ¼ of
// the alpha error (4 LSB, RMSE 0.35) and 2·2^-16 = 0.008 LSB: every channel ≤ 5.008 LSB, RMSE
// ≤ 0.446 LSB. Replace gives the layer itself: the output's ½ LSB plus 2^-17 (0.002 LSB).
TEST(LastBlend, EveryModeIsWithinTheBudgetOfTheGolden) {
  for (LastBlend m : kModes) {
    Scene s = default_scene({"volume.phantom.size=[32,32,32]", "camera.image=[32,32]",
                             "camera.azimuth=30", "camera.elevation=20"});
    s.depth.colour_back = back_layer(s, 0.25);
    s.depth.last_blend = m;
    const ErrorStats e = compare_images(render_functional(s, {}).image, render_golden(s), 8, false);
    std::printf("[ figures  ] %s: max %.3f LSB, rmse %.4f LSB\n", to_string(m).c_str(), e.max_lsb,
                e.rmse);
    const bool replace = m == LastBlend::Replace;
    EXPECT_LE(e.max_lsb, replace ? 0.502 : 4.0 + 1.0 + 0.008) << to_string(m);
    EXPECT_LE(e.rmse, replace ? 0.502 : 0.35 + 0.0875 + 0.008) << to_string(m);
  }
}

// The chip (LAST_BLEND_MODE carried by the command stream, the pixel writer's last blend)
// against the functional tier bit for bit in every mode, on the default chip, one pipeline
// with 16² sections and closed rows, and eight pipelines on sixteen channels with 16²
// sections; an oblique shaded phantom, 16² pixels, so the modes' results differ.
TEST(LastBlend, CycleIsFunctionalBitForBitInEveryMode) {
  const std::vector<std::vector<std::string>> configs = {
      {},
      {"pipelines=1", "section.width=16", "section.height=16", "memory.row_policy=closed"},
      {"pipelines=8", "memory.channels=16", "section.width=16", "section.height=16"}};
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  std::vector<std::uint64_t> digests;
  for (LastBlend m : kModes) {
    Scene s = default_scene({"volume.phantom.size=[16,16,16]", "camera.image=[16,16]",
                             "camera.azimuth=30", "camera.elevation=20"});
    s.depth.colour_back = back_layer(s, 1.0);
    s.depth.last_blend = m;
    const FunctionalResult f = render_functional(s, {});
    for (std::uint64_t d : digests) EXPECT_NE(f.digest, d) << to_string(m);
    digests.push_back(f.digest);
    for (const auto& o : configs) {
      const CycleRun r = run_cycle(s, sequencer::ChipConfig::load("", o), quiet, {});
      EXPECT_EQ(digest_hex(r.result.digest), digest_hex(f.digest))
          << to_string(m) << " " << (o.empty() ? "defaults" : o[0]);
    }
  }
}

// Refusals: an unknown name (scene file), a value outside the six (golden and functional), the
// key with embedded geometry; without colour_back the mode changes nothing.
TEST(LastBlend, BadValuesAreRefusedByNameAndNoBackLayerIsHarmless) {
  const std::vector<std::string> base = {"volume.phantom.size=[8,8,8]", "camera.image=[8,8]"};
  auto with = [&](const std::string& o) {
    std::vector<std::string> v = base;
    v.push_back(o);
    return v;
  };
  test::expect_error("BadValue", {"last_blend", "sideways", "back_to_front_unweighted"},
                     [&] { (void)default_scene(with("last_blend=sideways")); });
  Scene s = default_scene(base);
  s.depth.colour_back.assign(4 * 64, 0.5);
  s.depth.last_blend = static_cast<LastBlend>(6);
  test::expect_error("BadColourLayer", {"last_blend", "value 6", "0..5"},
                     [&] { (void)render_functional(s, {}); });
  test::expect_error("BadColourLayer", {"last_blend", "value 6"}, [&] { (void)render_golden(s); });
  test::expect_error("ConflictingKeys", {"last_blend", "geometry"}, [&] {
    (void)default_scene({"volume.phantom.size=[8,8,8]", "camera.image=[8,8]",
                         "geometry_layers=[{file: a.exr}]", "last_blend=replace"});
  });
  const std::uint64_t plain = render_functional(default_scene(base), {}).digest;
  for (LastBlend m : kModes) {
    Scene t = default_scene(base);
    t.depth.last_blend = m;
    EXPECT_EQ(render_functional(t, {}).digest, plain) << to_string(m);
  }
}

}  // namespace
}  // namespace vpsim
