// Unit tests of the pure stage functions of pipelines/ against exact arithmetic, with the
// tolerances derived in docs/datapath.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "pipelines/classifier.h"
#include "pipelines/compositor.h"
#include "pipelines/dda.h"
#include "pipelines/field.h"
#include "pipelines/gradient_correction.h"
#include "pipelines/gradient_magnitude.h"
#include "pipelines/interpolate.h"
#include "pipelines/opacity_correction.h"
#include "pipelines/reflectance_map.h"
#include "rtl_models/uint.h"

namespace vpsim::pipelines {
namespace {

// ---- Field extraction ------------------------------------------------------------------

TEST(FieldExtractor, UnsignedFractionWidenNarrowMatchesRtlModelsExhaustively) {
  for (int n = 4; n <= 16; ++n) {
    const uint32_t max = (1u << n) - 1;
    for (uint32_t c = 0; c <= max; ++c) {
      const uint32_t v = ufrac_to_16(c, n);
      // Within one 16-bit LSB of the exact value c / (2^n - 1); ends exact.
      EXPECT_LE(std::abs(v / 65535.0 - static_cast<double>(c) / max), 1.0 / 65535.0 + 1e-15);
      if (c == 0) {
        EXPECT_EQ(v, 0u);
      }
      if (c == max) {
        EXPECT_EQ(v, 65535u);
      }
    }
  }
  for (uint32_t c = 0; c < 16; ++c)
    EXPECT_EQ(ufrac_to_16(c, 4), rtl::ufrac_widen<16>(rtl::UInt<4>::from_raw(c)).raw());
  for (uint32_t c = 0; c < 4096; ++c)
    EXPECT_EQ(ufrac_to_16(c, 12), rtl::ufrac_widen<16>(rtl::UInt<12>::from_raw(c)).raw());
}

TEST(FieldExtractor, FieldAtPositionAndIntegerFormat) {
  const FieldExtractor hi{12, 4, true}, lo{0, 12, false};
  EXPECT_EQ(hi(0xF123u), 65535u);
  EXPECT_EQ(hi(0x1FFFu), 0x1111u);
  EXPECT_EQ(lo(0xFABCu), 0xABCu);
}

TEST(GradientEstimator, CentralDifferenceIsExactSigned17Bit) {
  EXPECT_EQ(central_difference(65535, 0), 65535);
  EXPECT_EQ(central_difference(0, 65535), -65535);
  EXPECT_EQ(central_difference(7, 7), 0);
}

// ---- DDA ----------------------------------------------------------------------------------

TEST(PositionDda, DriftAfter2048SlicesAnd4096StepsStaysUnderTheBound) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> inc(-2.0, 2.0), org(-3000.0, 3000.0);
  const int f = DatapathConfig{}.position_frac;
  double worst = 0.0;
  for (int t = 0; t < 2000; ++t) {
    const double o = org(rng), dx = inc(rng), dy = inc(rng), dz = inc(rng);
    const DdaAxis a = DdaAxis::make(o, dx, dy, dz, f);
    const int64_t xs = 4095, ys = 4095, zs = 2047;
    const double exact = o + zs * dz + ys * dy + xs * dx;
    const double err = std::abs(std::ldexp(static_cast<double>(a.at(xs, ys, zs)), -f) - exact);
    worst = std::max(worst, err);
    ASSERT_LE(err, dda_drift_bound(xs, ys, zs, f) + 1e-9);
  }
  EXPECT_LE(dda_drift_bound(4095, 4095, 2047, f), 1.0 / 16.0);
  EXPECT_LE(dda_drift_bound(4095, 4095, 2047, f), 0.005);
  RecordProperty("worst_drift_voxels", std::to_string(worst));
}

// ---- Interpolation ------------------------------------------------------------------------

TEST(Interpolator, LerpIsTheExactValueRoundedHalfEven) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int32_t> val(-131071, 131071);
  for (int wb : {1, 4, 12, 16}) {
    std::uniform_int_distribution<int32_t> wd(0, (1 << wb) - 1);
    for (int t = 0; t < 20000; ++t) {
      const int64_t a = val(rng), b = val(rng), w = wd(rng);
      const double exact = a + std::ldexp(static_cast<double>(w * (b - a)), -wb);
      const int64_t r = lerp_code(a, b, w, wb);  // NOLINT
      ASSERT_LE(std::abs(r - exact), 0.5) << a << " " << b << " " << w;
      if (std::abs(r - exact) == 0.5) {
        ASSERT_EQ(r % 2, 0);
      }
    }
  }
  EXPECT_EQ(lerp_code(5, 9, 0, 12), 5);
  EXPECT_EQ(lerp_code(5, 9, 0, 12, 4), 80);
}

