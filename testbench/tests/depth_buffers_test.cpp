// Depth buffers and colour layers (docs/scene.md "Depth buffers", docs/datapath.md rows 28–28c,
// docs/golden.md "Depth buffers") in the golden and functional tiers: the opaque plane in a
// uniform volume, the first-hit depth of a sphere, every test and combine against a direct
// computation, the stop rule's saved samples, the colour layers, the depth DDA's drift bound
// and the refusals of what the buffers cannot hold.
// Faults injected to show the tests fail: `≤` evaluated as `<` in pipelines::depth_test
// (DepthUnit and DepthModes fail); the stop rule ending a ray at any failing sample under
// `and` (DepthModes fails); the golden's last blend dropped (DepthLayers fails).
// The cycle tier (DepthChip): the chip's depth unit against the functional tier over every
// architectural configuration, and the cycles and bursts a near far bound saves. Faults
// injected in the chip: a stamp-buffer entry read one pixel off in x (DepthStamps::offset;
// CycleIsFunctionalBitForBit fails), the stop rule's Stop taken as a plain fail in the sample
// stepper (CycleIsFunctionalBitForBit and ANearFarBoundSavesCyclesAndBursts fail), the pixel
// writer's colour_back blend dropped (CycleIsFunctionalBitForBit fails).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "pipelines/dda.h"
#include "pipelines/depth_test.h"
#include "sequencer/chip.h"
#include "sequencer/space_leaping.h"
#include "sim/error.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/image_io/image_io.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/bittrue_cases.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

constexpr double kFull = static_cast<double>(kMaxDepthCode);

// An n³ volume of one value seen along z, (n/2)² pixels of one voxel each (every ray crosses
// the whole volume), unshaded, no opacity correction, a constant table of alpha code a12.
Scene uniform_scene(int a12, int n = 32) {
  const double a = a12 / 4095.0;
  std::vector<std::string> o = {
      "volume.phantom.size=[" + std::to_string(n) + "," + std::to_string(n) + "," +
          std::to_string(n) + "]",
      "camera.image=[" + std::to_string(n / 2) + "," + std::to_string(n / 2) + "]",
      "camera.azimuth=0",
      "camera.elevation=0",
      "camera.extent=" + std::to_string(n / 4),
      "shading.enabled=false",
      "early_ray_termination.enabled=false",
      "opacity_correction.enabled=false",
      "classification.table.points=[[0,1,1,1," + std::to_string(a) + "],[1,1,1,1," +
          std::to_string(a) + "]]"};
  Scene s = default_scene(o);
  auto v = std::make_shared<Volume>(*s.volume);
  std::fill(v->words.begin(), v->words.end(), uint16_t{200});
  s.volume = v;
  return s;
}

// Depth of sample (x_s, y_s, z_s) by Eq. 8 in double (the view's factorisation).
double sample_depth(const golden::ViewSetup& v, int xs, int ys, int zs) {
  return v.depth0 + v.dDxs * xs + v.dDys * ys + v.dDzs * zs;
}

// ---- the unit itself ---------------------------------------------------------------------

// Every test on codes around a buffer entry against its definition written out here.
TEST(DepthUnit, EveryTestAndCombineIsItsDefinition) {
  using pipelines::depth_combine;
  using pipelines::depth_test;
  const uint32_t b = 1000;
  for (uint32_t d : {0u, 999u, 1000u, 1001u, kMaxDepthCode}) {
    EXPECT_FALSE(depth_test(DepthTest::Never, d, b));
    EXPECT_EQ(depth_test(DepthTest::Less, d, b), d < 1000);
    EXPECT_EQ(depth_test(DepthTest::LessEqual, d, b), d <= 1000);
    EXPECT_EQ(depth_test(DepthTest::Equal, d, b), d == 1000);
    EXPECT_EQ(depth_test(DepthTest::GreaterEqual, d, b), d >= 1000);
    EXPECT_EQ(depth_test(DepthTest::Greater, d, b), d > 1000);
    EXPECT_EQ(depth_test(DepthTest::NotEqual, d, b), d != 1000);
    EXPECT_TRUE(depth_test(DepthTest::Always, d, b));
  }
  for (int t = 0; t < 4; ++t) {
    const bool t0 = t & 1, t1 = t & 2;
    EXPECT_TRUE(depth_combine(DepthCombine::All, t0, t1));
    EXPECT_EQ(depth_combine(DepthCombine::And, t0, t1), t0 && t1);
    EXPECT_EQ(depth_combine(DepthCombine::Or, t0, t1), t0 || t1);
    EXPECT_EQ(depth_combine(DepthCombine::Xor, t0, t1), t0 != t1);
  }
}

// The depth DDA (row 7): after (x_s, y_s, z_s) steps the depth is within
// (1 + x_s + y_s + z_s)·2^-(depth_frac+1) of Eq. 8 in double; at 4095 columns, 4095 rows and
// 2047 slices that is 10238·2^-41 < 2^-27, under 1/8 of a 24-bit depth code (2^-24).
TEST(DepthDda, DriftAfter2048SlicesAnd4096StepsStaysUnderTheBound) {
  std::mt19937_64 rng(11);
  // Viewport depth: origin in [0, 1], increments of at most a whole range over 4096 steps.
  std::uniform_real_distribution<double> org(0.0, 1.0), inc(-1.0 / 4096, 1.0 / 4096);
  const int f = pipelines::DatapathConfig{}.depth_frac;
  for (int t = 0; t < 2000; ++t) {
    const double o = org(rng), dx = inc(rng), dy = inc(rng), dz = inc(rng);
    const pipelines::DdaAxis a = pipelines::DdaAxis::make(o, dx, dy, dz, f);
    const int64_t xs = 4095, ys = 4095, zs = 2047;
    const double exact = o + zs * dz + ys * dy + xs * dx;
    // ldexp of a 64-bit code is exact to 2^-52 relative: far under the bound.
    const double err = std::abs(std::ldexp(static_cast<double>(a.at(xs, ys, zs)), -f) - exact);
    ASSERT_LE(err, pipelines::dda_drift_bound(xs, ys, zs, f) + 1e-15);
  }
  EXPECT_LT(pipelines::dda_drift_bound(4095, 4095, 2047, f), std::ldexp(1.0, -27));
}

// ---- the opaque plane in a uniform volume -------------------------------------------------

// The uniform scene with D1 (test Less) a plane n(x) + ½ steps behind each ray's first
// sample, n = 2 + x mod 10 (returned per pixel in `n`).
Scene opaque_plane_scene(int a12, std::vector<int>& n) {
  Scene s = uniform_scene(a12);
  const golden::ViewSetup v = golden::make_view_setup(s);
  const int w = s.camera.width, h = s.camera.height;
  DepthBuffer& d1 = s.depth.buffer[1];
  d1.test = DepthTest::Less;
  d1.codes.resize(static_cast<std::size_t>(w) * h);
  n.assign(d1.codes.size(), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      n[i] = 2 + x % 10;
      const double dp = sample_depth(v, x, y, 0) + (n[i] - 0.5) * v.dDzs;
      d1.codes[i] = static_cast<uint32_t>(std::nearbyint(dp * kFull));
    }
  return s;
}

