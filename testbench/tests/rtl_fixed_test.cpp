// Fixed<> and the arithmetic primitives against an independent exact reference.
//
// The reference below works on exact rationals num / 2^f held in __int128 and rounds with
// C++ integer division and remainders (not shifts and masks as the model does); it is the
// definition of docs/rtl_models.md written a second way. Small formats are checked
// exhaustively for every rounding x overflow mode; 24- and 32-bit formats by seeded random
// comparison (>= 10^6 cases in all).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>

#include "rtl_models/arith.h"
#include "rtl_models/fixed.h"

namespace vpsim::rtl {
namespace {

__extension__ typedef __int128 i128;

// ---- Reference -------------------------------------------------------------------------

i128 pow2(int n) {
  return i128{1} << n;
}

// floor(n / d) for d > 0, from truncating division.
i128 floor_div(i128 n, i128 d) {
  i128 q = n / d;
  if (n % d != 0 && n < 0) q -= 1;
  return q;
}

// The code of num / 2^f in format (w, s, fr, r, o), by the definition.
std::int64_t ref_quantize(i128 num, int f, int w, bool s, int fr, Rounding r, Overflow o) {
  // value * 2^fr = num * 2^(fr - f) = n / d
  i128 n = num, d = 1;
  if (fr >= f) {
    n = num * pow2(fr - f);
  } else {
    d = pow2(f - fr);
  }
  i128 q = floor_div(n, d);
  const i128 rem2 = 2 * (n - q * d);  // 2 * fractional part * d, in [0, 2d)
  if (r == Rounding::RoundHalfUp && rem2 >= d) q += 1;
  if (r == Rounding::RoundHalfEven && (rem2 > d || (rem2 == d && q % 2 != 0))) q += 1;
  const i128 lo = s ? -pow2(w - 1) : 0;
  const i128 hi = s ? pow2(w - 1) - 1 : pow2(w) - 1;
  if (o == Overflow::Saturate) {
    if (q < lo) q = lo;
    if (q > hi) q = hi;
  } else {
    i128 m = (q - lo) % pow2(w);
    if (m < 0) m += pow2(w);
    q = m + lo;
  }
  return static_cast<std::int64_t>(q);
}

template <FixedType T>
std::int64_t ref(i128 num, int f) {
  return ref_quantize(num, f, T::width, T::is_signed, T::frac_bits, T::rounding, T::overflow);
}

template <FixedType T>
std::string name() {
  return "Fixed<" + std::to_string(T::width) + "," + (T::is_signed ? "s" : "u") + "," +
         std::to_string(T::frac_bits) + "," + to_string(T::rounding) + "," +
         to_string(T::overflow) + ">";
}

// Counts mismatches, keeps the first few descriptions.
struct Tally {
  std::uint64_t checks = 0, failures = 0;
  std::string first;
  void check(std::int64_t got, std::int64_t want, const std::string& what) {
    ++checks;
    if (got == want) return;
    if (++failures <= 5)
      first += what + ": got " + std::to_string(got) + " want " + std::to_string(want) + "\n";
  }
};

// ---- Format lists ------------------------------------------------------------------------

using Rd = Rounding;
using Ov = Overflow;

// Calls fn.template operator()<Fixed<W, S, F, r, o>>() for all six mode pairs.
template <int W, bool S, int F, typename Fn>
void for_modes(Fn&& fn) {
  fn.template operator()<Fixed<W, S, F, Rd::Truncate, Ov::Wrap>>();
  fn.template operator()<Fixed<W, S, F, Rd::Truncate, Ov::Saturate>>();
  fn.template operator()<Fixed<W, S, F, Rd::RoundHalfUp, Ov::Wrap>>();
  fn.template operator()<Fixed<W, S, F, Rd::RoundHalfUp, Ov::Saturate>>();
  fn.template operator()<Fixed<W, S, F, Rd::RoundHalfEven, Ov::Wrap>>();
  fn.template operator()<Fixed<W, S, F, Rd::RoundHalfEven, Ov::Saturate>>();
}

// Result formats of the exhaustive tests: narrower, wider, shifted and negative-F ones.
template <typename Fn>
void for_small_results(Fn&& fn) {
  for_modes<4, true, 2>(fn);
  for_modes<5, false, 3>(fn);
  for_modes<8, true, 6>(fn);
  for_modes<7, true, 0>(fn);
  for_modes<6, false, -1>(fn);
  for_modes<12, true, 9>(fn);
}

template <FixedType T>
std::int64_t code(const T& v) {
  return static_cast<std::int64_t>(v.raw());
}

// ---- Basics --------------------------------------------------------------------------------

using S8_4 = Fixed<8, true, 4, Rd::Truncate, Ov::Wrap>;
using U12_12 = Fixed<12, false, 12, Rd::Truncate, Ov::Wrap>;

TEST(RtlFixed, StorageIsSmallestWordHighBitsClear) {
  static_assert(sizeof(Fixed<8, true, 0, Rd::Truncate, Ov::Wrap>::storage_type) == 1);
  static_assert(sizeof(Fixed<9, true, 0, Rd::Truncate, Ov::Wrap>::storage_type) == 2);
  static_assert(sizeof(Fixed<17, false, 0, Rd::Truncate, Ov::Wrap>::storage_type) == 4);
  static_assert(sizeof(Fixed<32, true, 0, Rd::Truncate, Ov::Wrap>) == 4);
  const auto m = Fixed<6, true, 2, Rd::Truncate, Ov::Wrap>::from_raw(-1);
  EXPECT_EQ(m.bits(), 0x3F);
  EXPECT_EQ(m.raw(), -1);
  EXPECT_TRUE(m.is_negative());
  EXPECT_EQ((Fixed<6, true, 2, Rd::Truncate, Ov::Wrap>::min().raw()), -32);
  EXPECT_EQ((Fixed<6, true, 2, Rd::Truncate, Ov::Wrap>::max().raw()), 31);
  EXPECT_EQ((Fixed<6, false, 2, Rd::Truncate, Ov::Wrap>::max().bits()), 63);
  // from_raw keeps the low W bits; from_raw_checked refuses.
  EXPECT_EQ((Fixed<6, true, 2, Rd::Truncate, Ov::Wrap>::from_raw(32).raw()), -32);
  EXPECT_THROW((Fixed<6, true, 2, Rd::Truncate, Ov::Wrap>::from_raw_checked(32)), Error);
  EXPECT_EQ((Fixed<6, true, 2, Rd::Truncate, Ov::Wrap>::from_raw_checked(-32).raw()), -32);
  EXPECT_EQ(U12_12::from_uint(UInt<12>::from_raw(4095)).raw(), 4095);
  EXPECT_EQ(as_fixed<U12_12>(UInt<12>::from_raw(7)).raw(), 7);
  EXPECT_EQ(S8_4::from_raw(-3).to_uint().raw(), 253);
  EXPECT_DOUBLE_EQ(S8_4::from_raw(-3).to_double(), -3.0 / 16);
  EXPECT_EQ(S8_4::one().raw(), 16);
  EXPECT_EQ(U12_12::one().raw(), 0);  // 1.0 wraps to 0 in a pure fraction
  EXPECT_EQ((with_overflow_t<U12_12, Ov::Saturate>::one().raw()), 4095);
}

TEST(RtlFixed, RoundingExamplesFromDocs) {
  // 2.5, -2.5, 2.25, -2.75 (in quarters) into an integer format, every rounding mode.
  using Q = Fixed<8, true, 2, Rd::Truncate, Ov::Wrap>;
  auto to = [](std::int64_t quarters, auto target) {
    using T = decltype(target);
    return code(Q::from_raw(quarters).convert_to<T>());
  };
  using Tr = Fixed<8, true, 0, Rd::Truncate, Ov::Wrap>;
  using Hu = Fixed<8, true, 0, Rd::RoundHalfUp, Ov::Wrap>;
  using He = Fixed<8, true, 0, Rd::RoundHalfEven, Ov::Wrap>;
  EXPECT_EQ(to(10, Tr{}), 2);
  EXPECT_EQ(to(10, Hu{}), 3);
  EXPECT_EQ(to(10, He{}), 2);
  EXPECT_EQ(to(14, He{}), 4);    // 3.5 -> 4
  EXPECT_EQ(to(-10, Tr{}), -3);  // floor
  EXPECT_EQ(to(-10, Hu{}), -2);  // tie toward +inf
  EXPECT_EQ(to(-10, He{}), -2);
  EXPECT_EQ(to(-14, He{}), -4);
  EXPECT_EQ(to(9, Hu{}), 2);     // 2.25
  EXPECT_EQ(to(-11, Hu{}), -3);  // -2.75
  // Overflow: 200 into 8-bit signed integers.
  using Big = Fixed<16, true, 0, Rd::Truncate, Ov::Wrap>;
  EXPECT_EQ(code(Big::from_raw(200).convert_to<Tr>()), -56);
  EXPECT_EQ(code((Big::from_raw(200).resize<8, true, 0, Rd::Truncate, Ov::Saturate>())), 127);
  EXPECT_EQ(code((Big::from_raw(-200).resize<8, false, 0, Rd::Truncate, Ov::Saturate>())), 0);
  EXPECT_EQ(code((Big::from_raw(-200).resize<8, false, 0, Rd::Truncate, Ov::Wrap>())), 56);
}

TEST(RtlFixed, ComparisonsAreExactAcrossFormats) {
  using A = Fixed<6, true, 3, Rd::Truncate, Ov::Wrap>;
  using B = Fixed<6, false, 1, Rd::Truncate, Ov::Wrap>;
  Tally t;
  for (int x = -32; x < 32; ++x)
    for (int y = 0; y < 64; ++y) {
      const auto a = A::from_raw(x);
      const auto b = B::from_raw(y);
      const int want = (x < 4 * y) ? -1 : (x > 4 * y ? 1 : 0);  // a = x/8, b = y/2
      const auto c = a <=> b;
      t.check(c < 0 ? -1 : (c > 0 ? 1 : 0), want, "compare");
      t.check(a == b, want == 0, "==");
      t.check(a < b, want < 0, "<");
      t.check(b >= a, want <= 0, ">=");
    }
  EXPECT_EQ(t.failures, 0u) << t.first;
  EXPECT_TRUE(A::from_raw(3) == A::from_raw(3));
  EXPECT_TRUE(A::from_raw(3) != A::from_raw(-3));
}

// ---- Exhaustive small widths -------------------------------------------------------------

template <FixedType A, FixedType B>
Tally exhaustive_binary() {
  Tally t;
  for (std::int64_t x = A::min_raw; x <= A::max_raw; ++x) {
    for (std::int64_t y = B::min_raw; y <= B::max_raw; ++y) {
      const A a = A::from_raw(x);
      const B b = B::from_raw(y);
      const int fa = A::frac_bits, fb = B::frac_bits;
      const int f = fa > fb ? fa : fb;
      const i128 xa = i128{x} * pow2(f - fa), yb = i128{y} * pow2(f - fb);
      for_small_results([&]<typename T>() {
        const std::string ctx = name<A>() + " " + std::to_string(x) + ", " + name<B>() + " " +
                                std::to_string(y) + " -> " + name<T>();
        t.check(code(add<T>(a, b)), ref<T>(xa + yb, f), "add " + ctx);
        t.check(code(sub<T>(a, b)), ref<T>(xa - yb, f), "sub " + ctx);
        t.check(code(mul<T>(a, b)), ref<T>(i128{x} * y, fa + fb), "mul " + ctx);
      });
    }
  }
  return t;
}

TEST(RtlFixed, ExhaustiveSixBitAddSubMul) {
  Tally t1 = exhaustive_binary<Fixed<6, true, 3, Rd::Truncate, Ov::Wrap>,
                               Fixed<6, false, 2, Rd::RoundHalfUp, Ov::Saturate>>();
  Tally t2 = exhaustive_binary<Fixed<6, true, 5, Rd::RoundHalfEven, Ov::Wrap>,
                               Fixed<6, true, 5, Rd::Truncate, Ov::Wrap>>();
  Tally t3 = exhaustive_binary<Fixed<6, false, 6, Rd::Truncate, Ov::Wrap>,
                               Fixed<6, true, 0, Rd::Truncate, Ov::Saturate>>();
  EXPECT_EQ(t1.failures + t2.failures + t3.failures, 0u) << t1.first << t2.first << t3.first;
  EXPECT_EQ(t1.checks + t2.checks + t3.checks, 3u * 4096 * 36 * 3);
}

TEST(RtlFixed, ExhaustiveConvertNegAbs) {
  Tally t;
  auto run = [&]<typename A>() {
    for (std::int64_t x = A::min_raw; x <= A::max_raw; ++x) {
      const A a = A::from_raw(x);
      for_small_results([&]<typename T>() {
        const std::string ctx = name<A>() + " " + std::to_string(x) + " -> " + name<T>();
        t.check(code(a.template convert_to<T>()), ref<T>(x, A::frac_bits), "convert " + ctx);
        t.check(code(neg<T>(a)), ref<T>(-i128{x}, A::frac_bits), "neg " + ctx);
        t.check(code(abs<T>(a)), ref<T>(x < 0 ? -i128{x} : i128{x}, A::frac_bits), "abs " + ctx);
      });
    }
  };
  run.template operator()<Fixed<10, true, 5, Rd::Truncate, Ov::Wrap>>();
  run.template operator()<Fixed<9, false, 7, Rd::Truncate, Ov::Wrap>>();
  run.template operator()<Fixed<8, true, -2, Rd::Truncate, Ov::Wrap>>();
  EXPECT_EQ(t.failures, 0u) << t.first;
}

TEST(RtlFixed, ExhaustiveLerpFourBitWeight) {
  using A = Fixed<6, true, 4, Rd::Truncate, Ov::Wrap>;
  using Wt = Fixed<4, false, 4, Rd::Truncate, Ov::Wrap>;
  using Wt2 = Fixed<5, false, 4, Rd::Truncate, Ov::Wrap>;  // reaches 1.0 and beyond
  Tally t;
  for (int x = -32; x < 32; ++x)
    for (int y = -32; y < 32; ++y)
      for (int w = 0; w < 32; ++w) {
        for_small_results([&]<typename T>() {
          const i128 exact = i128{x} * 16 + i128{w} * (y - x);  // frac 4 + 4
          if (w < 16)
            t.check(code(lerp<T>(A::from_raw(x), A::from_raw(y), Wt::from_raw(w))),
                    ref<T>(exact, 8), "lerp");
          t.check(code(lerp<T>(A::from_raw(x), A::from_raw(y), Wt2::from_raw(w))), ref<T>(exact, 8),
                  "lerp2");
        });
      }
  EXPECT_EQ(t.failures, 0u) << t.first;
}

TEST(RtlFixed, LerpEqualsHardwareFormOnSameGrid) {
  // a + round_T(w * (b - a)) with T on a's grid and wide enough not to overflow.
  using A = Fixed<6, true, 4, Rd::Truncate, Ov::Wrap>;
  using Wt = Fixed<4, false, 4, Rd::Truncate, Ov::Wrap>;
  int even_differs = 0;
  Tally t;
  auto run = [&]<typename T>() {
    for (int x = -32; x < 32; ++x)
      for (int y = -32; y < 32; ++y)
        for (int w = 0; w < 16; ++w) {
          const A a = A::from_raw(x), b = A::from_raw(y);
          const Wt wt = Wt::from_raw(w);
          const T hw = add<T>(a, mul<T>(wt, sub<FullDiff<A, A>>(b, a)));
          const T ex = lerp<T>(a, b, wt);
          if constexpr (T::rounding == Rd::RoundHalfEven) {
            even_differs += hw != ex;
          } else {
            t.check(code(ex), code(hw), "lerp vs hardware form " + name<T>());
          }
        }
  };
  run.template operator()<Fixed<10, true, 5, Rd::Truncate, Ov::Wrap>>();
  run.template operator()<Fixed<10, true, 5, Rd::RoundHalfUp, Ov::Saturate>>();
  run.template operator()<Fixed<12, true, 6, Rd::RoundHalfUp, Ov::Wrap>>();
  run.template operator()<Fixed<10, true, 5, Rd::RoundHalfEven, Ov::Wrap>>();  // a even in T
  EXPECT_EQ(even_differs, 0);
  run.template operator()<Fixed<10, true, 4, Rd::RoundHalfEven, Ov::Wrap>>();  // a may be odd
  EXPECT_EQ(t.failures, 0u) << t.first;
  EXPECT_GT(even_differs, 0);  // documented: ties differ when a's last bit is odd
}

TEST(RtlFixed, FullPrecisionFormatsNeverRoundOrOverflow) {
  Tally t;
  auto run = [&]<typename A, typename B>() {
    using Sm = FullSum<A, B>;
    using D = FullDiff<A, B>;
    for (std::int64_t x = A::min_raw; x <= A::max_raw; ++x)
      for (std::int64_t y = B::min_raw; y <= B::max_raw; ++y) {
        const A a = A::from_raw(x);
        const B b = B::from_raw(y);
        const int f = Sm::frac_bits;
        const i128 xa = i128{x} * pow2(f - A::frac_bits), yb = i128{y} * pow2(f - B::frac_bits);
        // The exact value must come back unchanged: compare with an unbounded reference.
        static_assert(std::is_same_v<decltype(mul_full(a, b)), FullProduct<A, B>>);
        t.check(code(mul_full(a, b)), static_cast<std::int64_t>(i128{x} * y), "full mul");
        t.check(code(add<Sm>(a, b)), static_cast<std::int64_t>(xa + yb), "full sum");
        t.check(code(sub<D>(a, b)), static_cast<std::int64_t>(xa - yb), "full diff");
      }
  };
  run.template operator()<Fixed<6, true, 3, Rd::Truncate, Ov::Wrap>,
                          Fixed<6, true, 1, Rd::Truncate, Ov::Wrap>>();
  run.template operator()<Fixed<6, false, 3, Rd::Truncate, Ov::Wrap>,
                          Fixed<5, true, 0, Rd::Truncate, Ov::Wrap>>();
  run.template operator()<Fixed<6, false, 2, Rd::Truncate, Ov::Wrap>,
                          Fixed<7, false, 4, Rd::Truncate, Ov::Wrap>>();
  run.template operator()<Fixed<5, true, 4, Rd::Truncate, Ov::Wrap>,
                          Fixed<6, false, 0, Rd::Truncate, Ov::Wrap>>();
  EXPECT_EQ(t.failures, 0u) << t.first;
  static_assert(FullDiff<Fixed<6, false, 2, Rd::Truncate, Ov::Wrap>,
                         Fixed<7, false, 4, Rd::Truncate, Ov::Wrap>>::width == 9);
  static_assert(FullProduct<Fixed<16, true, 8, Rd::Truncate, Ov::Wrap>,
                            Fixed<16, false, 16, Rd::Truncate, Ov::Wrap>>::width == 32);
}

TEST(RtlFixed, SaturatingAdder) {
  using A = Fixed<6, true, 2, Rd::Truncate, Ov::Wrap>;  // wraps on its own...
  using U = Fixed<6, false, 2, Rd::Truncate, Ov::Wrap>;
  Tally t;
  for (int x = -32; x < 32; ++x)
    for (int y = -32; y < 32; ++y) {
      const int s = std::clamp(x + y, -32, 31), d = std::clamp(x - y, -32, 31);
      t.check(code(sat_add(A::from_raw(x), A::from_raw(y))), s, "sat_add");  // ...but not here
      t.check(code(sat_sub(A::from_raw(x), A::from_raw(y))), d, "sat_sub");
    }
  for (int x = 0; x < 64; ++x)
    for (int y = 0; y < 64; ++y) {
      t.check(code(sat_add(U::from_raw(x), U::from_raw(y))), std::min(x + y, 63), "u sat_add");
      t.check(code(sat_sub(U::from_raw(x), U::from_raw(y))), std::max(x - y, 0), "u sat_sub");
    }
  EXPECT_EQ(t.failures, 0u) << t.first;
}

TEST(RtlFixed, UnsignedFractionToAndFromFixed) {
  Tally t;
  // ufrac_to_fixed: x / (2^n - 1) rounded into the format.
  auto to_fixed = [&]<int N, typename T>() {
    for (std::uint64_t x = 0; x < (1u << N); ++x) {
      // Reference: nearest / floor of x * 2^F / (2^N - 1) by long division, then overflow.
      const i128 den = pow2(N) - 1;
      const i128 num = i128(x) * pow2(T::frac_bits);
      i128 q = num / den;
      const i128 rem2 = 2 * (num - q * den);
      if (T::rounding != Rd::Truncate && rem2 > den) q += 1;  // no ties: den is odd
      // Re-express as a power-of-two rational that ref<T> just range-checks.
      t.check(code(ufrac_to_fixed<T>(UInt<N>::from_raw(x))), ref<T>(q, T::frac_bits),
              "ufrac_to_fixed " + name<T>() + " x=" + std::to_string(x));
    }
  };
  for_modes<12, false, 12>([&]<typename T>() { to_fixed.template operator()<8, T>(); });
  for_modes<10, false, 8>([&]<typename T>() { to_fixed.template operator()<12, T>(); });
  for_modes<9, true, 7>([&]<typename T>() { to_fixed.template operator()<4, T>(); });
  // fixed_to_ufrac: v * (2^N - 1) rounded, clamped to [0, 2^N - 1].
  using V = Fixed<14, true, 12, Rd::Truncate, Ov::Wrap>;
  for (std::int64_t v = V::min_raw; v <= V::max_raw; ++v) {
    const i128 num = i128{v} * 255;
    t.check(fixed_to_ufrac<8, Rd::RoundHalfEven>(V::from_raw(v)).raw(),
            ref_quantize(num, 12, 8, false, 0, Rd::RoundHalfEven, Ov::Saturate), "to ufrac8");
    t.check(fixed_to_ufrac<12, Rd::Truncate>(V::from_raw(v)).raw(),
            ref_quantize(i128{v} * 4095, 12, 12, false, 0, Rd::Truncate, Ov::Saturate),
            "to ufrac12");
  }
  EXPECT_EQ(t.failures, 0u) << t.first;
  // Round trips of table codes.
  using A12 = Fixed<16, false, 15, Rd::RoundHalfEven, Ov::Saturate>;
  for (std::uint64_t x = 0; x < 4096; ++x) {
    const auto back =
        fixed_to_ufrac<12, Rd::RoundHalfEven>(ufrac_to_fixed<A12>(UInt<12>::from_raw(x)));
    ASSERT_EQ(back.raw(), x);
  }
}

TEST(RtlFixed, FromDoubleForTestMatchesReference) {
  std::mt19937_64 rng(7);
  Tally t;
  for_modes<12, true, 5>([&]<typename T>() {
    for (int i = 0; i < 20000; ++i) {
      const std::int64_t n = static_cast<std::int64_t>(rng() % (1u << 20)) - (1 << 19);
      const double v = std::ldexp(static_cast<double>(n), -9);
      t.check(code(T::from_double_for_test(v)), ref<T>(n, 9), "from_double " + name<T>());
    }
  });
  EXPECT_EQ(t.failures, 0u) << t.first;
}

// ---- Randomised large widths ---------------------------------------------------------------

// Random codes: mostly uniform, a quarter from the edges (0, +-1, min, max, powers of two).
template <FixedType T>
std::int64_t random_code(std::mt19937_64& rng) {
  const std::uint64_t r = rng();
  const std::uint64_t span = static_cast<std::uint64_t>(std::int64_t{T::max_raw} - T::min_raw);
  if ((r & 3) != 0) return T::min_raw + static_cast<std::int64_t>((r >> 2) % (span + 1));
  const std::int64_t edges[] = {0, 1, -1, T::min_raw, T::max_raw, T::min_raw + 1, T::max_raw - 1};
  const std::uint64_t k = (r >> 2) % 9;
  std::int64_t v = k < 7 ? edges[k] : (std::int64_t{1} << ((r >> 8) % (T::width - 1)));
  if (k == 8 && T::is_signed) v = -v;
  return std::clamp<std::int64_t>(v, T::min_raw, T::max_raw);
}

template <FixedType A, FixedType B>
void random_binary(Tally& t, std::mt19937_64& rng, int n) {
  for (int i = 0; i < n; ++i) {
    const std::int64_t x = random_code<A>(rng), y = random_code<B>(rng);
    const A a = A::from_raw(x);
    const B b = B::from_raw(y);
    const int fa = A::frac_bits, fb = B::frac_bits;
    const int f = fa > fb ? fa : fb;
    const i128 xa = i128{x} * pow2(f - fa), yb = i128{y} * pow2(f - fb);
    auto one = [&]<typename T>() {
      t.check(code(add<T>(a, b)), ref<T>(xa + yb, f), "add -> " + name<T>());
      t.check(code(sub<T>(a, b)), ref<T>(xa - yb, f), "sub -> " + name<T>());
      t.check(code(mul<T>(a, b)), ref<T>(i128{x} * y, fa + fb), "mul -> " + name<T>());
      t.check(code(a.template convert_to<T>()), ref<T>(x, fa), "convert -> " + name<T>());
    };
    for_modes<32, true, 16>(one);
    for_modes<24, false, 20>(one);
    for_modes<32, false, 40>(one);
  }
}

TEST(RtlFixed, RandomisedWideFormats) {
  std::mt19937_64 rng(20030527);
  Tally t;
  random_binary<Fixed<32, true, 16, Rd::Truncate, Ov::Wrap>,
                Fixed<32, true, 30, Rd::Truncate, Ov::Wrap>>(t, rng, 12000);
  random_binary<Fixed<32, false, 32, Rd::Truncate, Ov::Wrap>,
                Fixed<24, true, 8, Rd::Truncate, Ov::Wrap>>(t, rng, 12000);
  random_binary<Fixed<24, false, 12, Rd::Truncate, Ov::Wrap>,
                Fixed<32, false, 0, Rd::Truncate, Ov::Wrap>>(t, rng, 12000);
  using L = Fixed<24, true, 20, Rd::Truncate, Ov::Wrap>;
  using Wt = Fixed<16, false, 16, Rd::Truncate, Ov::Wrap>;
  for (int i = 0; i < 30000; ++i) {
    const std::int64_t x = random_code<L>(rng), y = random_code<L>(rng);
    const std::int64_t w = random_code<Wt>(rng);
    const i128 exact = i128{x} * pow2(16) + i128{w} * (y - x);
    for_modes<24, true, 22>([&]<typename T>() {
      t.check(code(lerp<T>(L::from_raw(x), L::from_raw(y), Wt::from_raw(w))), ref<T>(exact, 36),
              "lerp -> " + name<T>());
    });
  }
  EXPECT_EQ(t.failures, 0u) << t.first;
  EXPECT_GE(t.checks, 1000000u);
}

}  // namespace
}  // namespace vpsim::rtl