TEST(Interpolator, BranchFreeHalfEvenMatchesTheRtlQuantiser) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int64_t> num(-(int64_t{1} << 61), int64_t{1} << 61);
  for (int t = 0; t < 200000; ++t) {
    // Full-range values and small ones (where ties and the sign matter most).
    const int64_t x = t % 2 ? num(rng) : num(rng) >> (t % 60);
    const int d = 1 + t % 62;
    ASSERT_EQ(round_shift_half_even(x, d),
              rtl::detail::shift_right_round<rtl::Rounding::RoundHalfEven>(x, d))
        << x << " / 2^" << d;
  }
  // Exact ties on both sides of zero.
  for (int d = 1; d <= 20; ++d)
    for (int64_t k = -40; k <= 40; ++k) {
      const int64_t x = (2 * k + 1) * (int64_t{1} << (d - 1));
      ASSERT_EQ(round_shift_half_even(x, d),
                rtl::detail::shift_right_round<rtl::Rounding::RoundHalfEven>(x, d));
    }
}

TEST(Interpolator, CellWeightRoundsThePositionAndCarries) {
  const int pf = 20, wb = 12;
  // 2.99999 rounds to 3.0: next cell, weight 0.
  CellWeight c = cell_weight(static_cast<int64_t>(2.99999 * (1 << pf)), pf, wb, 10);
  EXPECT_EQ(c.i0, 3);
  EXPECT_EQ(c.w, 0);
  EXPECT_EQ(c.i1, 3);
  c = cell_weight(int64_t{9} << pf, pf, wb, 10);  // the last voxel: no neighbour
  EXPECT_EQ(c.i0, 9);
  EXPECT_EQ(c.i1, 9);
  c = cell_weight((int64_t{4} << pf) + (1 << (pf - 1)), pf, wb, 10);
  EXPECT_EQ(c.i0, 4);
  EXPECT_EQ(c.w, 1 << (wb - 1));
}

// Trilinear interpolation bound: position error e_p (weights: 2^-(wb+1), plus DDA drift)
// moves the value by at most e_p·|Δ| per axis; each of the 3 lerp levels rounds by 1/2 LSB.
// cell_weight takes the default widths as constants (Width<N>): the numbers of its definition,
// the position rounded half even to wb fraction bits, split into cell and weight.
TEST(Interpolator, CellWeightAtTheDefaultWidthsIsThePlainRounding) {
  constexpr int pf = kDefaultWidths.position_frac, wb = kDefaultWidths.weight_bits;
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int64_t> pos(-(int64_t{1} << pf), int64_t{4096} << pf);
  for (int t = 0; t < 200000; ++t) {
    int64_t p = pos(rng);
    if (t % 4 == 0) p = ((p >> (pf - wb)) << (pf - wb)) + (int64_t{1} << (pf - wb - 1));  // a tie
    const int64_t q = rtl::detail::shift_right_round<rtl::Rounding::RoundHalfEven>(p, pf - wb);
    const CellWeight c = cell_weight(p, pf, wb, 4096);
    ASSERT_EQ(c.i0, q >> wb) << p;
    ASSERT_EQ(c.w, q & ((int64_t{1} << wb) - 1)) << p;
    ASSERT_EQ(c.i1, c.w ? c.i0 + 1 : c.i0) << p;
  }
}