// D1 holds a plane parallel to the image at n(x) + ½ sample steps behind the first sample
// (n = 2 + x mod 10), test Less: each ray blends exactly n samples of alpha α, so its alpha is
// 1 − (1 − α)^(d/Δ) with d = n·Δ the distance from the front of the first sample's slab (half a
// step before it) to the plane. The plane lies half a step from any sample, so the golden
// (exact D) and the functional tier (the DDA, within 2^-27 of it, rounded to a code) agree on
// every sample.
// Bound (functional, exact_output): per sample one RHE of (1 − A)·a (≤ 2^-17) and the table
// alpha's expansion to U1.16 (row 13, ≤ 2^-17, scaled by 1 − A ≤ 1); errors carried are
// scaled by 1 − α ≤ 1: after n samples ≤ n·2^-16. Golden: double rounding, 1e-12.
// The rays stop there: one sample fails per ray, the rest of its slices are skipped.
TEST(DepthOpaquePlane, AlphaIsOneMinusOneMinusAlphaToTheDistanceAndRaysStop) {
  const int a12 = 205;  // α = 205/4095 ≈ 0.05
  const double alpha = a12 / 4095.0;
  std::vector<int> n;
  const Scene s = opaque_plane_scene(a12, n);
  const golden::ViewSetup v = golden::make_view_setup(s);
  ASSERT_GT(v.dDzs, 0.0);
  pipelines::DatapathConfig cfg;
  cfg.exact_output = true;
  const FunctionalResult f = render_functional(s, cfg);
  GoldenStats gs;
  const Image g = render_golden(s, &gs);
  uint64_t processed = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double expect = 1.0 - std::pow(1.0 - alpha, n[i]);
    EXPECT_NEAR(f.image.rgba[4 * i + 3], expect, n[i] * std::ldexp(1.0, -16)) << "pixel " << i;
    EXPECT_NEAR(g.rgba[4 * i + 3], expect, 1e-12) << "pixel " << i;
    processed += static_cast<uint64_t>(n[i]) + 1;  // n blended, the first behind fails
  }
  const uint64_t rays = n.size(), all = rays * static_cast<uint64_t>(v.slices);
  EXPECT_EQ(f.stats.samples, processed);
  EXPECT_EQ(f.stats.samples_failed_depth, rays);
  EXPECT_EQ(f.stats.rays_stopped_depth, rays);
  EXPECT_EQ(f.stats.samples_skipped_depth, all - processed);
  EXPECT_EQ(gs.samples, processed);
  EXPECT_EQ(gs.samples_skipped_depth, all - processed);
}

// ---- every test and combine against a direct computation ----------------------------------

// D0 and D1 hold two planes (each half a step from the samples, so the tiers agree), or for
// Equal / NotEqual the code of one sample's depth (pixels where a sample's code could round
// either way in the two tiers — D·(2^24 − 1) within 1/8 of a half-integer, the DDA's drift
// bound — are left out). For each of the 8 × 8 × 4 settings the number m of samples whose
// codes pass is counted here from the sample depths and the operators, and both tiers' alpha
// is 1 − (1 − α)^m (functional within m·2^-16, as above).
TEST(DepthModes, EveryTestPairAndCombineBlendsTheSamplesADirectCountPasses) {
  const int a12 = 410;
  const double alpha = a12 / 4095.0;
  Scene s = uniform_scene(a12, 16);
  const golden::ViewSetup v = golden::make_view_setup(s);
  const int w = s.camera.width, h = s.camera.height, nz = v.slices;
  const std::size_t np = static_cast<std::size_t>(w) * h;
  std::vector<uint32_t> p0(np), p1(np);
  // Per pixel, every sample's code, and the other code it could round to in the functional
  // tier (the same when D·(2^24 − 1) is further than 1/8 from a half-integer).
  std::vector<std::vector<std::array<int64_t, 2>>> codes(np);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      auto at = [&](double k) { return sample_depth(v, x, y, 0) + k * v.dDzs; };
      p0[i] = static_cast<uint32_t>(std::nearbyint(at(1.5 + x % 3) * kFull));
      // Odd pixels: a sample's own code (for =, ≠, ≤, ≥ on equality); even: between samples.
      p1[i] = static_cast<uint32_t>((x + y) % 2 ? std::floor(at(6 + y % 4) * kFull + 0.5)
                                                : std::nearbyint(at(5.5 + y % 4) * kFull));
      for (int k = 0; k < nz; ++k) {
        const double c = at(k) * kFull, frac = c - std::floor(c);
        const int64_t near = static_cast<int64_t>(std::floor(c + 0.5));
        const int64_t other = std::abs(frac - 0.5) > 0.125 ? near
                              : frac < 0.5                 ? near + 1
                                                           : near - 1;
        codes[i].push_back({near, other});
      }
    }
  auto op = [](DepthTest t, int64_t d, int64_t b) {
    switch (t) {
      case DepthTest::Never:
        return false;
      case DepthTest::Less:
        return d < b;
      case DepthTest::LessEqual:
        return d <= b;
      case DepthTest::Equal:
        return d == b;
      case DepthTest::GreaterEqual:
        return d >= b;
      case DepthTest::Greater:
        return d > b;
      case DepthTest::NotEqual:
        return d != b;
      case DepthTest::Always:
        return true;
    }
    return false;
  };
  pipelines::DatapathConfig cfg;
  cfg.exact_output = true;
  int checked = 0;
  for (int t0 = 0; t0 < 8; ++t0)
    for (int t1 = 0; t1 < 8; ++t1)
      for (int c = 0; c < 4; ++c) {
        Scene sc = s;
        sc.depth.buffer[0].test = static_cast<DepthTest>(t0);
        sc.depth.buffer[1].test = static_cast<DepthTest>(t1);
        sc.depth.buffer[0].codes = p0;
        sc.depth.buffer[1].codes = p1;
        sc.depth.combine = static_cast<DepthCombine>(c);
        const FunctionalResult f = render_functional(sc, cfg);
        const Image g = render_golden(sc);
        for (std::size_t i = 0; i < np; ++i) {
          int m = 0;
          bool ambiguous = false;
          for (const auto& dc : codes[i]) {
            bool pass[2];
            for (int j = 0; j < 2; ++j) {
              const bool a = op(sc.depth.buffer[0].test, dc[j], p0[i]);
              const bool b = op(sc.depth.buffer[1].test, dc[j], p1[i]);
              pass[j] = c == 0 ? true : c == 1 ? a && b : c == 2 ? a || b : a != b;
            }
            ambiguous |= pass[0] != pass[1];
            m += pass[0];
          }
          if (ambiguous) continue;  // the tiers may round a sample to either code
          const double expect = 1.0 - std::pow(1.0 - alpha, m);
          ASSERT_NEAR(f.image.rgba[4 * i + 3], expect, m * std::ldexp(1.0, -16) + 1e-12)
              << "tests " << t0 << "," << t1 << " combine " << c << " pixel " << i << " m " << m;
          // The golden compares exact D with code/(2^24 − 1): equality only where D is that
          // value, which is not a sample's depth in general — so its =, ≤, ≥ cases are held
          // only where no sample sits on an entry (even pixels).
          const bool exact_entry = (i % w + i / w) % 2 == 1;
          if (!exact_entry) {
            ASSERT_NEAR(g.rgba[4 * i + 3], expect, 1e-12)
                << "golden: tests " << t0 << "," << t1 << " combine " << c << " pixel " << i;
          }
          ++checked;
        }
      }
  EXPECT_GT(checked, 8 * 8 * 4 * 16);
}

