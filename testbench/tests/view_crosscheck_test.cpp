// The host-side view setup (sequencer/host) and the golden's own factorisation
// (testbench/golden) are written independently from the paper; on the same scenes they must
// choose the same permutation and the same slices, and agree on every stepping increment.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <fmt/format.h>

#include "sequencer/host/view_setup.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"

using namespace vpsim;

namespace {

const char* kScene = R"(name: cross
volume:
  phantom: {kind: gaussians, size: [40, 36, 30], spacing: [1.0, 1.2, 2.5]}
camera:
  image: [128, 96]
classification:
  table:
    size: 256
    points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]
)";

// Relative agreement: both are double-precision evaluations of the same closed forms, through
// different operation orders (explicit R⁻¹ entries vs. a matrix inverse), so they agree to a
// few ulps of the largest magnitude involved; 1e-10 leaves four orders of margin.
void expect_close(double a, double b, double scale, const char* what) {
  EXPECT_LE(std::abs(a - b), 1e-10 * std::max(1.0, scale)) << what << ": " << a << " vs " << b;
}

}  // namespace

TEST(ViewCrossCheck, HostSetupMatchesGoldenFactorisation) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> angle(-180.0, 180.0);
  std::uniform_real_distribution<double> zs(0.5, 8.0);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    std::vector<std::string> ov = {fmt::format("camera.azimuth={}", angle(rng)),
                                   fmt::format("camera.elevation={}", angle(rng) / 2),
                                   fmt::format("camera.roll={}", angle(rng)),
                                   fmt::format("z_sampling={}", zs(rng))};
    if (i < 24) {  // exact axis-aligned and tie views first
      ov[0] = fmt::format("camera.azimuth={}", 45 * (i % 8));
      ov[1] = fmt::format("camera.elevation={}", 90 * (i / 8) - 90);
      ov[2] = "camera.roll=0";
    }
    const Scene s = parse_scene(kScene, "cross", ".", ov);
    SCOPED_TRACE(fmt::format("view {}: {} {} {}", i, ov[0], ov[1], ov[2]));
    const ViewSetup h = derive_view(s);
    const golden::ViewSetup g = golden::make_view_setup(s);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(h.axis[k], g.axis[k]);
    EXPECT_EQ(h.flip[2], g.flip_z);
    EXPECT_EQ(h.last_slice, g.slices);
    const double scale = 40.0;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        expect_close(h.resample_inv[c][r], g.r_inv[c][r], scale, "R^-1");
        expect_close(h.resample[c][r], g.r[c][r], scale, "R");
      }
    expect_close(h.depth0, g.depth0, 1.0, "depth0");
    expect_close(h.dD_zs, g.dDzs, 1.0, "dDz_s");
    expect_close(h.sample_spacing_object, g.sample_spacing, 1.0, "sample spacing");
    ++checked;
  }
  EXPECT_EQ(checked, 200);
}