TEST(Interpolator, BilinearErrorWithinPositionAndRoundingBound) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int32_t> val(0, 65535);
  std::uniform_real_distribution<double> frac(0.0, 1.0);
  const int pf = 20, wb = 12, up = 4;
  for (int t = 0; t < 20000; ++t) {
    const int64_t v[4] = {val(rng), val(rng), val(rng), val(rng)};
    const double fx = frac(rng), fy = frac(rng);
    const CellWeight cx = cell_weight(register_code(fx, pf), pf, wb, 2);
    const CellWeight cy = cell_weight(register_code(fy, pf), pf, wb, 2);
    auto at = [&](int i, int j) { return v[2 * j + i] << up; };
    const int64_t r = lerp_code(lerp_code(at(cx.i0, cy.i0), at(cx.i1, cy.i0), cx.w, wb),
                                lerp_code(at(cx.i0, cy.i1), at(cx.i1, cy.i1), cx.w, wb), cy.w, wb);
    const double ex = (1 - fy) * ((1 - fx) * v[0] + fx * v[1]) + fy * ((1 - fx) * v[2] + fx * v[3]);
    const double pos_err = std::ldexp(1.0, -(wb + 1)) + std::ldexp(1.0, -(pf + 1));
    const double bound = 2 * pos_err * 65535.0 + 1.0 * std::ldexp(1.0, -up);
    ASSERT_LE(std::abs(std::ldexp(static_cast<double>(r), -up) - ex), bound);
  }
}

// The cycle tier's inert test without interpolation (SampleDatapath::interpolate_early) rests
// on this: a bilinear interpolation's result lies between the least and the greatest of its
// four corners, for every weight, with the three RHE roundings.
TEST(Interpolator, BilinearLiesBetweenItsCorners) {
  std::mt19937 rng(13);
  for (int wb : {1, 2, 12, 16, 24}) {
    const int32_t wmax = (1 << wb) - 1;
    std::uniform_int_distribution<int32_t> wd(0, wmax);
    for (int64_t range : {int64_t{3}, int64_t{1} << 20, int64_t{1} << 28}) {
      std::uniform_int_distribution<int64_t> val(0, range);
      for (int t = 0; t < 20000; ++t) {
        int64_t v[4];
        for (int64_t& x : v) x = t % 3 == 0 ? range * (val(rng) & 1) : val(rng);  // ends too
        const int64_t wx = t % 5 == 0 ? wmax : wd(rng), wy = t % 7 == 0 ? wmax : wd(rng);
        const int64_t r = lerp_code(lerp_code(v[0], v[1], wx, wb), lerp_code(v[2], v[3], wx, wb),
                                    wy, wb);
        ASSERT_GE(r, std::min({v[0], v[1], v[2], v[3]})) << wb << " " << t;
        ASSERT_LE(r, std::max({v[0], v[1], v[2], v[3]})) << wb << " " << t;
      }
    }
  }
}

// The sample stepper's bilinear interpolation four channels at a time (bilinear4, SSE2 where
// the target has it) against its scalar definition, bilinear_code, and that against lerp_code
// (docs/datapath.md's formula): every weight width, codes over the whole int32 range (records
// hold at most 2^28 in magnitude; the four-lane form is exact for any code), the extremes of
// the codes and the weights, and the default width as a constant.
TEST(Interpolator, Bilinear4IsBilinearCodeInEveryChannel) {
  std::mt19937_64 rng(17);
  constexpr int32_t kLo = std::numeric_limits<int32_t>::min();
  constexpr int32_t kHi = std::numeric_limits<int32_t>::max();
  const int32_t extremes[] = {kLo, kLo + 1, -(1 << 20), -1, 0, 1, (1 << 20) - 1, kHi - 1, kHi};
  std::uniform_int_distribution<int32_t> any(kLo, kHi);
  std::uniform_int_distribution<int32_t> record(-(1 << 21), 1 << 21);
  std::uniform_int_distribution<int> pick(0, 8);
  for (int wb = 1; wb <= 24; ++wb) {
    const int32_t wmax = (1 << wb) - 1;
    std::uniform_int_distribution<int32_t> wd(0, wmax);
    for (int t = 0; t < 20000; ++t) {
      int32_t c[4][4];
      for (auto& rec : c)
        for (int32_t& v : rec)
          v = t % 4 == 0 ? extremes[pick(rng)] : (t % 4 == 1 ? any(rng) : record(rng));
      const int32_t wx = t % 5 == 0 ? wmax : (t % 7 == 0 ? 0 : wd(rng));
      const int32_t wy = t % 3 == 0 ? wmax : (t % 11 == 0 ? 0 : wd(rng));
      int32_t out[4], out12[4];
      bilinear4(c[0], c[1], c[2], c[3], wx, wy, wb, out);
      if (wb == 12) bilinear4(c[0], c[1], c[2], c[3], wx, wy, Width<12>{}, out12);
      for (int k = 0; k < 4; ++k) {
        const int64_t r = lerp_code(lerp_code(c[0][k], c[1][k], wx, wb),
                                    lerp_code(c[2][k], c[3][k], wx, wb), wy, wb);
        ASSERT_EQ(bilinear_code(c[0][k], c[1][k], c[2][k], c[3][k], wx, wy, wb), r)
            << wb << " " << t << " " << k;
        ASSERT_EQ(out[k], r) << wb << " " << t << " " << k;
        if (wb == 12) {
          ASSERT_EQ(out12[k], r) << t << " " << k;
        }
      }
    }
  }
}