// The n³ volume `v` holding a distance-field sphere of radius r about its centre: value
// 128 + 8·(r − |p − c|) codes, clamped to [0, 255].
std::shared_ptr<Volume> sphere_volume(const Volume& v, double r) {
  auto vol = std::make_shared<Volume>(v);
  const int n = v.dims[0];
  const double c = (n - 1) / 2.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double d = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
        vol->words[vol->index(x, y, z)] =
            static_cast<uint16_t>(std::clamp(std::nearbyint(128.0 + 8.0 * (r - d)), 0.0, 255.0));
      }
  return vol;
}

// ---- first-hit depth of a sphere ----------------------------------------------------------

// A distance-field sphere (value 128 + 8·(r − |p − c|) codes, clamped; r = 14 voxels) with a
// step table (alpha 0 below value 128/255, opaque from it), seen along z at 4 samples per
// voxel; D1 written with first_hit. The first sample with alpha > 0 lies at most one sample
// step behind the iso-surface, so its depth is D_s + Δ/2 within Δ/2 + ε, D_s the analytic
// depth of the sphere's front and ε the iso-surface's displacement: trilinear interpolation
// of the distance field (second derivative ≤ 1/r: ≤ 3/(8r) voxel), the 8-bit value rounding
// (½ code = 1/16 voxel), the table's threshold (golden: interpolated table, alpha > 0 above
// value 127: 1 code = 1/8 voxel; functional: nearest entry, from 127.5: 1/16 voxel), the
// functional interpolation (weights 2^-13 voxel, 3/32 code: < 1/64 voxel), all divided by the
// cosine of the surface's slope (pixels within 0.8 r of the axis: cos ≥ 0.6); and the 24-bit
// code (2^-24).
TEST(DepthFirstHit, SphereDepthIsTheAnalyticDepthWithinHalfASampleStep) {
  const int n = 40;
  const double r = 14.0, c = (n - 1) / 2.0;
  Scene s = default_scene(
      {"volume.phantom.size=[40,40,40]", "camera.image=[40,40]", "camera.azimuth=0",
       "camera.elevation=0", "camera.extent=20", "shading.enabled=false",
       "early_ray_termination.enabled=false", "opacity_correction.enabled=false", "z_sampling=4",
       "classification.order=interpolate_first", "classification.table.size=256",
       "classification.table.points=[[0,1,1,1,0],[0.4999,1,1,1,0],"
       "[0.5001,1,1,1,1],[1,1,1,1,1]]"});
  s.volume = sphere_volume(*s.volume, r);
  // The table: alpha 0 for entries < 128, 4095 from 128 (the points above, checked).
  ASSERT_EQ(s.classification.table.entries[127].a, 0);
  ASSERT_EQ(s.classification.table.entries[128].a, 4095);
  s.depth.buffer[1].write = DepthWrite::FirstHit;
  const golden::ViewSetup v = golden::make_view_setup(s);
  const double step = std::abs(v.dDzs);          // Δ in depth per sample
  const double per_voxel = step * s.z_sampling;  // depth per voxel along z
  const double eps = (3.0 / (8.0 * r) + 1.0 / 16 + 1.0 / 8 + 1.0 / 64) / 0.6 * per_voxel;
  const FunctionalResult f = render_functional(s, {});
  const Image g = render_golden(s);
  const Image rc = render_raycast(s);
  ASSERT_EQ(f.depth_written[1].size(), f.image.depth.size());
  const dmat4 t = s.voxel_to_image();
  const dmat4 ti = glm::inverse(t);
  int checked = 0;
  for (int y = 0; y < s.camera.height; ++y)
    for (int x = 0; x < s.camera.width; ++x) {
      // The ray through pixel (x, y) in voxel space: (x, y) of the pixel centre.
      // The ray through pixel (x, y): voxel point o + D·e at image depth D; the sphere's
      // front at the smaller root of |o + D·e − c|² = r².
      const dvec3 o = dvec3(ti * dvec4(x, y, 0.0, 1.0)) - dvec3(c);
      const dvec3 e = dvec3(ti * dvec4(x, y, 1.0, 1.0)) - dvec3(ti * dvec4(x, y, 0.0, 1.0));
      const double qa = glm::dot(e, e), qb = glm::dot(o, e), qc = glm::dot(o, o) - r * r;
      const double rho2 = glm::dot(o, o) - qb * qb / qa;  // squared distance of ray and centre
      if (rho2 > 0.64 * r * r) continue;
      const double ds = (-qb - std::sqrt(qb * qb - qa * qc)) / qa;
      const std::size_t i = static_cast<std::size_t>(y) * s.camera.width + x;
      const double fd = f.depth_written[1][i] / kFull;
      EXPECT_NEAR(fd, ds + step / 2, step / 2 + eps + 1.0 / kFull) << x << "," << y;
      EXPECT_NEAR(g.depth_written[1][i], ds + step / 2, step / 2 + eps) << x << "," << y;
      EXPECT_NEAR(rc.depth_written[1][i], ds + step / 2, step / 2 + eps) << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 350);  // the disc of radius 0.8 r: π·11.2² ≈ 394 pixels
  // Pixels whose ray misses the sphere keep the buffer's entry (the far plane's code).
  EXPECT_EQ(f.depth_written[1][0], kMaxDepthCode);
}

// ---- geometry skipping --------------------------------------------------------------------

// A near D1 (a plane 4 samples behind the first) stops every ray there: fewer samples are
// processed than with no D1 — by the samples behind the plane, (slices − 5) per ray.
TEST(DepthSkip, ANearFarBoundProcessesFewerSamples) {
  Scene s = uniform_scene(205);
  const golden::ViewSetup v = golden::make_view_setup(s);
  ASSERT_LT(std::abs(v.dDxs) + std::abs(v.dDys), 1e-12);  // one clear code is a plane
  const FunctionalResult open = render_functional(s, {});
  Scene near = s;
  near.depth.buffer[1].test = DepthTest::Less;
  near.depth.buffer[1].clear =
      static_cast<uint32_t>(std::nearbyint((sample_depth(v, 0, 0, 0) + 4.5 * v.dDzs) * kFull));
  const FunctionalResult cut = render_functional(near, {});
  const uint64_t rays = open.stats.rays;
  EXPECT_EQ(open.stats.samples, rays * static_cast<uint64_t>(v.slices));
  EXPECT_EQ(cut.stats.samples, rays * 6);  // 5 pass, 1 fails
  EXPECT_LT(cut.stats.samples, open.stats.samples);
}

// ---- colour layers ------------------------------------------------------------------------

