// Reciprocal and reciprocal-square-root units and the normaliser, checked over every input
// of 12- and 16-bit formats against the error bound derived from the seed-table size, the
// iteration count and the internal precision (docs/rtl_models.md, "Reciprocal units").
//
// The bound is recomputed here from its recurrence; the exact reciprocal is an integer
// rational, the exact reciprocal square root a long-double value (relative error ~1e-19,
// far below any bound checked).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "rtl_models/normalize.h"
#include "rtl_models/recip.h"

namespace vpsim::rtl {
namespace {

__extension__ typedef __int128 i128;
using Rd = Rounding;
using Ov = Overflow;

// Relative error bound of the unrounded result after `iterations` steps.
long double recip_bound(int T, int S, int IW, int iterations) {
  const long double u = std::ldexp(1.0L, -IW);
  long double e = std::ldexp(1.0L, -(T + 1)) + std::ldexp(1.0L, -S);
  for (int k = 0; k < iterations; ++k) e = e * e + 2 * u;
  return e;
}
long double rsqrt_bound(int T, int S, int IW, int iterations) {
  const long double u = std::ldexp(1.0L, -IW);
  long double e = std::ldexp(1.0L, -(T + 2)) + std::ldexp(1.0L, -S) + std::ldexp(1.0L, -36);
  for (int k = 0; k < iterations; ++k) e = 1.5L * e * e + 0.5L * e * e * e + 2.5L * (1 + e) * u;
  return e;
}
// Output rounding: < 1 LSB for Truncate, 1/2 LSB for the nearest modes.
template <FixedType Out>
long double out_rounding() {
  return Out::rounding == Rd::Truncate ? 1.0L : 0.5L;
}

struct Observed {
  long double max_rel = 0;        // unrounded relative error
  long double max_lsb = 0;        // output error in LSB
  long double worst_margin = -1;  // max of error / allowed (must stay <= 1)
  std::uint64_t failures = 0;
  std::string first;
};

template <typename Unit, FixedType Out>
Observed check_recip() {
  using In = typename Unit::InType;
  Unit unit;
  Observed o;
  const long double E =
      recip_bound(Unit::table_bits, Unit::seed_frac, Unit::internal_frac, Unit::iterations);
  const long double max_out = static_cast<long double>(Out::max_raw);
  for (std::int64_t X = 1; X <= In::max_raw; ++X) {
    const In x = In::from_raw(X);
    // Exact 1/x in output LSB: 2^(Fin + Fout) / X.
    const long double v = std::ldexp(1.0L, In::frac_bits + Out::frac_bits) / X;
    const ScaledValue s = unit.scaled(x);
    // Unrounded relative error |1 - x * y * 2^-frac|, exactly: |2^(frac+Fin) - X y| / 2^(..).
    const i128 num = (i128{1} << (s.frac + In::frac_bits)) - i128{X} * s.y;
    const long double rel =
        std::ldexp(static_cast<long double>(num < 0 ? -num : num), -(s.frac + In::frac_bits));
    o.max_rel = std::max(o.max_rel, rel);
    const long double got = unit.template compute<Out>(x).raw();
    const long double err = std::fabs(got - std::min(v, max_out));
    const long double allowed = E * v + out_rounding<Out>();
    o.max_lsb = std::max(o.max_lsb, err);
    o.worst_margin = std::max(o.worst_margin, err / allowed);
    if (rel > E || err > allowed) {
      if (++o.failures <= 5)
        o.first += "X=" + std::to_string(X) + " rel=" + std::to_string(double(rel)) +
                   " err=" + std::to_string(double(err)) + "\n";
    }
  }
  EXPECT_EQ(unit.template compute<Out>(In::zero()), Out::max());
  EXPECT_TRUE(unit.scaled(In::zero()).zero_input);
  EXPECT_EQ(unit.seed_table().reads(), 2 * static_cast<std::uint64_t>(In::max_raw));
  return o;
}

template <typename Unit, FixedType Out>
Observed check_rsqrt() {
  using In = typename Unit::InType;
  Unit unit;
  Observed o;
  const long double E =
      rsqrt_bound(Unit::table_bits, Unit::seed_frac, Unit::internal_frac, Unit::iterations);
  const long double max_out = static_cast<long double>(Out::max_raw);
  for (std::int64_t X = 1; X <= In::max_raw; ++X) {
    const In x = In::from_raw(X);
    const long double xv = std::ldexp(static_cast<long double>(X), -In::frac_bits);
    const long double exact = 1.0L / std::sqrt(xv);
    const long double v = std::ldexp(exact, Out::frac_bits);
    const ScaledValue s = unit.scaled(x);
    const long double yv = std::ldexp(static_cast<long double>(s.y), -s.frac);
    const long double rel = std::fabs(1 - yv / exact);
    o.max_rel = std::max(o.max_rel, rel);
    const long double got = unit.template compute<Out>(x).raw();
    const long double err = std::fabs(got - std::min(v, max_out));
    const long double allowed = E * v + out_rounding<Out>() + 1e-12L * v;
    o.max_lsb = std::max(o.max_lsb, err);
    o.worst_margin = std::max(o.worst_margin, err / allowed);
    if (rel > E * (1 + 1e-12L) || err > allowed) {
      if (++o.failures <= 5)
        o.first += "X=" + std::to_string(X) + " rel=" + std::to_string(double(rel)) +
                   " err=" + std::to_string(double(err)) + "\n";
    }
  }
  EXPECT_EQ(unit.template compute<Out>(In::zero()), Out::max());
  return o;
}

// The units under test expose their input format for the checkers.
template <FixedType In, int T, int N, int IW, int S = T + 3>
struct RecipUnit : Reciprocal<In, T, N, IW, S> {
  using InType = In;
};
template <FixedType In, int T, int N, int IW, int S = T + 3>
struct RsqrtUnit : RecipSqrt<In, T, N, IW, S> {
  using InType = In;
};

using In16 = Fixed<16, false, 8, Rd::Truncate, Ov::Wrap>;
using In16f = Fixed<16, false, 16, Rd::Truncate, Ov::Wrap>;
using In12 = Fixed<12, false, 7, Rd::Truncate, Ov::Wrap>;  // odd F: both exponent parities
using Out24 = Fixed<24, false, 16, Rd::RoundHalfEven, Ov::Saturate>;
using Out32t = Fixed<32, false, 24, Rd::Truncate, Ov::Saturate>;
using Out16 = Fixed<16, false, 12, Rd::RoundHalfUp, Ov::Saturate>;
using Out20 = Fixed<20, false, 8, Rd::RoundHalfEven, Ov::Saturate>;

void report(const char* what, const Observed& o, long double bound) {
  ::testing::Test::RecordProperty(std::string(what) + "_max_rel",
                                  std::to_string(double(o.max_rel)));
  std::printf("%-34s bound %.3Le  observed rel %.3Le  max %.3Lf LSB  worst/allowed %.3Lf\n", what,
              bound, o.max_rel, o.max_lsb, o.worst_margin);
}

TEST(RtlRecip, SeedTableOnlyMatchesTableBound) {
  auto o = check_recip<RecipUnit<In16, 8, 0, 24>, Out16>();
  EXPECT_EQ(o.failures, 0u) << o.first;
  // The seed bound is tight: the worst input sits within 20% of 2^-(T+1) + 2^-S.
  const long double E = recip_bound(8, 11, 24, 0);
  EXPECT_GT(o.max_rel, 0.8L * E);
  report("recip T=8 n=0 IW=24", o, E);
}

TEST(RtlRecip, OneIterationAllInputs) {
  auto o = check_recip<RecipUnit<In16, 6, 1, 30>, Out24>();
  EXPECT_EQ(o.failures, 0u) << o.first;
  report("recip T=6 n=1 IW=30 -> 24 bit", o, recip_bound(6, 9, 30, 1));
}

TEST(RtlRecip, TwoIterationsWideInternalAllInputs) {
  auto o = check_recip<RecipUnit<In16f, 4, 2, 40>, Out32t>();  // 128-bit products
  EXPECT_EQ(o.failures, 0u) << o.first;
  report("recip T=4 n=2 IW=40 -> 32 bit", o, recip_bound(4, 7, 40, 2));
}

TEST(RtlRecip, TwelveBitInputOddFraction) {
  auto o = check_recip<RecipUnit<In12, 5, 1, 20>, Out20>();
  EXPECT_EQ(o.failures, 0u) << o.first;
  report("recip 12-bit T=5 n=1 IW=20", o, recip_bound(5, 8, 20, 1));
}

TEST(RtlRecip, ExactPowersOfTwo) {
  // 1/2^k is exact once the iterations converge: 2^-(T+1) squared twice is far below 1 LSB.
  RecipUnit<In16, 6, 2, 30> unit;
  for (int k = 0; k < 16; ++k) {
    const auto r = unit.compute<Out24>(In16::from_raw(std::int64_t{1} << k));
    const long double v = std::ldexp(1.0L, 8 + 16 - k);
    EXPECT_EQ(r.raw(), std::min<long double>(v, Out24::max_raw)) << "k=" << k;
  }
}

TEST(RtlRsqrt, SeedTableOnlyMatchesTableBound) {
  auto o = check_rsqrt<RsqrtUnit<In16, 7, 0, 24>, Out16>();
  EXPECT_EQ(o.failures, 0u) << o.first;
  const long double E = rsqrt_bound(7, 10, 24, 0);
  EXPECT_GT(o.max_rel, 0.7L * E);
  report("rsqrt T=7 n=0 IW=24", o, E);
}

TEST(RtlRsqrt, OneIterationAllInputs) {
  auto o = check_rsqrt<RsqrtUnit<In16, 6, 1, 30>, Out24>();
  EXPECT_EQ(o.failures, 0u) << o.first;
  report("rsqrt T=6 n=1 IW=30 -> 24 bit", o, rsqrt_bound(6, 9, 30, 1));
}

TEST(RtlRsqrt, TwoIterationsWideInternalAllInputs) {
  auto o = check_rsqrt<RsqrtUnit<In16f, 4, 2, 44>, Out32t>();
  EXPECT_EQ(o.failures, 0u) << o.first;
  report("rsqrt T=4 n=2 IW=44 -> 32 bit", o, rsqrt_bound(4, 7, 44, 2));
}

TEST(RtlRsqrt, TwelveBitInputOddFraction) {
  auto o = check_rsqrt<RsqrtUnit<In12, 5, 1, 22>, Out20>();
  EXPECT_EQ(o.failures, 0u) << o.first;
  report("rsqrt 12-bit T=5 n=1 IW=22", o, rsqrt_bound(5, 8, 22, 1));
}

TEST(RtlRsqrt, SeedTableHasBothParities) {
  RsqrtUnit<In16, 4, 1, 24> unit;
  const auto& t = unit.seed_table();
  EXPECT_EQ(t.size, 32u);
  // Seeds decrease along each half and lie in (0.5, 1] * 2^S.
  for (std::size_t i = 0; i < 32; ++i) {
    EXPECT_LE(t.peek(i), 1u << 7);
    EXPECT_GT(t.peek(i), 1u << 6);
    if (i % 16 != 0) {
      EXPECT_LE(t.peek(i), t.peek(i - 1));
    }
  }
  EXPECT_LT(t.peek(16), t.peek(15));  // sqrt(2) apart
}

// ---- Normaliser --------------------------------------------------------------------------

template <FixedType Comp, FixedType Out, FixedType Mag, int T, int N, int IW>
struct NormCheck {
  Normalizer<Comp, Out, Mag, T, N, IW> unit;
  long double E = rsqrt_bound(T, T + 3, IW, N);
  std::uint64_t failures = 0, checks = 0;
  std::string first;
  long double worst = 0;

