// The two golden renderers agree on the real volumes of ../shared/data.
//
// Shear-image order (DDA through R⁻¹, z- then bilinear interpolation) and full image order
// (ray from the inverse transform, trilinear at each slice intersection) sample the same
// points; positions differ only by double rounding (≈1e-13 voxel after a few hundred DDA
// steps), so every pixel and channel agrees to 1e-9 relative: |a − b| ≤ 1e-9·max(1, |a|, |b|).
// The bound is the project's stated golden agreement (ARCHITECTURE §3); the worst case seen
// is printed so the margin is visible.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "test_support.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"

using namespace vpsim;

namespace {

struct Case {
  const char* name;
  int image;                       // image side for this test (smaller than the scene's)
  std::vector<std::string> views;  // orbit overrides, one render pair each
};

// Test names in ctest listings show the dataset, not the bytes of the parameter.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

double worst_seen = 0.0;

void compare_pair(const Case& c, const std::string& view) {
  const auto file = vpsim::test::source_root() / "testbench" / "regress" / c.name / "scene.yaml";
  std::vector<std::string> ov = {fmt::format("camera.image=[{}, {}]", c.image, c.image)};
  std::size_t start = 0;
  while (start < view.size()) {  // "azimuth=..;elevation=.."
    auto end = view.find(';', start);
    if (end == std::string::npos) end = view.size();
    ov.push_back("camera." + view.substr(start, end - start));
    start = end + 1;
  }
  const Scene s = load_scene(file, ov);
  GoldenStats gs, rs;
  const Image g = render_golden(s, &gs);
  const Image r = render_raycast(s, &rs);
  ASSERT_EQ(g.width, r.width);
  ASSERT_EQ(g.height, r.height);
  EXPECT_EQ(gs.samples, rs.samples) << "both renderers must visit the same samples";
  EXPECT_GT(gs.samples, 0u);
  double worst = 0.0;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < g.rgba.size(); ++i) {
    const double d =
        std::abs(g.rgba[i] - r.rgba[i]) / std::max({1.0, std::abs(g.rgba[i]), std::abs(r.rgba[i])});
    worst = std::max(worst, d);
    if (d > 1e-9) ++bad;
  }
  for (std::size_t i = 0; i < g.depth.size(); ++i) {
    const double d = std::abs(g.depth[i] - r.depth[i]) /
                     std::max({1.0, std::abs(g.depth[i]), std::abs(r.depth[i])});
    worst = std::max(worst, d);
    if (d > 1e-9) ++bad;
  }
  worst_seen = std::max(worst_seen, worst);
  std::printf("[ agreement ] %-20s %-34s samples %10llu  max relative difference %.3g\n", c.name,
              view.c_str(), static_cast<unsigned long long>(gs.samples), worst);
  EXPECT_EQ(bad, 0u) << c.name << " " << view << ": values differing by more than 1e-9 relative";
}

class GoldenAgreement : public ::testing::TestWithParam<Case> {};

TEST_P(GoldenAgreement, ShearImageOrderEqualsFullImageOrder) {
  VPSIM_REQUIRE_DATA(vpsim::test::data_dir() / GetParam().name);
  for (const auto& v : GetParam().views) compare_pair(GetParam(), v);
  std::printf("[ agreement ] worst so far %.3g\n", worst_seen);
}

const std::vector<std::string> kThreeViews = {"azimuth=30;elevation=20",
                                              "azimuth=0;elevation=0",  // axis-aligned
                                              "azimuth=45;elevation=35.2643896828"};  // diagonal
const std::vector<std::string> kOneView = {"azimuth=35;elevation=-20"};

INSTANTIATE_TEST_SUITE_P(
    SmallDatasets, GoldenAgreement,
    ::testing::Values(Case{"neghip", 96, kThreeViews}, Case{"ironprot", 96, kThreeViews},
                      Case{"hydrogen", 96, kThreeViews}, Case{"tooth", 128, kThreeViews},
                      Case{"ct_head_headsq", 128, kThreeViews}, Case{"carotid", 96, kThreeViews}),
    [](const auto& info) { return std::string(info.param.name); });

INSTANTIATE_TEST_SUITE_P(
    LargeDatasets, GoldenAgreement,
    ::testing::Values(Case{"aneurism", 256, kOneView}, Case{"bonsai", 256, kOneView},
                      Case{"engine", 256, kOneView}, Case{"ct_lung_lidc2", 256, kOneView},
                      Case{"ct_head_pitch", 192, kOneView}, Case{"mri_pd_aniso", 192, kOneView},
                      Case{"ct_head_gantry_tilt", 512, kOneView}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