// The uniform scene with a D1 plane 3½ steps behind the first sample (test Less), a grey
// front layer of alpha 0, 0.15, 0.3 and a back layer of alpha 0.5 .. 1 by pixel.
Scene layers_scene(int a12) {
  Scene s = uniform_scene(a12);
  const golden::ViewSetup v = golden::make_view_setup(s);
  const std::size_t np = static_cast<std::size_t>(s.camera.width) * s.camera.height;
  s.depth.buffer[1].test = DepthTest::Less;
  s.depth.buffer[1].clear =
      static_cast<uint32_t>(std::nearbyint((sample_depth(v, 0, 0, 0) + 3.5 * v.dDzs) * kFull));
  s.depth.colour_in.assign(4 * np, 0.0);
  s.depth.colour_back.assign(4 * np, 0.0);
  for (std::size_t i = 0; i < np; ++i) {
    const double ai = 0.3 * (i % 3) / 2.0, ab = 0.5 + 0.5 * (i % 5) / 4.0;
    for (int k = 0; k < 3; ++k) {
      s.depth.colour_in[4 * i + k] = ai * 0.5;  // premultiplied grey
      s.depth.colour_back[4 * i + k] = ab * 0.25;
    }
    s.depth.colour_in[4 * i + 3] = ai;
    s.depth.colour_back[4 * i + 3] = ab;
  }
  return s;
}

// The rays start from the front layer and the back layer is blended behind them: with the
// plane of the first test, alpha = A_in + (1 − A_in)·A_vol + (1 − A)·A_back where A_vol is the
// volume's 1 − (1 − α)^n (n = 4), each step within 2^-16 (n + 2 steps: the front layer's RHE
// conversion, n samples, the last blend): alpha within 6·2^-16. Colour (white table, exact at
// full scale): per step the weight's RHE and alpha expansion (2^-16), plus the alpha error
// carried into later weights, α·Σ e_A ≤ 0.05·4·6·2^-16 < 2^-16: within 7·2^-16.
TEST(DepthLayers, FrontLayerStartsTheRaysAndTheBackLayerIsBlendedBehind) {
  const int a12 = 205;
  const double alpha = a12 / 4095.0;
  const Scene s = layers_scene(a12);
  const golden::ViewSetup v = golden::make_view_setup(s);
  ASSERT_LT(std::abs(v.dDxs) + std::abs(v.dDys), 1e-12);  // one clear code is a plane
  const std::size_t np = static_cast<std::size_t>(s.camera.width) * s.camera.height;
  pipelines::DatapathConfig cfg;
  cfg.exact_output = true;
  const FunctionalResult f = render_functional(s, cfg);
  const Image g = render_golden(s);
  const double vol = 1.0 - std::pow(1.0 - alpha, 4);
  for (std::size_t i = 0; i < np; ++i) {
    const double ai = s.depth.colour_in[4 * i + 3], ab = s.depth.colour_back[4 * i + 3];
    const double a = ai + (1.0 - ai) * vol;
    const double expect = a + (1.0 - a) * ab;
    EXPECT_NEAR(g.rgba[4 * i + 3], expect, 1e-12) << i;
    EXPECT_NEAR(f.image.rgba[4 * i + 3], expect, 6 * std::ldexp(1.0, -16)) << i;
    // Red: the front layer's, the volume's white weighted by what the front leaves, then
    // the back layer's behind what remains.
    const double red = 0.5 * ai + (1.0 - ai) * vol + (1.0 - a) * 0.25 * ab;
    EXPECT_NEAR(g.rgba[4 * i], red, 1e-12) << i;
    EXPECT_NEAR(f.image.rgba[4 * i], red, 7 * std::ldexp(1.0, -16)) << i;
  }
}

// ---- refusals -----------------------------------------------------------------------------

TEST(DepthRefusals, WhatTheBuffersCannotHoldIsRefusedByName) {
  const Scene base = uniform_scene(205, 8);
  auto refused = [&](const std::string& code, std::initializer_list<std::string> words,
                     auto&& edit) {
    Scene s = base;
    edit(s);
    test::expect_error(code, words, [&] { (void)render_functional(s, {}); });
    test::expect_error(code, words, [&] { (void)render_golden(s); });
  };
  refused("BadDepthBuffer", {"depth_buffers.d1", "16777215"},
          [](Scene& s) { s.depth.buffer[1].clear = kMaxDepthCode + 1; });
  refused("BadDepthBuffer", {"depth_buffers.d0", "needs 16"},
          [](Scene& s) { s.depth.buffer[0].codes.assign(15, 0); });
  refused("BadDepthBuffer", {"depth_buffers.d0", "pixel (3, 0)", "16777215"}, [](Scene& s) {
    s.depth.buffer[0].codes.assign(16, 0);
    s.depth.buffer[0].codes[3] = 1u << 24;
  });
  refused("BadDepthBuffer", {"depth_buffers.d1.test"},
          [](Scene& s) { s.depth.buffer[1].test = static_cast<DepthTest>(9); });
  refused("BadDepthBuffer", {"depth_buffers.combine"},
          [](Scene& s) { s.depth.combine = static_cast<DepthCombine>(4); });
  refused("BadColourLayer", {"colour_in", "needs 4 per pixel"},
          [](Scene& s) { s.depth.colour_in.assign(63, 0.0); });
  refused("BadColourLayer", {"colour_back", "nan", "[0, 1]"}, [](Scene& s) {
    s.depth.colour_back.assign(64, 0.0);
    s.depth.colour_back[6] = std::nan("");
  });
  refused("DepthNeedsFrontToBack", {"colour_in", "front-to-back"}, [](Scene& s) {
    s.blend.mode = BlendMode::BackToFront;
    s.depth.colour_in.assign(64, 0.0);
  });
  refused("DepthNeedsFrontToBack", {"termination"}, [](Scene& s) {
    s.blend.mode = BlendMode::Mip;
    s.depth.buffer[0].write = DepthWrite::Termination;
  });
  Scene s = base;
  s.depth.buffer[1].test = DepthTest::Less;
  // depth_bits other than 24 with buffers.
  pipelines::DatapathConfig cfg;
  cfg.depth_bits = 16;
  test::expect_error("BadDatapath", {"depth_bits = 16"}, [&] { (void)render_functional(s, cfg); });
}

