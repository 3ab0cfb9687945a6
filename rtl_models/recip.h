// Reciprocal and reciprocal-square-root units: seed table plus Newton-Raphson iterations,
// all in integer fixed point, as a hardware block computes them.
//
// Datapath of both units (In: an unsigned fixed-point input, raw code X, Win bits):
//   1. Zero detect. X == 0 has no reciprocal: the output is the result format's maximum.
//   2. Normalise: p = index of the leading one of X; mantissa m = X / 2^p in [1, 2), held
//      exactly with IW fraction bits (IW >= Win - 1), so x = m * 2^(p - F_in).
//      The rsqrt unit makes the exponent even: if p - F_in is odd it uses m' = 2m in [2, 4).
//   3. Seed: the top TableBits fraction bits of m (and, for rsqrt, the exponent parity)
//      address a Rom of SeedFrac-bit seeds, each the minimax-relative-error constant for its
//      interval (recip: 2 / (a + b); rsqrt: 2 / (sqrt a + sqrt b)), rounded to nearest.
//   4. Iterate, every product truncated to IW fraction bits (drop bits):
//        recip   t = m*y;  y <- y * (2 - t)
//        rsqrt   t = y*y;  t = m'*t;  y <- y * (3 - t) / 2
//   5. Denormalise: recip = y * 2^(F_in - p), rsqrt = y * 2^(-e/2) (e the even exponent),
//      quantised once into the requested output format by its rounding and overflow.
//
// Relative error before the output rounding, E_k after k iterations (docs/rtl_models.md
// derives these; u = 2^-IW, T = TableBits, S = SeedFrac):
//   recip  E_0 = 2^-(T+1) + 2^-S            E_{k+1} = E_k^2 + 2u
//   rsqrt  E_0 = 2^-(T+2) + 2^-S + 2^-36    E_{k+1} = 1.5 E_k^2 + 0.5 E_k^3 + 2.5 (1 + E_k) u
// and the output differs from the exact value v (in output LSB) by at most E_n * v plus the
// output rounding (1/2 LSB for the round-to-nearest modes, < 1 LSB for Truncate).
//
// Throughput one result per call; the seed Rom counts one read per non-zero input.
#pragma once

#include <cstdint>

#include "rtl_models/arith.h"
#include "rtl_models/fixed.h"
#include "rtl_models/rom.h"

namespace vpsim::rtl {

// A unit's unrounded result: value = y * 2^-frac, with y in IW fraction bits (about 0.5..1).
struct ScaledValue {
  std::uint64_t y = 0;
  int frac = 0;
  bool zero_input = false;
};

namespace detail {

// (a * b) >> s for the unit's internal products (< 2^63 when IW <= 30).
template <int IW>
constexpr std::uint64_t mul_shr(std::uint64_t a, std::uint64_t b, int s) {
  if constexpr (IW <= 30) {
    return (a * b) >> s;
  } else {
    return static_cast<std::uint64_t>((u128{a} * b) >> s);
  }
}

// floor(sqrt(v)), bit by bit.
constexpr u128 isqrt(u128 v) {
  u128 r = 0;
  u128 bit = u128{1} << 126;
  while (bit > v) bit >>= 2;
  while (bit != 0) {
    if (v >= r + bit) {
      v -= r + bit;
      r = (r >> 1) + bit;
    } else {
      r >>= 1;
    }
    bit >>= 2;
  }
  return r;
}

template <FixedType In, int TableBits, int IW, int SeedFrac>
struct UnitChecks {
  static_assert(!In::is_signed, "reciprocal units take unsigned inputs");
  static_assert(TableBits >= 1 && TableBits <= 16, "TableBits in 1..16");
  static_assert(SeedFrac >= TableBits + 1 && SeedFrac <= 31, "SeedFrac in TableBits+1..31");
  static_assert(IW >= In::width - 1 && IW >= SeedFrac && IW <= 60,
                "IW must hold the whole mantissa and the seed (and be <= 60)");
};

}  // namespace detail

template <FixedType In, int TableBits, int Iterations, int IW, int SeedFrac = TableBits + 3>
class Reciprocal : detail::UnitChecks<In, TableBits, IW, SeedFrac> {
  static_assert(Iterations >= 0 && Iterations <= 4, "Iterations in 0..4");

 public:
  static constexpr int table_bits = TableBits;
  static constexpr int iterations = Iterations;
  static constexpr int internal_frac = IW;
  static constexpr int seed_frac = SeedFrac;
  using SeedRom = Rom<std::uint32_t, (std::size_t{1} << TableBits)>;

  // Seed i: 2 / (a + b) for m in [a, b) = [1 + i/2^T, 1 + (i+1)/2^T), rounded to SeedFrac bits:
  // round(2^(S+T+1) / (2^(T+1) + 2i + 1)).
  Reciprocal()
      : seeds_(SeedRom::generate([](std::size_t i) {
          const std::uint64_t num = std::uint64_t{1} << (SeedFrac + TableBits + 2);
          const std::uint64_t den = (std::uint64_t{1} << (TableBits + 1)) + 2 * i + 1;
          return static_cast<std::uint32_t>((num + den) / (2 * den));
        })) {}