// ---- Classification ------------------------------------------------------------------------

ClassTable ramp_table(int n) {
  ClassTable t;
  t.entries.resize(n);
  for (int i = 0; i < n; ++i) {
    auto& e = t.entries[i];
    e.r = static_cast<uint8_t>(i * 255 / (n - 1));
    e.g = static_cast<uint8_t>(255 - e.r);
    e.b = static_cast<uint8_t>((i * 7) & 255);
    e.a = static_cast<uint16_t>(i * 4095 / (n - 1));
  }
  return t;
}

TEST(Classifier, TableIndexIsTheRoundedExactPositionForEveryValue) {
  for (int n : {256, 4096})
    for (int up : {0, 4}) {
      const Classifier c(ramp_table(n), true, up, 16);
      for (int64_t v = 0; v < (int64_t{65536} << up); v += (up ? 3 : 1)) {
        // exact: round(v (n-1) / (65535 2^up)), no ties possible except at exact halves
        const int64_t num = 2 * v * (n - 1) + (int64_t{65535} << up);
        const int64_t den = 2 * (int64_t{65535} << up);
        ASSERT_EQ(c.index(v), std::min<int64_t>(num / den, n - 1)) << n << " " << up << " " << v;
      }
    }
}

TEST(Classifier, ExpanderEndsAreExactAndWithinHalfLsb) {
  ClassTable t;
  t.entries = {{0, 0, 0, 0}, {255, 128, 1, 4095}, {17, 200, 254, 1}};
  const Classifier c(t, true, 0, 16);
  EXPECT_EQ(c.entry(0)[3], 0);
  EXPECT_EQ(c.entry(1)[0], 65536);
  EXPECT_EQ(c.entry(1)[3], 65536);
  EXPECT_LE(std::abs(c.entry(2)[3] - 65536.0 / 4095.0), 0.5);
  EXPECT_LE(std::abs(c.entry(2)[1] - 200.0 * 65536.0 / 255.0), 0.5);
}

TEST(Classifier, UnsignedIntegerFieldIndexesByValueAndSaturates) {
  const Classifier c(ramp_table(256), false, 4, 16);
  EXPECT_EQ(c.index(17 << 4), 17);
  EXPECT_EQ(c.index((17 << 4) + 8), 18);  // half up
  EXPECT_EQ(c.index(int64_t{4000} << 4), 255);
}

TEST(Classifier, OpacityWeightedColourRoundTrip) {
  const int f = 16;
  for (int64_t a : {int64_t{1}, int64_t{16}, int64_t{30000}, int64_t{65536}})
    for (int64_t col : {int64_t{0}, int64_t{12345}, int64_t{65536}}) {
      const int64_t ac = weight_color(a, col, f);
      const int64_t back = unweight_color(ac, a, f);
      // (a·c rounded by ≤ 1/2 LSB) / a: error ≤ 2^f / (2a) + 1/2 LSB
      EXPECT_LE(std::abs(back - col), 65536.0 / (2.0 * a) + 0.5 + 1e-9) << a << " " << col;
    }
  EXPECT_EQ(unweight_color(100, 0, f), 0);
}

// ---- Opacity correction --------------------------------------------------------------------