// Scene-file keys: a depth buffer from an EXR's Z channel (round(D·(2^24 − 1))), clear codes,
// enums, and the refusals of bad values, sizes and files.
TEST(DepthSceneFile, KeysReadTheBuffersAndBadValuesAreRefusedByName) {
  test::TempDir dir("depth_scene");
  Image z(4, 4);
  for (std::size_t i = 0; i < z.depth.size(); ++i) z.depth[i] = 0.25 + 0.03125 * i;
  write_exr(z, dir.path() / "d.exr");
  Image big(5, 4);
  write_exr(big, dir.path() / "big.exr");
  const std::string head =
      "volume: {phantom: {size: [8, 8, 8]}}\ncamera: {image: [4, 4]}\n"
      "classification: {table: {points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}\n";
  auto load = [&](const std::string& text) {
    const auto p = dir.write("s.yaml", head + text);
    return load_scene(p);
  };
  const Scene s = load(
      "depth_buffers: {d0: {test: greater_equal, clear: 12}, d1: {test: less, file: d.exr, "
      "write: first_hit}, combine: xor}\n");
  EXPECT_EQ(s.depth.buffer[0].test, DepthTest::GreaterEqual);
  EXPECT_EQ(s.depth.buffer[0].clear, 12u);
  EXPECT_EQ(s.depth.buffer[1].test, DepthTest::Less);
  EXPECT_EQ(s.depth.buffer[1].write, DepthWrite::FirstHit);
  EXPECT_EQ(s.depth.combine, DepthCombine::Xor);
  ASSERT_EQ(s.depth.buffer[1].codes.size(), 16u);
  for (std::size_t i = 0; i < 16; ++i)  // the values are exact in float
    EXPECT_EQ(s.depth.buffer[1].codes[i],
              static_cast<uint32_t>(std::nearbyint(z.depth[i] * kFull)));
  test::expect_error("BadValue", {"depth_buffers.d0.test", "less_equal"},
                     [&] { (void)load("depth_buffers: {d0: {test: lequal}}\n"); });
  test::expect_error("BadValue", {"depth_buffers.d1.clear", "16777215"},
                     [&] { (void)load("depth_buffers: {d1: {clear: 16777216}}\n"); });
  test::expect_error("UnknownKey", {"depth_buffers.d1.colour"},
                     [&] { (void)load("depth_buffers: {d1: {colour: 1}}\n"); });
  test::expect_error("ImageSizeMismatch", {"big.exr", "5x4", "4x4"},
                     [&] { (void)load("depth_buffers: {d1: {file: big.exr}}\n"); });
  test::expect_error("ImageSizeMismatch", {"colour_back", "5x4"},
                     [&] { (void)load("colour_back: big.exr\n"); });
  test::expect_error("ConflictingKeys", {"file", "clear"},
                     [&] { (void)load("depth_buffers: {d1: {file: d.exr, clear: 3}}\n"); });
  test::expect_error("DepthNeedsFrontToBack", {"front_to_back"},
                     [&] { (void)load("blend: {mode: mip}\ncolour_in: d.exr\n"); });
  Image nan(4, 4);
  nan.depth[5] = std::nan("");
  write_exr(nan, dir.path() / "nan.exr");
  test::expect_error("ValueOutOfRange", {"depth_buffers.d0.file", "pixel (1, 1)"},
                     [&] { (void)load("depth_buffers: {d0: {file: nan.exr}}\n"); });
}

// ---- the cycle tier -----------------------------------------------------------------------

uint32_t plane_code(const golden::ViewSetup& v, double steps) {
  return static_cast<uint32_t>(std::nearbyint((sample_depth(v, 0, 0, 0) + steps * v.dDzs) * kFull));
}

// The chip (its stamps read through the DDR model, the depth unit where samples issue,
// colour_in as the accumulators' start, colour_back in the pixel writer, all carried by the
// command stream) against the functional tier bit for bit over every architectural
// configuration (cycle_check::check_scene: image digest, samples processed, failed and
// stopped, skipped positions): the opaque plane; the colour layers, with termination too; and
// test pairs under each combine with D0 a plane 2½ steps behind the first sample and D1 the
// per-pixel plane (Less on D0 under And stops the rays at D0).
TEST(DepthChip, CycleIsFunctionalBitForBitOverEveryConfiguration) {
  std::vector<int> n;
  const Scene plane = opaque_plane_scene(205, n);
  EXPECT_GT(cycle_check::check_scene(plane), 0);
  const Scene layers = layers_scene(205);
  EXPECT_GT(cycle_check::check_scene(layers), 0);
  EXPECT_GT(cycle_check::check_scene(cycle_check::with_termination(layers)), 0);
  Scene pair = plane;
  pair.depth.buffer[0].clear = plane_code(golden::make_view_setup(pair), 2.5);
  struct Mode {
    DepthTest t0, t1;
    DepthCombine c;
  };
  using enum DepthTest;
  const Mode modes[] = {
      {Greater, Less, DepthCombine::And},       {Less, Less, DepthCombine::And},
      {Less, GreaterEqual, DepthCombine::Or},   {GreaterEqual, Less, DepthCombine::Xor},
      {NotEqual, LessEqual, DepthCombine::And}, {Never, Less, DepthCombine::Or}};
  for (const Mode& m : modes) {
    pair.depth.buffer[0].test = m.t0;
    pair.depth.buffer[1].test = m.t1;
    pair.depth.combine = m.c;
    SCOPED_TRACE("D0 test " + std::to_string(int(m.t0)) + ", D1 test " + std::to_string(int(m.t1)) +
                 ", combine " + std::to_string(int(m.c)));
    EXPECT_GT(cycle_check::check_scene(pair), 0);
  }
}

// neghip with a far bound (D1, test less). A ray stops at its first sample at or behind the
// bound: fewer samples are tested and composited, so the frame takes fewer cycles. A section
// ends early once every one of its rays has stopped; then its remaining slabs are not fetched.
// At half the depth range (2^23) the rays at the volume's silhouette never reach the bound, so
// few sections end; at a quarter (2^22), in front of the volume's centre, most rays stop near
// their entry and sections end: fewer voxel bursts too. Rays are stopped by depth only with
// the bound. The stamps read are D1's alone: each stamp of the image once (sections tile the
// image), ceil(16 B / burst) bursts each. Identity with the functional tier at 2^23 over every
// configuration (through the command stream) and on the chip driven directly.
TEST(DepthChip, ANearFarBoundSavesCyclesAndBursts) {
  VPSIM_REQUIRE_DATA(test::data_dir() / "neghip" / "neghip.slc");
  const auto path = test::source_root() / "testbench" / "regress" / "neghip" / "scene.yaml";
  const Scene open = load_scene(path);
  const Scene half =
      load_scene(path, {"depth_buffers.d1.test=less", "depth_buffers.d1.clear=8388608"});
  const Scene quarter =
      load_scene(path, {"depth_buffers.d1.test=less", "depth_buffers.d1.clear=4194304"});
  const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {});
  sequencer::Chip a(open, cfg, pipelines::DatapathConfig{});
  sequencer::Chip b(half, cfg, pipelines::DatapathConfig{});
  sequencer::Chip q(quarter, cfg, pipelines::DatapathConfig{});
  const sequencer::FrameReport ra = a.run(), rb = b.run(), rq = q.run();
  auto v = [](const sequencer::Chip& c, const char* k) {
    return c.stats().value(c.frame_stats(), k);
  };
  EXPECT_LT(rb.cycles, ra.cycles);
  EXPECT_LT(rq.cycles, ra.cycles);
  EXPECT_LT(v(q, "chip.voxel_stepper.bursts"), v(a, "chip.voxel_stepper.bursts"));
  EXPECT_LE(v(b, "chip.voxel_stepper.bursts"), v(a, "chip.voxel_stepper.bursts"));
  // The saving is the depth tests': the scene has no ERT, so every section that ends early
  // ends by the stop rule, and its slices, slabs and bursts are counted under chip.depth.*,
  // none under chip.ert.*; the bursts not sent are the bursts the frame does not read.
  ASSERT_FALSE(quarter.ert.enabled);
  EXPECT_GT(v(q, "chip.depth.sections_ended"), 0u);
  EXPECT_GT(v(q, "chip.depth.slices_skipped"), 0u);
  EXPECT_GT(v(q, "chip.depth.bursts_skipped"), 0u);
  EXPECT_GT(v(q, "chip.depth.zinterp_cycles_saved"), 0u);
  EXPECT_EQ(q.stats().formula_value(q.frame_stats(), "chip.depth.bytes_saved"),
            double(v(q, "chip.depth.bursts_skipped") * cfg.memory.geometry().burst_bytes()));
  EXPECT_EQ(v(a, "chip.voxel_stepper.bursts") - v(q, "chip.voxel_stepper.bursts"),
            v(q, "chip.depth.bursts_skipped"));
  for (const char* k :
       {"chip.ert.sections_ended", "chip.ert.slices_skipped", "chip.ert.slabs_skipped",
        "chip.ert.bursts_skipped", "chip.ert.bursts_discarded", "chip.ert.zinterp_cycles_saved",
        "chip.samples.skipped_ert"})
    EXPECT_EQ(v(q, k), 0u) << k;
  EXPECT_EQ(rq.sections_ended, 0u);
  EXPECT_EQ(rq.sections_ended_depth, v(q, "chip.depth.sections_ended"));
  EXPECT_GT(rb.rays_stopped_depth, 0u);
  EXPECT_EQ(ra.rays_stopped_depth, 0u);
  const uint64_t stamps =
      (uint64_t(half.camera.width) + 1) / 2 * ((uint64_t(half.camera.height) + 1) / 2);
  const uint64_t bb = cfg.memory.geometry().burst_bytes();
  EXPECT_EQ(v(b, "chip.depth.stamps"), stamps);
  EXPECT_EQ(v(b, "chip.depth.stamp_bursts"), stamps * ((16 + bb - 1) / bb));
  EXPECT_EQ(v(b, "chip.depth.stamp_bytes"), v(b, "chip.depth.stamp_bursts") * bb);
  const FunctionalResult f = render_functional(half, {});
  EXPECT_EQ(b.image().codes, f.codes);
  EXPECT_EQ(rb.samples, f.stats.samples);
  EXPECT_EQ(rb.samples_failed_depth, f.stats.samples_failed_depth);
  EXPECT_EQ(rb.rays_stopped_depth, f.stats.rays_stopped_depth);
  EXPECT_EQ(rb.skipped_ert + rb.skipped_depth,
            f.stats.samples_skipped_ert + f.stats.samples_skipped_depth);
  EXPECT_GT(cycle_check::check_scene(half), 0);
}

