// The face filter (sim/scene.h FaceFilter; docs/datapath.md "Face filter") in the three tiers:
// the exact sign test on chosen integers, the functional image against the golden computed in
// double from the scene at views the registers hold exactly, the chip bit-identical to the
// functional model, and the scene key's refusal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "pipelines/dda.h"
#include "pipelines/face_filter.h"
#include "sequencer/host/datapath_setup.h"
#include "sim/error.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/exact_view.h"

namespace vpsim {
namespace {

TEST(FaceFilter, TheSignTestIsExact) {
  using pipelines::face_passes;
  const std::int64_t big = std::int64_t{1} << 43;
  const std::int32_t d[3] = {1 << 30, -(1 << 30), 1};
  // s = 2^30·2^43 - 2^30·2^43 + 1·1 = 1 > 0: front only (an int64 sum would overflow).
  EXPECT_TRUE(face_passes(FaceFilter::Front, d, big, big, 1));
  EXPECT_FALSE(face_passes(FaceFilter::Back, d, big, big, 1));
  // s = -1: back only.
  EXPECT_FALSE(face_passes(FaceFilter::Front, d, big, big, -1));
  EXPECT_TRUE(face_passes(FaceFilter::Back, d, big, big, -1));
  // s = 0 (a gradient across the ray, and a zero gradient): neither face.
  const std::int32_t across[3] = {5, 0, 0}, zero[3] = {0, 0, 0};
  for (const std::int32_t* g : {across, zero}) {
    EXPECT_FALSE(face_passes(FaceFilter::Front, g, 0, 3, 7));
    EXPECT_FALSE(face_passes(FaceFilter::Back, g, 0, 3, 7));
    EXPECT_TRUE(face_passes(FaceFilter::Off, g, 0, 3, 7));
  }
}

// Views whose sample positions are exact in the DDA registers (axis-aligned, one sample per
// voxel, pixel centres on voxel centres and half-voxels; asserted). There the interpolation
// weights are 0, 1/2 or 1, so the interpolated differences (three lerps, each at most one
// halving, with interp_extra_frac = 4 extra bits) are exact, the ray direction is exact, and
// the chip's integer sign equals the sign of the golden's exact dot product, zero included
// (the golden's tie rule absorbs its matrices' rounding). The face test then adds no error:
// the budget is the documented composite budget (docs/datapath.md, "Image-level budget":
// every channel <= 4 LSB, RMSE <= 0.35 LSB).
TEST(FaceFilter, AgainstTheGoldenWithinTheCompositeBudget) {
  // The same view of the volume mirrored in z by its correction matrix: z_v runs along its
  // voxel axis in one and against it in the other (asserted), so both signs of dzz are met.
  const std::string mirror = "correction=[[1,0,0,0],[0,1,0,0],[0,0,-1,31],[0,0,0,1]]";
  std::vector<bool> flips;
  for (const std::string& corr : {std::string(), mirror}) {
    auto view = [&](std::vector<std::string> more) {
      if (!corr.empty()) more.push_back(corr);
      return test::exact_view(more);
    };
    flips.push_back(sequencer::make_datapath_setup(default_scene(view({})), {}).view.flip[2]);
    const FunctionalResult off = render_functional(default_scene(view({})), {});
    std::uint64_t front_digest = 0;
    for (const char* face : {"front", "back"}) {
      for (const char* mode : {"blend.mode=front_to_back", "blend.mode=replace"}) {
        const Scene s = default_scene(view({std::string("filters.face=") + face, mode}));
        ASSERT_TRUE(test::exact_registers(s));
        const FunctionalResult f = render_functional(s, {});
        const ErrorStats e = compare_images(f.image, render_golden(s), 8, false);
        const char* what = corr.empty() ? "plain" : "mirrored";
        std::printf("[ figures  ] %s %s %s: max %.3f LSB, rmse %.4f LSB\n", what, face, mode,
                    e.max_lsb, e.rmse);
        EXPECT_LE(e.max_lsb, 4.0) << what << " " << face << " " << mode;
        EXPECT_LE(e.rmse, 0.35) << what << " " << face << " " << mode;
        EXPECT_NE(f.digest, off.digest) << face;  // the filter drops samples
        if (std::string(mode) == "blend.mode=front_to_back") {
          if (std::string(face) == "front")
            front_digest = f.digest;
          else
            EXPECT_NE(f.digest, front_digest);
        }
      }
    }
  }
  ASSERT_EQ(flips.size(), 2u);
  EXPECT_NE(flips[0], flips[1]);
}

// ---- oblique views: the golden within the composite budget outside a derived band -------

// A 32³ cone of 16-bit values v = 62000 − 2600·r (r the distance from the centre, clamped at
// 0): a smooth sphere-like field whose central differences have the constant magnitude 5200
// and point to the centre (except within a voxel of it). Table: white, alpha 0 up to 0.4 of
// full scale, then a ramp to 0.8 at 1: only r < 13.8 is visible, well inside the volume.
Scene cone_scene(const std::string& face, double azimuth, double elevation) {
  Scene s = default_scene({"volume.phantom.size=[32,32,32]", "volume.phantom.bits=16",
                           "camera.image=[48,48]", "camera.azimuth=" + std::to_string(azimuth),
                           "camera.elevation=" + std::to_string(elevation),
                           "early_ray_termination.enabled=false", "shading.enabled=false",
                           "opacity_correction.enabled=false",
                           "classification.table.points=[[0,1,1,1,0],[0.4,1,1,1,0],[1,1,1,1,0.8]]",
                           "filters.face=" + face});
  auto v = std::make_shared<Volume>(*s.volume);
  for (int z = 0; z < 32; ++z)
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const double r =
            std::sqrt((x - 15.5) * (x - 15.5) + (y - 15.5) * (y - 15.5) + (z - 15.5) * (z - 15.5));
        v->words[v->index(x, y, z)] =
            static_cast<uint16_t>(std::max(0.0, std::nearbyint(62000.0 - 2600.0 * r)));
      }
  s.volume = v;
  return s;
}

// Which pixels' rays meet a sample where the chip's sign of D·r may differ from the golden's,
// computed here in double from the volume and the golden's view, independently of both tiers.
// Per sample (on the golden's slices, as its full-image-order renderer places them):
//   D_g = the trilinear interpolation of the voxels' central differences V(u+1) − V(u−1)
//   (clamped to the edge; border voxels hold 0), the golden's gradient in difference units;
//   the chip's D differs from it per component by at most Σ_j S_ij·δ + 3/32, S_ij the largest
//   difference of component i between neighbouring corners of the sample's cell along axis j
//   (the lerp's slope), δ = 2^-13 (the 12-bit weights' RHE, row 8) + (1 + x_s + y_s + z_s)·2^-21
//   (the DDA's drift, row 5), 3/32 the three lerps' RHE at 4 extra bits (rows 9, 10);
//   the ray r = (dxz, dyz, ±dzz) differs from the golden's direction per component by at most
//   2^-21 (register RHE), so |e_r| ≤ √3·2^-21;
//   the signs can differ only when |D_g·d| ≤ |e_D|·(|d| + |e_r|) + |D_g|·|e_r|, i.e. when
//   |ĝ·d̂| < τ = |e_D|·(1 + |e_r|/|d|)/|D_g| + |e_r|/|d|.
// Only samples that can be visible count: golden value above 0.35 of full scale (alpha is 0 in
// both tiers below 0.4; the value error, ≤ 2^-13·Σ slopes + 3/32 < 2 LSB, is far below the
// margin of 3277 LSB). A sample with D_g = 0 whose corners are all 0 is 0 in both tiers.
std::vector<bool> near_perpendicular(const Scene& s, double* tau_max = nullptr) {
  const golden::ViewSetup v = golden::make_view_setup(s);
  const Volume& vol = *s.volume;
  const int n[3] = {vol.dims[0], vol.dims[1], vol.dims[2]};
  auto val = [&](int x, int y, int z) -> double {
    x = std::clamp(x, 0, n[0] - 1), y = std::clamp(y, 0, n[1] - 1), z = std::clamp(z, 0, n[2] - 1);
    return vol.words[vol.index(x, y, z)];
  };
  auto in = [&](const int* u) {
    return u[0] >= 0 && u[0] < n[0] && u[1] >= 0 && u[1] < n[1] && u[2] >= 0 && u[2] < n[2];
  };
  // Record (value, D) of voxel u: the border record (0, 0) outside.
  auto rec = [&](const int* u, double* r) {
    if (!in(u)) {
      for (int k = 0; k < 4; ++k) r[k] = 0.0;
      return;
    }
    r[0] = val(u[0], u[1], u[2]);
    for (int a = 0; a < 3; ++a) {
      int p[3] = {u[0], u[1], u[2]}, m[3] = {u[0], u[1], u[2]};
      ++p[a], --m[a];
      r[1 + a] = val(p[0], p[1], p[2]) - val(m[0], m[1], m[2]);
    }
  };
  const dvec3 d = v.ray_dir_voxel;
  const double e_r = std::sqrt(3.0) * std::ldexp(1.0, -21), len_d = glm::length(d);
  const int za = v.axis[2], xa = v.axis[0], ya = v.axis[1];
  const int w = s.camera.width, h = s.camera.height;
  std::vector<bool> flag(static_cast<std::size_t>(w) * h, false);
  double tmax = 0.0;
  for (int yi = 0; yi < h; ++yi)
    for (int xi = 0; xi < w; ++xi) {
      const dvec3 o = dvec3(v.image_to_voxel * dvec4(xi, yi, 0.0, 1.0));
      for (int k = 0; k < v.slices; ++k) {
        const double zv = k / v.z_sampling;
        const double uz = v.flip_z ? v.dims_p[2] - 1 - zv : zv;
        const double t = (uz - o[za]) / d[za];
        dvec3 u;
        u[za] = uz, u[xa] = o[xa] + t * d[xa], u[ya] = o[ya] + t * d[ya];
        if (u[xa] <= -1.0 || u[xa] >= n[xa] || u[ya] <= -1.0 || u[ya] >= n[ya]) continue;
        const int c0[3] = {int(std::floor(u[0])), int(std::floor(u[1])), int(std::floor(u[2]))};
        const double f[3] = {u[0] - c0[0], u[1] - c0[1], u[2] - c0[2]};
        double corner[8][4], g[4] = {0, 0, 0, 0};
        bool any = false;
        for (int c = 0; c < 8; ++c) {
          const int p[3] = {c0[0] + (c & 1), c0[1] + ((c >> 1) & 1), c0[2] + (c >> 2)};
          rec(p, corner[c]);
          const double wgt = ((c & 1) ? f[0] : 1 - f[0]) * (((c >> 1) & 1) ? f[1] : 1 - f[1]) *
                             ((c >> 2) ? f[2] : 1 - f[2]);
          for (int q = 0; q < 4; ++q) g[q] += wgt * corner[c][q];
          any = any || corner[c][1] != 0.0 || corner[c][2] != 0.0 || corner[c][3] != 0.0;
        }
        if (g[0] <= 0.35 * 65535.0 || !any) continue;
        const double delta = std::ldexp(1.0, -13) + (1.0 + xi + yi + k) * std::ldexp(1.0, -21);
        double e_d2 = 0.0;
        for (int i = 0; i < 3; ++i) {
          double e = 3.0 / 32.0;
          for (int j = 0; j < 3; ++j) {
            double slope = 0.0;
            for (int c = 0; c < 8; ++c)
              if (!(c & (1 << j)))
                slope = std::max(slope, std::abs(corner[c | (1 << j)][1 + i] - corner[c][1 + i]));
            e += slope * delta;
          }
          e_d2 += e * e;
        }
        const double len_g = std::sqrt(g[1] * g[1] + g[2] * g[2] + g[3] * g[3]);
        const double e_d = std::sqrt(e_d2);
        const double tau = len_g > 0.0 ? e_d * (1.0 + e_r / len_d) / len_g + e_r / len_d : 2.0;
        const double cosine =
            len_g > 0.0 ? std::abs(g[1] * d[0] + g[2] * d[1] + g[3] * d[2]) / (len_g * len_d) : 0.0;
        tmax = std::max(tmax, std::min(tau, 1.0));
        if (cosine < tau) flag[static_cast<std::size_t>(yi) * w + xi] = true;
      }
    }
  if (tau_max) *tau_max = tmax;
  return flag;
}

// At an oblique view (azimuth 30°, elevation 20°) the chip's D and r are not exact, so the face
// decisions may differ from the golden's where the gradient is nearly perpendicular to the ray
// (near_perpendicular above). On every other pixel the functional image equals the golden
// within the composite budget (docs/datapath.md "Image-level budget": every channel ≤ 4 LSB,
// RMSE ≤ 0.35 LSB over those pixels). The excluded pixels, derived from the geometry: the
// gradient is radial, so along a ray of closest approach ρ to the centre |ĝ·d̂| ≈ |t|/ρ, t the
// distance from the closest point; the samples are Δ ≥ 1 voxel apart along the ray (one per
// slice of the major axis), so the one nearest t = 0 meets |ĝ·d̂| < τ with probability
// ≤ 2ρτ/Δ ≤ 2ρτ, and no other sample does while τ ≪ 1. For ρ ≥ 1.5 the cell's differences
// have |D_g| ≈ 5200 and slopes S_ij ≤ 5200·Σ_j|δ_ij − n_i n_j|/ρ ≤ 5200·1.71/ρ (the cone's
// second derivatives), δ ≤ 2^-13 + 140·2^-21 = 1.9e-4 (x_s + y_s + z_s < 140), so
// e_i ≤ 3/32 + 5200·1.71·1.9e-4/ρ = 0.094 + 1.69/ρ, τ ≤ √3·e_i/5200 (+ 2^-20 for r, ≪) and
// 2ρτ ≤ 6.3e-5·ρ + 1.13e-3
// ≤ 2.1e-3 for ρ ≤ 15 (nothing is visible beyond). The rays with ρ < 1.5 (|D_g| smaller) may
// all be excluded: π·1.5² voxel² of the image. Expected excluded count ≤ 2.1e-3·N + that
// area in pixels; the bound adds three binomial standard deviations.
TEST(FaceFilter, ObliqueViewAgainstTheGoldenOutsideTheDerivedBand) {
  const std::uint64_t off = render_functional(cone_scene("off", 30, 20), {}).digest;
  std::vector<std::uint64_t> digests;
  for (const char* face : {"front", "back"}) {
    const Scene s = cone_scene(face, 30, 20);
    ASSERT_FALSE(test::exact_registers(s));  // a view the registers do not hold exactly
    double tau_max = 0.0;
    const std::vector<bool> excluded = near_perpendicular(s, &tau_max);
    const FunctionalResult fr = render_functional(s, {});
    EXPECT_NE(fr.digest, off) << face;  // the filter drops samples
    for (std::uint64_t d : digests) EXPECT_NE(fr.digest, d);
    digests.push_back(fr.digest);
    const Image &f = fr.image, g = render_golden(s);
    const double lsb = 1.0 / 255.0;
    double worst = 0.0, sq = 0.0;
    std::size_t kept = 0, dropped = 0, visible = 0;
    for (std::size_t p = 0; p < excluded.size(); ++p) {
      if (g.rgba[4 * p + 3] > 0.0) ++visible;
      if (excluded[p]) {
        ++dropped;
        continue;
      }
      for (int k = 0; k < 4; ++k) {
        const double e = std::abs(f.rgba[4 * p + k] - g.rgba[4 * p + k]) / lsb;
        worst = std::max(worst, e);
        sq += e * e;
      }
      ++kept;
    }
    const double rmse = std::sqrt(sq / double(4 * kept));
    const double fraction = double(dropped) / double(excluded.size());
    std::printf(
        "[ figures  ] oblique %s: %zu of %zu pixels excluded (%.2f %%; %zu visible), tau max %.2e, "
        "max %.3f LSB, rmse %.4f LSB on the rest\n",
        face, dropped, excluded.size(), 100.0 * fraction, visible, tau_max, worst, rmse);
    EXPECT_GT(visible, excluded.size() / 4) << face;  // the ball fills a good part of the image
    EXPECT_LE(worst, 4.0) << face;
    EXPECT_LE(rmse, 0.35) << face;
    const dvec3 step = dvec3(golden::make_view_setup(s).image_to_voxel * dvec4(1, 0, 0, 0));
    const double centre = std::numbers::pi * 1.5 * 1.5 / glm::dot(step, step);  // pixels
    const double expect = 2.1e-3 * double(excluded.size()) + centre;
    std::printf("[ figures  ] bound %.1f pixels (expected at most %.1f)\n",
                expect + 3 * std::sqrt(expect), expect);
    EXPECT_LE(double(dropped), expect + 3 * std::sqrt(expect)) << face;
  }
}

// Front, back and zero partition the samples: per pixel, sum-and-count's count with the front
// filter plus the count with the back filter is at most the unfiltered count, and both
// filters keep some samples (the functional tier, at an oblique view).
TEST(FaceFilter, FrontAndBackCountsPartitionTheSamples) {
  std::vector<std::string> o = {"volume.phantom.size=[32,32,32]",
                                "camera.image=[48,48]",
                                "camera.azimuth=30",
                                "camera.elevation=20",
                                "blend.mode=sum_and_count",
                                "shading.enabled=false"};
  auto counts = [&](const char* face) {
    std::vector<std::string> v = o;
    if (face) v.push_back(std::string("filters.face=") + face);
    return render_functional(default_scene(v), {});
  };
  const FunctionalResult all = counts(nullptr), fr = counts("front"), bk = counts("back");
  std::uint64_t nf = 0, nb = 0, na = 0;
  for (std::size_t p = 0; p < all.codes.size() / 5; ++p) {
    const std::uint64_t a = all.codes[5 * p + 1], f = fr.codes[5 * p + 1], b = bk.codes[5 * p + 1];
    ASSERT_LE(f + b, a) << p;
    nf += f, nb += b, na += a;
  }
  std::printf("[ figures  ] samples: all %llu, front %llu, back %llu\n", (unsigned long long)na,
              (unsigned long long)nf, (unsigned long long)nb);
  EXPECT_GT(nf, 0u);
  EXPECT_GT(nb, 0u);
}

// The chip over the architectural configurations, at an oblique view (non-exact positions:
// the identity is bit for bit whatever the golden says).
TEST(CycleIdentity, FaceFilterOverArchitecturalConfigurations) {
  for (const char* face : {"filters.face=front", "filters.face=back"})
    EXPECT_GT(cycle_check::check_scene(default_scene(
                  {"volume.phantom.size=[36,32,40]", "camera.image=[48,48]", "camera.azimuth=30",
                   "camera.elevation=-20", "early_ray_termination.enabled=false", face})),
              0);
  // Without shading: the chip interpolates the differences for the filter alone.
  EXPECT_GT(
      cycle_check::check_scene(default_scene(
          {"volume.phantom.size=[36,32,40]", "camera.image=[48,48]", "camera.azimuth=120",
           "shading.enabled=false", "early_ray_termination.enabled=false", "filters.face=back"})),
      0);
}

// Empty-space skipping stays exact with the filter: a face-dropped sample is never composited,
// so it cannot be one a skip would have needed (MIP, unshaded interpolate-first: the MIP skip;
// front to back: the zero-alpha skip). Skipping on and off give identical codes and processed
// sample counts.
TEST(FaceFilter, SkippingIsExact) {
  for (const char* mode : {"blend.mode=mip", "blend.mode=front_to_back"})
    for (const char* face : {"filters.face=front", "filters.face=back"}) {
      const Scene s =
          default_scene({"volume.phantom.size=[40,36,32]", "camera.image=[56,56]",
                         "camera.azimuth=25", "camera.elevation=-15", "shading.enabled=false",
                         "classification.order=interpolate_first", mode, face});
      FunctionalOptions off;
      off.skip_empty = false;
      const FunctionalResult a = render_functional(s, {}), b = render_functional(s, {}, off);
      EXPECT_EQ(a.digest, b.digest) << mode << " " << face;
      EXPECT_EQ(a.stats.samples, b.stats.samples) << mode << " " << face;
      EXPECT_GT(a.stats.samples_skipped_empty, 0u) << mode << " " << face;  // the skip engaged
    }
}

TEST(FaceFilter, UnknownFaceIsRefusedNamingTheKey) {
  try {
    default_scene({"volume.phantom.size=[8,8,8]", "filters.face=sideways"});
    ADD_FAILURE() << "filters.face=sideways was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("face"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("front"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vpsim