TEST(OpacityCorrector, EntriesWithinHalfLsbAndEndsExact) {
  for (double e : {0.125, 0.5, 1.0, 2.0, 8.0}) {
    const OpacityCorrector oc(true, e, 12, 16);
    const auto& t = oc.table();
    ASSERT_EQ(t.size(), 4096u);
    EXPECT_EQ(t.front(), 0);
    EXPECT_EQ(t.back(), 65536);
    for (int i = 0; i < 4096; ++i)
      ASSERT_LE(std::abs(t[i] - 65536.0 * corrected_opacity(i / 4095.0, e)), 0.5 + 1e-9);
    // An expanded 12-bit alpha indexes its own entry.
    for (int a = 0; a < 4096; ++a) {
      const int64_t code = (2 * int64_t{a} * 65536 + 4095) / (2 * 4095);
      ASSERT_EQ(oc(code), t[a]);
    }
  }
  const OpacityCorrector off(false, 8.0, 12, 16);
  EXPECT_EQ(off(1234), 1234);
}

TEST(OpacityCorrector, SamplingFactorEightKeepsTheSmallestAlpha) {
  const OpacityCorrector oc(true, 1.0 / 8.0, 12, 16);
  // 1 - (1 - 1/4095)^(1/8) = 1/32760: a 12-bit entry would round it to 0.
  EXPECT_GT(oc.table()[1], 0);
  EXPECT_LE(std::abs(oc.table()[1] - 65536.0 / 32760.0), 0.5);
}

// ---- Gradient correction and illumination --------------------------------------------------

TEST(GradientCorrector, DirectionMatchesDoubleForAnisotropyAndShear) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<int32_t> d(-65535 * 16, 65535 * 16);
  const dmat3 g = glm::transpose(dmat3(10.0, 0.3, -0.7, 0.0, 1.0, 0.25, 0.0, 0.0, 4.0));
  const GradientCorrector gc(g, false, 16);
  EXPECT_EQ(gc.multiplies(), 6);
  for (int t = 0; t < 20000; ++t) {
    const int32_t v[3] = {d(rng), d(rng), d(rng)};
    const auto out = gc.apply(v);
    std::array<int32_t, 3> n{};
    if (!block_normalise(out, n)) {
      ASSERT_TRUE(v[0] == 0 && v[1] == 0 && v[2] == 0);
      continue;
    }
    const dvec3 ex = glm::normalize(g * dvec3(v[0], v[1], v[2]));
    const dvec3 got = glm::normalize(dvec3(n[0], n[1], n[2]));
    // Coefficients: relative 2^-17 of the largest entry; block-float: 2^-15 of the largest
    // component. Their effect on the unit direction stays below 1e-3 for this conditioning.
    ASSERT_LE(glm::length(got - ex), 1e-3);
  }
}

TEST(GradientCorrector, ZeroAndMaximalGradients) {
  const GradientCorrector gc(dmat3(1.0), true, 16);
  EXPECT_EQ(gc.multiplies(), 3);
  std::array<int32_t, 3> n;
  const int32_t zero[3] = {0, 0, 0};
  EXPECT_FALSE(block_normalise(gc.apply(zero), n));  // no direction, never a division
  const int32_t maxg[3] = {65535 << 12, -(65535 << 12), 65535 << 12};
  ASSERT_TRUE(block_normalise(gc.apply(maxg), n));
  EXPECT_EQ(n[0], -n[1]);
  EXPECT_GE(std::abs(n[0]), 1 << 14);
  EXPECT_LT(std::abs(n[0]), 1 << 15);
}

TEST(ReflectanceMap, LookupNearTheExactPhongTerms) {
  Shading s;
  s.enabled = true;
  s.lights = {Light{dvec3(-0.4, 0.5, 1.0), 1.0}};
  s.material = Material{};
  const PhongTerms terms = make_phong_terms(s, dvec3(0, 0, 1), dmat3(1.0));
  DatapathConfig cfg;
  ReflectanceMap map(terms, cfg);
  std::mt19937 rng(23);
  std::normal_distribution<double> nd;
  double worst_kd = 0.0, worst_ks = 0.0;
  for (int t = 0; t < 20000; ++t) {
    const dvec3 n = glm::normalize(dvec3(nd(rng), nd(rng), nd(rng)));
    const double m = std::max({std::abs(n.x), std::abs(n.y), std::abs(n.z)});
    std::array<int32_t, 3> c;
    for (int i = 0; i < 3; ++i) c[i] = static_cast<int32_t>(std::lround(n[i] / m * 32000.0));
    const Reflectance r = map.lookup(c);
    double kd, ks;  // light sums: diffuse D and specular S (no material)
    terms.sums(n, kd, ks);
    worst_kd = std::max(worst_kd, std::abs(std::ldexp(double(r.kd), -cfg.rmap_frac) - kd));
    worst_ks = std::max(worst_ks, std::abs(std::ldexp(double(r.ks), -cfg.rmap_frac) - ks));
  }
  // Bilinear on a 32×32 face: texel step h = 2/31 (at most h in angle). Smooth parts: |f''| h²/8;
  // the bidirectional |N·L| has a kink at N·L = 0 where the error is up to I·h/2 (D);
  // S: p(p-1) h²/8 at the lobe peak with p = 20.
  const double h = 2.0 / 31.0;
  EXPECT_LE(worst_kd, h / 2 + 1e-3);
  EXPECT_LE(worst_ks, 20 * 19 * h * h / 8 + 1e-3);
  RecordProperty("worst_kd", std::to_string(worst_kd));
  RecordProperty("worst_ks", std::to_string(worst_ks));
}