// Space leaping with the depth unit (docs/cycle-model.md, "Leaping and the depth tests"): exact
// under the zero-alpha rule and, with the extremum channel alpha, an opacity-weighted blend and
// no colour layers, under the MIP rule; the written buffers' first_hit and termination filters
// too where no ray starts at or above the threshold and takes samples. On a 32³ phantom with
// empty margins the chip with blocks of 4 gives the functional image and written codes and the
// chip's without leaping, leaving samples out: a far bound and a depth slab; both filters
// written with a far bound and early termination on; termination written with a front layer
// below the threshold (termination off), and above it on every third pixel with termination on
// (those rays take no sample); MIP with a depth slab and both filters written; back to front
// with a far bound and first_hit written. Its depth counts are those of the samples it tested
// (at most the functional tier's), and positions are conserved. Cut planes leave samples out
// with depth tests too.
TEST(DepthChip, SpaceLeapingWithDepthTestsIsExact) {
  const std::vector<std::string> view = test::oblique_phantom_view();
  const std::vector<std::string> slab = {
      "depth_buffers.d0.test=greater_equal", "depth_buffers.d0.clear=6710886",
      "depth_buffers.d1.test=less", "depth_buffers.d1.clear=10066329"};
  const std::vector<std::string> far = {"depth_buffers.d1.test=less",
                                        "depth_buffers.d1.clear=8388608"};
  const std::vector<std::string> written = {"depth_buffers.d0.write=first_hit",
                                            "depth_buffers.d1.write=termination"};
  auto cat = [](std::initializer_list<std::vector<std::string>> parts) {
    std::vector<std::string> o;
    for (const auto& p : parts) o.insert(o.end(), p.begin(), p.end());
    return o;
  };
  struct Case {
    const char* name;
    std::vector<std::string> more;
    const char* hw;
    double colour_in = -1.0;  // >= 0: a front layer of this value on every third pixel
    int rule = 1;             // chip.leap.rule: 1 zero alpha, 2 MIP
  };
  const Case cases[] = {
      {"far bound", far, "space_leaping.block=4"},
      {"slab", slab, "space_leaping.block=4"},
      {"slab, cut plane", cat({slab, {"cut_planes=[{plane: [1, 0.5, 0.3, -22], thickness: 4}]"}}),
       "space_leaping.block=off", -1.0, 0},
      {"far bound, both filters written, termination on",
       cat({far,
            written,
            {"early_ray_termination.enabled=true", "early_ray_termination.threshold=0.6"}}),
       "space_leaping.block=4"},
      {"termination written, front layer below the threshold",
       {"depth_buffers.d0.write=termination", "early_ray_termination.threshold=0.8"},
       "space_leaping.block=4",
       0.3},
      {"termination written, front layer above the threshold, termination on",
       {"depth_buffers.d0.write=termination", "early_ray_termination.enabled=true",
        "early_ray_termination.threshold=0.6"},
       "space_leaping.block=4",
       0.7},
      {"mip, slab, first_hit written",
       cat({slab,
            {"depth_buffers.d0.write=first_hit", "blend.mode=mip",
             "classification.order=interpolate_first"}}),
       "space_leaping.block=4", -1.0, 2},
      {"back to front, far bound, first_hit written",
       cat({far, {"blend.mode=back_to_front", "depth_buffers.d1.write=first_hit"}}),
       "space_leaping.block=4"}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Scene s = default_scene(cat({view, c.more}));
    if (c.colour_in >= 0.0) {
      const std::size_t np = static_cast<std::size_t>(s.camera.width) * s.camera.height;
      s.depth.colour_in.assign(4 * np, 0.0);
      for (std::size_t i = 0; i < np; i += 3)
        for (int k = 0; k < 4; ++k) s.depth.colour_in[4 * i + k] = c.colour_in;
    }
    const FunctionalResult f = render_functional(s, {});
    const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {c.hw});
    sequencer::Chip chip(s, cfg, pipelines::DatapathConfig{});
    const sequencer::FrameReport r = chip.run();
    sequencer::Chip off(s, sequencer::ChipConfig::load("", {}), pipelines::DatapathConfig{});
    off.run();
    EXPECT_EQ(chip.image().codes, f.codes);
    EXPECT_EQ(chip.image().codes, off.image().codes);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(chip.depth_written(k), f.depth_written[k]) << "D" << k;
      EXPECT_EQ(chip.depth_written(k), off.depth_written(k)) << "D" << k;
    }
    if (s.depth.buffer[0].write != DepthWrite::None) {
      // The written buffer has entries both written and kept (both paths exercised).
      std::size_t kept = 0;
      for (std::size_t i = 0; i < f.depth_written[0].size(); ++i)
        kept += f.depth_written[0][i] == s.depth.buffer[0].at(i) ? 1 : 0;
      EXPECT_GT(kept, 0u);
      EXPECT_LT(kept, f.depth_written[0].size());
    }
    EXPECT_GT(chip.stats().value(chip.frame_stats(), "chip.leap.samples_skipped"), 0u);
    if (c.rule > 0) {
      EXPECT_EQ(chip.stats().formula_value(chip.frame_stats(), "chip.leap.rule"), c.rule);
    }
    const bool tested = sequencer::chip_setup(s, {}).depth.testing();
    if (tested) {
      EXPECT_GT(r.samples_failed_depth, 0u);
    } else {
      EXPECT_EQ(r.samples, f.stats.samples);
    }
    EXPECT_LE(r.samples_failed_depth, f.stats.samples_failed_depth);
    EXPECT_LE(r.rays_stopped_depth, f.stats.rays_stopped_depth);
    EXPECT_EQ(r.samples + r.skipped_ert + r.skipped_depth,
              f.stats.samples + f.stats.samples_skipped_ert + f.stats.samples_skipped_depth);
    EXPECT_EQ(r.samples + r.skipped_ert + r.skipped_depth + r.skipped_leap, r.positions);
  }
}