  void check(std::int64_t x, std::int64_t y, std::int64_t z) {
    const std::array<Comp, 3> g{Comp::from_raw(x), Comp::from_raw(y), Comp::from_raw(z)};
    const auto r = unit(g);
    ++checks;
    const long double len = std::sqrt(static_cast<long double>(x * x + y * y + z * z));
    if (len == 0) {
      if (!r.zero || r.magnitude.raw() != 0 || r.n[0].raw() || r.n[1].raw() || r.n[2].raw())
        fail(x, y, z, "zero vector");
      return;
    }
    if (r.zero) fail(x, y, z, "zero flag");
    const std::int64_t c[3] = {x, y, z};
    for (int i = 0; i < 3; ++i) {
      const long double exact = std::ldexp(c[i] / len, Out::frac_bits);
      const long double clamped = std::clamp<long double>(exact, Out::min_raw, Out::max_raw);
      const long double allowed = E * std::fabs(exact) + out_rounding<Out>() + 1e-12L;
      const long double err = std::fabs(r.n[i].raw() - clamped);
      worst = std::max(worst, err / allowed);
      if (err > allowed) fail(x, y, z, "component " + std::to_string(i));
    }
    const long double m = std::ldexp(len, Mag::frac_bits - Comp::frac_bits);
    const long double merr = std::fabs(r.magnitude.raw() - std::min<long double>(m, Mag::max_raw));
    if (merr > E * m + out_rounding<Mag>() + 1e-12L) fail(x, y, z, "magnitude");
  }
  void fail(std::int64_t x, std::int64_t y, std::int64_t z, const std::string& what) {
    if (++failures <= 5)
      first += what + " at (" + std::to_string(x) + "," + std::to_string(y) + "," +
               std::to_string(z) + ")\n";
  }
};

using G12 = Fixed<12, true, 4, Rd::Truncate, Ov::Wrap>;
using N12 = Fixed<12, true, 10, Rd::RoundHalfEven, Ov::Saturate>;  // [-2, 2)
using M16 = Fixed<16, false, 6, Rd::RoundHalfEven, Ov::Saturate>;

TEST(RtlNormalizer, ZeroVectorIsDefinedAndReadsNoTable) {
  NormCheck<G12, N12, M16, 6, 2, 30> c;
  c.check(0, 0, 0);
  const auto r = c.unit({G12::zero(), G12::zero(), G12::zero()});
  EXPECT_TRUE(r.zero);
  EXPECT_EQ(c.unit.rsqrt_unit().seed_table().reads(), 0u);
  EXPECT_EQ(c.failures, 0u) << c.first;
}

TEST(RtlNormalizer, MaximalAndAxisVectors) {
  NormCheck<G12, N12, M16, 6, 2, 30> c;
  const std::int64_t lo = G12::min_raw, hi = G12::max_raw;
  const std::int64_t v[] = {lo, lo + 1, -1, 0, 1, hi - 1, hi};
  for (std::int64_t x : v)
    for (std::int64_t y : v)
      for (std::int64_t z : v) c.check(x, y, z);
  EXPECT_EQ(c.failures, 0u) << c.first;
  // Unit axes come out as exactly +-1.0 (1024), everything else 0.
  for (std::int64_t a : {std::int64_t{1}, lo, hi}) {
    const auto r = c.unit({G12::from_raw(a), G12::zero(), G12::zero()});
    EXPECT_EQ(r.n[0].raw(), a < 0 ? -1024 : 1024);
    EXPECT_EQ(r.n[1].raw(), 0);
    EXPECT_EQ(r.n[2].raw(), 0);
  }
  // All components at the most negative code: |g| = sqrt(3) * 128 = 221.7 (14189 in 2^-6).
  const auto r = c.unit({G12::min(), G12::min(), G12::min()});
  EXPECT_EQ(r.magnitude.raw(), 14189);
  EXPECT_EQ(r.n[0].raw(), -591);  // -1/sqrt(3) * 1024 = -591.2
}

TEST(RtlNormalizer, ExhaustiveFiveBitVectors) {
  NormCheck<Fixed<5, true, 0, Rd::Truncate, Ov::Wrap>,
            Fixed<10, true, 8, Rd::Truncate, Ov::Saturate>,
            Fixed<10, false, 4, Rd::RoundHalfUp, Ov::Saturate>, 4, 1, 20>
      c;
  for (int x = -16; x < 16; ++x)
    for (int y = -16; y < 16; ++y)
      for (int z = -16; z < 16; ++z) c.check(x, y, z);
  EXPECT_EQ(c.failures, 0u) << c.first;
  EXPECT_EQ(c.checks, 32768u);
}

TEST(RtlNormalizer, RandomSixteenBitVectors) {
  NormCheck<Fixed<16, true, 8, Rd::Truncate, Ov::Wrap>,
            Fixed<16, true, 14, Rd::RoundHalfEven, Ov::Saturate>,
            Fixed<24, false, 12, Rd::RoundHalfEven, Ov::Saturate>, 6, 2, 40>
      c;
  std::mt19937_64 rng(1000);
  for (int i = 0; i < 300000; ++i) {
    // Mix of full-range and short vectors (exponents spread over the whole input range).
    const int shift = static_cast<int>(rng() % 16);
    auto comp = [&] { return (static_cast<std::int64_t>(rng() % 65536) - 32768) >> shift; };
    c.check(comp(), comp(), comp());
  }
  EXPECT_EQ(c.failures, 0u) << c.first;
}

}  // namespace
}  // namespace vpsim::rtl