TEST(Shader, SaturatesAtOne) {
  const Reflectance r{int64_t{3} << 12, int64_t{1} << 12};
  EXPECT_EQ(shade_channel(65536, 65536, r, 16, 12), 65536);
  EXPECT_EQ(shade_channel(0, 0, r, 16, 12), 0);
}

// ---- Compositing ---------------------------------------------------------------------------

CompositorConfig ftb() {
  CompositorConfig k;
  k.mode = BlendMode::FrontToBack;
  return k;
}

// A uniform slab of n samples of alpha a: A_n = 1 - (1 - a)^n. Each step rounds t·a by at most
// 2^-(F+1) and the error so far is multiplied by (1 - a) ≤ 1, so |A_n - exact| ≤ n·2^-(F+1)
// (plus the expansion of the table alpha, ≤ 2^-(F+1), times the sensitivity n(1-a)^(n-1)).
TEST(Compositor, UniformSlabWithinTheDerivedBound) {
  for (double e : {2.0, 0.125}) {  // sampling factor 0.5 and 8 for the same 16-voxel slab
    const OpacityCorrector oc(true, e, 12, 16);
    const int n = static_cast<int>(16 / e);
    for (int a12 : {1, 2, 7, 100, 1000, 2048, 3000, 4000, 4093, 4094}) {
      const int64_t a = oc((2 * int64_t{a12} * 65536 + 4095) / (2 * 4095));
      RayAccumulator px;
      const Rgba c{65536, 32768, 0, a};
      for (int i = 0; i < n; ++i) composite(px, c, 0, ftb());
      const double exact = 1.0 - std::pow(1.0 - a12 / 4095.0, 16.0);
      const double bound = n * std::ldexp(1.0, -17) * 2 + 16 * std::ldexp(1.0, -17);
      ASSERT_LE(std::abs(px.c[3] / 65536.0 - exact), bound) << e << " " << a12;
      ASSERT_LE(std::abs(px.c[0] / 65536.0 - exact), bound + n * std::ldexp(1.0, -17));
    }
  }
}

TEST(Compositor, AlphaZeroAndOneAndOneLsbAway) {
  RayAccumulator px;
  composite(px, Rgba{65536, 0, 0, 0}, 0, ftb());
  EXPECT_EQ(px.c[3], 0);
  EXPECT_FALSE(px.have_depth);
  composite(px, Rgba{65536, 0, 0, 65536}, 5, ftb());
  EXPECT_EQ(px.c[3], 65536);
  EXPECT_EQ(px.c[0], 65536);
  composite(px, Rgba{0, 65536, 0, 65536}, 9, ftb());  // behind an opaque sample: nothing
  EXPECT_EQ(px.c[1], 0);
  RayAccumulator q;
  composite(q, Rgba{65536, 0, 0, 65535}, 0, ftb());  // one LSB under 1
  EXPECT_EQ(q.c[3], 65535);
  composite(q, Rgba{65536, 0, 0, 65535}, 0, ftb());
  EXPECT_EQ(q.c[3], 65536);  // 1 - 2^-32 rounds to 1.0
}

TEST(Compositor, EarlyRayTerminationThresholdsZeroAndOne) {
  CompositorConfig k = ftb();
  k.ert = true;
  k.ert_code = 0;
  RayAccumulator px;
  EXPECT_TRUE(composite(px, Rgba{0, 0, 0, 0}, 0, k));  // A = 0 >= 0 after the first sample
  k.ert_code = 4095;
  RayAccumulator q;
  EXPECT_FALSE(composite(q, Rgba{0, 0, 0, 65535}, 0, k));
  EXPECT_TRUE(composite(q, Rgba{0, 0, 0, 65535}, 0, k));  // A reaches exactly 1.0
}