// What leaping cannot do exactly with the depth unit is refused by name (both keys), and each
// refusal is needed: with the refusal off (ChipFaults::leap_depth_unchecked) the chip leaps and
// a code changes. MIP with depth tests and the extremum channel red (a table whose red is 0
// everywhere): a ray whose samples before a near bound fail holds no sample, and a left-out
// sample (alpha 0) taken as its first keeps out every later one, so that the ray shows
// nothing; leaped, it shows its first stepped sample (3 pixels of this view); unweighted is
// refused too (refusal only). Termination written with a front layer above the threshold and
// termination off: those rays record their first composited sample, of alpha 0 outside the
// phantom, which is left out. Termination written with threshold 0: every ray does.
TEST(DepthChip, SpaceLeapingTheDepthUnitCannotMakeExactIsRefusedByName) {
  const std::vector<std::string> view = test::oblique_phantom_view();
  const std::vector<std::string> mip = {
      "blend.mode=mip", "classification.order=interpolate_first",
      "classification.table.points=[[0,0,0,0,0],[0.05,0,0,0,0],[0.06,0,0.8,0.6,0.5],"
      "[1,0,1,1,1]]",
      "depth_buffers.d0.test=greater_equal", "depth_buffers.d0.clear=5033164"};
  struct Case {
    const char* name;
    std::vector<std::string> more;
    std::vector<std::string> words;
    double colour_in = -1.0;  // >= 0: a front layer of this value on every third pixel
    bool image = false;       // the fault shows in the image (else in the written codes)
    bool fault = true;        // the fault is shown to change a code
  };
  const Case cases[] = {
      {"mip, channel r", {"blend.channel=r"}, {"depth tests", "mip", "blend.channel"}, -1.0, true},
      {"mip, unweighted",
       {"blend.opacity_weighted=false"},
       {"depth tests", "mip", "blend.opacity_weighted"},
       -1.0,
       true,
       false},
      {"termination, front layer above the threshold",
       {"depth_buffers.d0.write=termination", "early_ray_termination.threshold=0.6"},
       {"depth_buffers.d0.write", "colour_in", "early_ray_termination.threshold"},
       0.7},
      {"termination, threshold 0",
       {"depth_buffers.d1.write=termination", "early_ray_termination.threshold=0"},
       {"depth_buffers.d1.write", "early_ray_termination.threshold"}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::vector<std::string> o = view;
    const bool mip_case = std::string(c.name).rfind("mip", 0) == 0;
    if (mip_case) o.insert(o.end(), mip.begin(), mip.end());
    o.insert(o.end(), c.more.begin(), c.more.end());
    Scene s = default_scene(o);
    if (c.colour_in >= 0.0) {
      const std::size_t np = static_cast<std::size_t>(s.camera.width) * s.camera.height;
      s.depth.colour_in.assign(4 * np, 0.0);
      for (std::size_t i = 0; i < np; i += 3)
        for (int k = 0; k < 4; ++k) s.depth.colour_in[4 * i + k] = c.colour_in;
    }
    ASSERT_NE(sequencer::leap_rule(sequencer::chip_setup(s, {})),
              sequencer::LeapBitmap::Rule::None);
    // Blocks of 2 for MIP: the rays it changes (a handful) need fine blocks.
    sequencer::ChipConfig cfg = sequencer::ChipConfig::load(
        "", {mip_case ? "space_leaping.block=2" : "space_leaping.block=4"});
    try {
      sequencer::Chip chip(s, cfg, pipelines::DatapathConfig{});
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), "NotSupported");
      const std::string m = e.what();
      EXPECT_NE(m.find("space_leaping.block"), std::string::npos) << m;
      for (const std::string& w : c.words)
        EXPECT_NE(m.find(w), std::string::npos) << w << ": " << m;
    }
    if (!c.fault) continue;
    cfg.faults.leap_depth_unchecked = true;
    sequencer::Chip bad(s, cfg, pipelines::DatapathConfig{});
    bad.run();
    const FunctionalResult f = render_functional(s, {});
    EXPECT_GT(bad.stats().value(bad.frame_stats(), "chip.leap.samples_skipped"), 0u);
    if (c.image) {
      EXPECT_NE(bad.image().codes, f.codes);
    } else {
      EXPECT_EQ(bad.image().codes, f.codes);
      EXPECT_TRUE(bad.depth_written(0) != f.depth_written[0] ||
                  bad.depth_written(1) != f.depth_written[1]);
    }
  }
}

// ---- the cycle tier writes depth buffers back ----------------------------------------------

// A distance-field sphere (value 128 + 8·(r − |p − c|), clamped; 24³, r = 8) seen obliquely
// on a 31×29 image (odd sizes: the right and bottom stamps are half outside), a step table
// (alpha 0 below 128/255, 0.3 above), so that rays outside the sphere's silhouette composite
// nothing and keep their entries; D0 and D1 hold distinct per-pixel codes (a ramp) so that a
// kept entry is told from a written one and from its neighbour's.
Scene write_scene() {
  Scene s =
      default_scene({"volume.phantom.size=[24,24,24]", "camera.image=[31,29]", "camera.azimuth=25",
                     "camera.elevation=15", "camera.extent=16", "shading.enabled=false",
                     "early_ray_termination.enabled=false", "early_ray_termination.threshold=0.6",
                     "classification.order=interpolate_first", "classification.table.size=256",
                     "classification.table.points=[[0,1,1,1,0],[0.4999,1,1,1,0],"
                     "[0.5001,0.9,0.7,0.4,0.3],[1,0.9,0.7,0.4,0.3]]"});
  s.volume = sphere_volume(*s.volume, 8.0);
  const std::size_t np = static_cast<std::size_t>(s.camera.width) * s.camera.height;
  for (int k = 0; k < 2; ++k) {
    s.depth.buffer[k].codes.resize(np);
    for (std::size_t i = 0; i < np; ++i)
      s.depth.buffer[k].codes[i] = static_cast<uint32_t>(1000 + 7919 * i + 3 * k);
  }
  return s;
}