  // 1/x before the output rounding.
  ScaledValue scaled(In x) {
    const std::uint64_t X = x.bits();
    if (X == 0) return ScaledValue{0, 0, true};
    const int p = detail::msb_index(X);
    const std::uint64_t m = X << (IW - p);
    const std::size_t index = (m >> (IW - TableBits)) & ((std::size_t{1} << TableBits) - 1);
    std::uint64_t y = std::uint64_t{seeds_.read(index)} << (IW - SeedFrac);
    constexpr std::uint64_t two = std::uint64_t{2} << IW;
    for (int k = 0; k < Iterations; ++k) {
      const std::uint64_t t = detail::mul_shr<IW>(m, y, IW);
      y = detail::mul_shr<IW>(y, two - t, IW);
    }
    return ScaledValue{y, IW + p - In::frac_bits, false};
  }

  // 1/x in format Out (Out's rounding, then overflow); 1/0 gives Out::max().
  template <FixedType Out>
  Out compute(In x) {
    const ScaledValue s = scaled(x);
    if (s.zero_input) return Out::max();
    return detail::make<Out>(static_cast<std::int64_t>(s.y), s.frac);
  }

  SeedRom& seed_table() { return seeds_; }
  const SeedRom& seed_table() const { return seeds_; }

 private:
  SeedRom seeds_;
};

template <FixedType In, int TableBits, int Iterations, int IW, int SeedFrac = TableBits + 3>
class RecipSqrt : detail::UnitChecks<In, TableBits, IW, SeedFrac> {
  static_assert(Iterations >= 0 && Iterations <= 4, "Iterations in 0..4");

 public:
  static constexpr int table_bits = TableBits;
  static constexpr int iterations = Iterations;
  static constexpr int internal_frac = IW;
  static constexpr int seed_frac = SeedFrac;
  // Entry (odd << T) | i covers m' in [c a, c b), c = 1 + odd, a = 1 + i/2^T, b = a + 2^-T.
  using SeedRom = Rom<std::uint32_t, (std::size_t{2} << TableBits)>;

  // Seed: 2 / (sqrt(c a) + sqrt(c b)) rounded to SeedFrac bits, with the square roots
  // taken as floor(sqrt * 2^40) by an integer square root.
  RecipSqrt()
      : seeds_(SeedRom::generate([](std::size_t e) {
          constexpr int K = 40;
          const std::size_t i = e & ((std::size_t{1} << TableBits) - 1);
          const detail::u128 c = (e >> TableBits) + 1;
          const detail::u128 lo = c * ((detail::u128{1} << TableBits) + i) << (2 * K - TableBits);
          const detail::u128 hi = c * ((detail::u128{1} << TableBits) + i + 1)
                                  << (2 * K - TableBits);
          const detail::u128 d = detail::isqrt(lo) + detail::isqrt(hi);
          const detail::u128 num = detail::u128{1} << (SeedFrac + K + 2);
          return static_cast<std::uint32_t>((num + d) / (2 * d));
        })) {}

  // 1/sqrt(x) before the output rounding.
  ScaledValue scaled(In x) {
    const std::uint64_t X = x.bits();
    if (X == 0) return ScaledValue{0, 0, true};
    const int p = detail::msb_index(X);
    const int e2 = p - In::frac_bits;
    const int odd = e2 & 1;
    const std::uint64_t m = (X << (IW - p)) << odd;  // m' in [1, 4), IW fraction bits
    const std::size_t index =
        (static_cast<std::size_t>(odd) << TableBits) |
        (((X << (IW - p)) >> (IW - TableBits)) & ((std::size_t{1} << TableBits) - 1));
    std::uint64_t y = std::uint64_t{seeds_.read(index)} << (IW - SeedFrac);
    constexpr std::uint64_t three = std::uint64_t{3} << IW;
    for (int k = 0; k < Iterations; ++k) {
      const std::uint64_t y2 = detail::mul_shr<IW>(y, y, IW);
      const std::uint64_t t = detail::mul_shr<IW>(m, y2, IW);
      y = detail::mul_shr<IW>(y, three - t, IW + 1);
    }
    return ScaledValue{y, IW + (e2 - odd) / 2, false};
  }

  // 1/sqrt(x) in format Out; 1/sqrt(0) gives Out::max().
  template <FixedType Out>
  Out compute(In x) {
    const ScaledValue s = scaled(x);
    if (s.zero_input) return Out::max();
    return detail::make<Out>(static_cast<std::int64_t>(s.y), s.frac);
  }

  SeedRom& seed_table() { return seeds_; }
  const SeedRom& seed_table() const { return seeds_; }

 private:
  SeedRom seeds_;
};

}  // namespace vpsim::rtl