TEST(Compositor, SumAndCountSaturates) {
  CompositorConfig k;
  k.mode = BlendMode::SumAndCount;
  k.sum_max = (1 << 12) - 1;
  k.count_max = 3;
  RayAccumulator px;
  for (int i = 0; i < 5; ++i) composite(px, Rgba{0, 0, 0, 65536}, 0, k);
  EXPECT_EQ(px.c[0], 4095);
  EXPECT_EQ(px.c[1], 3);
}

TEST(Compositor, MipKeepsTheFirstOfEqualSamples) {
  CompositorConfig k;
  k.mode = BlendMode::Mip;
  RayAccumulator px;
  composite(px, Rgba{1, 2, 3, 100}, 0, k);
  composite(px, Rgba{9, 9, 9, 100}, 0, k);
  EXPECT_EQ(px.c[0], 1);
  composite(px, Rgba{9, 9, 9, 101}, 0, k);
  EXPECT_EQ(px.c[0], 9);
  k.mode = BlendMode::MinIp;
  composite(px, Rgba{5, 5, 5, 3}, 0, k);
  EXPECT_EQ(px.c[3], 3);
}

// composite takes the default colour fraction as a constant (Width<16>): the same accumulators
// and terminations as its arithmetic with the fraction as a run-time int, in every blend mode.
TEST(Compositor, DefaultColourFractionAsAConstantIsTheRunTimeOne) {
  volatile int run_time_f = kDefaultWidths.color_frac;
  std::mt19937_64 rng(12);
  std::uniform_int_distribution<int64_t> code(0, 65536);
  for (int t = 0; t < 60000; ++t) {
    CompositorConfig k;
    k.mode = BlendMode(t % 7);
    k.weighted = t % 3 != 0;
    k.ert = k.mode == BlendMode::FrontToBack && t % 5 == 0;
    k.ert_code = code(rng) >> 4;
    k.depth_mode = t % 2 ? DepthOutput::FirstNonZero : DepthOutput::Termination;
    RayAccumulator a;
    for (int64_t& v : a.c) v = code(rng);
    a.have_depth = t % 4 == 0;
    a.have_sample = t % 3 == 0;
    RayAccumulator b = a;
    const Rgba c{code(rng), code(rng), code(rng), t % 8 ? code(rng) : 0};
    const int64_t depth = int64_t(code(rng)) << 24;
    ASSERT_EQ(composite(a, c, depth, k), composite_at(b, c, depth, k, int{run_time_f}));
    for (int i = 0; i < 4; ++i) ASSERT_EQ(a.c[i], b.c[i]) << t;
    ASSERT_EQ(a.depth, b.depth);
    ASSERT_EQ(a.done, b.done);
    ASSERT_EQ(a.have_depth, b.have_depth);
    ASSERT_EQ(a.have_sample, b.have_sample);
  }
}

TEST(Compositor, OutputAndDepthCodes) {
  EXPECT_EQ(output_code(65536, 16, 8), 255);
  EXPECT_EQ(output_code(0, 16, 8), 0);
  EXPECT_EQ(output_code(32768, 16, 8), 128);  // 127.5 rounds half up
  EXPECT_EQ(output_code(65536, 16, 16), 65535);
  CompositorConfig k;
  EXPECT_EQ(depth_code(int64_t{1} << 40, k), (1 << 24) - 1);
  EXPECT_EQ(depth_code(-5, k), 0);
  EXPECT_EQ(depth_code(int64_t{1} << 39, k), 1 << 23);  // 0.5 · (2^24 - 1) rounds up
}

TEST(DatapathConfig, SetAndValidate) {
  DatapathConfig c;
  set_datapath_param(c, "weight_bits=10");
  EXPECT_EQ(c.weight_bits, 10);
  EXPECT_THROW(set_datapath_param(c, "weight_bits=40"), Error);
  EXPECT_THROW(set_datapath_param(c, "nonsense=1"), Error);
  set_datapath_param(c, "exact_opacity=1");
  EXPECT_TRUE(c.exact_opacity);
}

}  // namespace
}  // namespace vpsim::pipelines