// A handful of the identity configurations (the new cases stay cheap): the defaults; one
// pipeline with 16×16 sections and closed rows; eight pipelines on 16 channels with 16×16
// sections; one accumulator bank (back-pressure); every sample's arithmetic computed.
std::vector<std::size_t> write_configurations() {
  const std::vector<std::vector<std::string>> want = {
      {},
      {"pipelines=1", "section.width=16", "section.height=16", "memory.row_policy=closed"},
      {"pipelines=8", "memory.channels=16", "section.width=16", "section.height=16"},
      {"pipelines=8", "buffers.accumulator_banks=1"},
      {"sim.inert_samples=compute"}};
  const auto all = cycle_check::configurations();
  std::vector<std::size_t> out;
  for (const auto& w : want)
    for (std::size_t i = 0; i < all.size(); ++i)
      if (all[i] == w) out.push_back(i);
  EXPECT_EQ(out.size(), want.size());
  return out;
}

// The chip writes D0, D1 back through the DDR model and the host reads them back: image and
// written codes equal the functional tier's bit for bit (cycle_check::check_scene compares
// the digest, which covers the written codes, and each written buffer code by code), over a
// few configurations, through the command stream (DMA_READ of spaces 13, 14). The settings:
// D0 first_hit and D1 termination, neither tested (the chip reads their stamps only for the
// kept entries); D1 tested (less, a plane through the sphere) and written first_hit with D0
// termination and early termination on; and back-to-front with D1 first_hit (the front-most
// sample with alpha > 0); and D0 termination with a front layer above the threshold on some
// pixels. Each writes some pixels and keeps others (checked here, so that both paths are
// exercised).
TEST(DepthChipWrite, CycleWritesTheFunctionalCodesBackOverConfigurations) {
  const std::vector<std::size_t> which = write_configurations();
  Scene a = write_scene();
  a.depth.buffer[0].write = DepthWrite::FirstHit;
  a.depth.buffer[1].write = DepthWrite::Termination;
  Scene b = write_scene();
  b.depth.buffer[1].test = DepthTest::Less;
  b.depth.buffer[1].codes.clear();
  b.depth.buffer[1].clear = static_cast<uint32_t>(std::nearbyint(0.5 * kFull));
  b.depth.buffer[1].write = DepthWrite::FirstHit;
  b.depth.buffer[0].write = DepthWrite::Termination;
  b.ert.enabled = true;
  Scene c = write_scene();
  c.blend.mode = BlendMode::BackToFront;
  c.depth.buffer[1].write = DepthWrite::FirstHit;
  // A front layer of alpha 0.7 on every third pixel (above the threshold 0.6, termination
  // off): termination records those rays' first composited sample, of alpha 0 outside the
  // sphere (so the chip must not skip it as inert).
  Scene d = write_scene();
  d.depth.buffer[0].write = DepthWrite::Termination;
  const std::size_t np = d.depth.buffer[0].codes.size();
  d.depth.colour_in.assign(4 * np, 0.0);
  for (std::size_t i = 0; i < np; i += 3)
    for (int k = 0; k < 4; ++k) d.depth.colour_in[4 * i + k] = 0.7;
  // The bit-true case with written buffers (its digest holds the written codes in every tier
  // and the identity loops): it too writes some pixels of each buffer and keeps others.
  Scene bt = load_scene(test::bittrue_dir() / "phantom_depth_first_hit_write" / "scene.yaml");
  for (const Scene* sc : {&a, &b, &c, &d, &bt}) {
    SCOPED_TRACE(sc == &bt ? "bit-true case" : "scene " + std::to_string(sc - &a));
    const FunctionalResult f = render_functional(*sc, {});
    for (int k = 0; k < 2; ++k) {
      if (sc->depth.buffer[k].write == DepthWrite::None) continue;
      std::size_t kept = 0, written = 0;
      for (std::size_t i = 0; i < f.depth_written[k].size(); ++i)
        (f.depth_written[k][i] == sc->depth.buffer[k].at(i) ? kept : written) += 1;
      EXPECT_GT(kept, 0u) << "D" << k;
      EXPECT_GT(written, 0u) << "D" << k;
    }
    if (sc != &bt) {
      EXPECT_EQ(cycle_check::check_scene(*sc, {}, which), static_cast<int>(which.size()));
    }
  }
}

// The chip driven directly: the written codes as the host reads them from board memory equal
// the functional tier's; the write-back's counters are its stamps (every stamp of the image
// once per written buffer: sections tile the image), ceil(16 B / burst) bursts each, and those
// bytes are board-memory writes (memory.total.bytes_written = image bytes + write-back bytes).
// The faults the tests exist to catch: each written code one pixel off in x within its stamp,
// and one write-back burst not sent; both leave the image as it was and change the buffers.
TEST(DepthChipWrite, WriteBackCountersAndTheFaultsItCatches) {
  Scene s = write_scene();
  s.depth.buffer[0].write = DepthWrite::FirstHit;
  s.depth.buffer[1].write = DepthWrite::Termination;
  const FunctionalResult f = render_functional(s, {});
  const sequencer::ChipConfig cfg = sequencer::ChipConfig::load("", {});
  sequencer::Chip chip(s, cfg, pipelines::DatapathConfig{});
  chip.run();
  EXPECT_EQ(chip.image().codes, f.codes);
  for (int k = 0; k < 2; ++k) EXPECT_EQ(chip.depth_written(k), f.depth_written[k]) << "D" << k;
  auto v = [](const sequencer::Chip& ch, const char* key) {
    return ch.stats().value(ch.frame_stats(), key);
  };
  const uint64_t stamps =
      (uint64_t(s.camera.width) + 1) / 2 * ((uint64_t(s.camera.height) + 1) / 2);
  const uint64_t bb = cfg.memory.geometry().burst_bytes();
  EXPECT_EQ(v(chip, "chip.depth.write_stamps"), 2 * stamps);
  EXPECT_EQ(v(chip, "chip.depth.write_bursts"), 2 * stamps * ((16 + bb - 1) / bb));
  EXPECT_EQ(v(chip, "chip.depth.write_bytes"), v(chip, "chip.depth.write_bursts") * bb);
  EXPECT_EQ(v(chip, "memory.total.bytes_written"),
            v(chip, "chip.pixel_writer.bytes") + v(chip, "chip.depth.write_bytes"));
  // Both buffers are read (for their kept entries) though neither is tested.
  EXPECT_EQ(v(chip, "chip.depth.stamps"), stamps);
  EXPECT_EQ(v(chip, "chip.depth.stamp_bursts"), 2 * stamps * ((16 + bb - 1) / bb));
  for (const char* fault : {"shift", "drop"}) {
    SCOPED_TRACE(fault);
    sequencer::ChipConfig bad = cfg;
    (std::string(fault) == "shift" ? bad.faults.depth_write_shift : bad.faults.depth_write_drop) =
        true;
    sequencer::Chip c(s, bad, pipelines::DatapathConfig{});
    c.run();
    EXPECT_EQ(c.image().codes, f.codes);
    EXPECT_TRUE(c.depth_written(0) != f.depth_written[0] ||
                c.depth_written(1) != f.depth_written[1]);
  }
}

}  // namespace
}  // namespace vpsim