namespace vpsim::pipelines {
namespace {

TEST(Shader, MaterialAndModulationFactors) {
  const MaterialRegisters m{int64_t{1} << 10, int64_t{3} << 10, int64_t{1} << 11};  // .25 .75 .5
  const Reflectance sums{int64_t{1} << 12, int64_t{1} << 11};                       // D 1, S .5
  const int64_t one = 1 << 12;
  const Reflectance r = apply_material(sums, m, one, one, one, 12, 12);
  EXPECT_EQ(r.kd, int64_t{1} << 12);  // 0.25 + 0.75
  EXPECT_EQ(r.ks, int64_t{1} << 10);  // 0.5 · 0.5
  const Reflectance h = apply_material(sums, m, one / 2, 0, one / 2, 12, 12);
  EXPECT_EQ(h.kd, int64_t{1} << 9);  // 0.125
  EXPECT_EQ(h.ks, int64_t{1} << 9);
}

// apply_material_unmodulated is apply_material at factors 1.0: material registers and light
// sums over their whole U4.rf range, every rf, random cases and the ends.
TEST(Shader, UnmodulatedMaterialIsTheModulatedOneAtOne) {
  constexpr int kGf = GradientMagnitudeUnit::kFactorFrac;
  const int64_t one = int64_t{1} << kGf;
  std::mt19937_64 rng(41);
  for (int rf = 4; rf <= 20; ++rf) {
    const int64_t hi = (int64_t{16} << rf) - 1;
    std::uniform_int_distribution<int64_t> u4(0, hi);
    for (int t = 0; t < 20000; ++t) {
      const bool end = t < 16;  // 0 and the maximum of each operand
      const MaterialRegisters m{end && (t & 1) ? hi : end ? 0 : u4(rng),
                                end && (t & 2) ? hi : end ? 0 : u4(rng),
                                end && (t & 4) ? hi : end ? 0 : u4(rng)};
      const Reflectance sums{end && (t & 8) ? hi : end ? 0 : u4(rng), u4(rng)};
      const Reflectance a = apply_material(sums, m, one, one, one, rf, kGf);
      const Reflectance b = apply_material_unmodulated(sums, m, rf);
      ASSERT_EQ(a.kd, b.kd) << rf << " " << t;
      ASSERT_EQ(a.ks, b.ks) << rf << " " << t;
    }
  }
}

TEST(GradientMagnitudeUnit, MagnitudeAndFactorNearExact) {
  GradientModulation gm;
  gm.opacity = true;
  gm.full_scale = 2.0;
  gm.table = {0.0, 0.5, 1.0};
  const double scale = std::ldexp(1.0, -20);
  GradientMagnitudeUnit u(scale, gm, 256);
  std::mt19937 rng(29);
  std::uniform_int_distribution<int32_t> c(-32767, 32767);
  std::uniform_int_distribution<int> sh(0, 24);
  for (int t = 0; t < 20000; ++t) {
    std::array<int32_t, 3> n{c(rng), c(rng), c(rng)};
    const int s = sh(rng);
    const double m = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]) *
                     std::ldexp(scale, s);
    const int64_t code = u.relative_magnitude(n, s);
    const double exact = std::min(std::ldexp(m / gm.full_scale, 16), std::ldexp(1.0, 30));
    // |n| to 2^-9 (8 fraction bits, rsqrt error < 2^-30), K to 2^-25 relative, u rounded.
    ASSERT_LE(std::abs(code - exact), 0.5 + exact * 1e-6 + std::ldexp(scale, s + 16 - 9) / 2.0)
        << t;
    // Factor: nearest of 256 entries of the ramp: ≤ 1/510 + 2^-13 from the exact ramp.
    const double r = std::min(m / gm.full_scale, 1.0);
    ASSERT_LE(std::abs(u.factor(code) / 4096.0 - r), 1.0 / 510 + std::ldexp(1.0, -13) + 1e-6);
  }
  EXPECT_EQ(u.relative_magnitude({0, 0, 0}, 5), 0);
  EXPECT_EQ(u.factor(0), 0);
  EXPECT_EQ(u.factor(int64_t{1} << 30), 4096);
}

}  // namespace
}  // namespace vpsim::pipelines
