// Fixed<W, S, F, R, O>: a W-bit two's complement (S) or unsigned fixed-point number with F
// fraction bits; value = code * 2^-F. R and O say how a value is made *into* this format
// (rtl_models/rounding.h): every conversion, product and sum whose result type is this
// format yields the exact mathematical value rounded by R, then wrapped or saturated by O.
//
// Nothing converts implicitly: resize<>() / convert_to<T>() change format, mul<T>, add<T>,
// sub<T>, lerp<T> (rtl_models/arith.h) name their result type. No floating point is used by
// any of it; to_double() and from_double_for_test() exist for reports and tests only.
//
// Storage is the W-bit pattern in the smallest native word, unused high bits clear
// (Verilator convention); raw() gives the sign-extended integer code.
#pragma once

#include <cmath>
#include <compare>
#include <cstdint>
#include <type_traits>

#include "rtl_models/rounding.h"
#include "rtl_models/uint.h"
#include "sim/error.h"

namespace vpsim::rtl {

template <int W, bool S, int F, Rounding R, Overflow O>
class Fixed {
  static_assert(W >= 1 && W <= 32, "Fixed: 1 <= W <= 32");
  static_assert(!S || W >= 2, "Fixed: a signed format needs at least 2 bits");
  static_assert(F >= -32 && F <= 64, "Fixed: -32 <= F <= 64");

 public:
  static constexpr int width = W;
  static constexpr bool is_signed = S;
  static constexpr int frac_bits = F;
  static constexpr int int_bits = W - F;  // including the sign bit when signed
  static constexpr Rounding rounding = R;
  static constexpr Overflow overflow = O;
  using storage_type = detail::storage_t<W>;
  using raw_type = detail::raw_t<W, S>;
  static constexpr raw_type min_raw = static_cast<raw_type>(detail::min_code<W, S>());
  static constexpr raw_type max_raw = static_cast<raw_type>(detail::max_code<W, S>());
  static constexpr storage_type mask = static_cast<storage_type>((std::uint64_t{1} << W) - 1);

  constexpr Fixed() = default;  // 0

  // The code `raw` (value raw * 2^-F). A code outside [min_raw, max_raw] keeps only its low
  // W bits, as on a W-bit wire; from_raw_checked refuses it instead.
  static constexpr Fixed from_raw(std::int64_t raw) {
    return from_bits(static_cast<storage_type>(static_cast<std::uint64_t>(raw) & mask));
  }
  static Fixed from_raw_checked(std::int64_t raw) {
    if (raw < min_raw || raw > max_raw)
      fail("FixedRange", "code {} does not fit Fixed<{}, {}, {}> (codes {}..{})", raw, W,
           S ? "signed" : "unsigned", F, static_cast<std::int64_t>(min_raw),
           static_cast<std::int64_t>(max_raw));
    return from_raw(raw);
  }
  // The W-bit pattern (bits above W are ignored).
  static constexpr Fixed from_bits(std::uint64_t bits) {
    Fixed f;
    f.bits_ = static_cast<storage_type>(bits & mask);
    return f;
  }
  // The pattern of an unsigned code of the same width, reinterpreted.
  static constexpr Fixed from_uint(UInt<W> u) { return from_bits(u.raw()); }

  static constexpr Fixed zero() { return Fixed{}; }
  static constexpr Fixed min() { return from_raw(min_raw); }
  static constexpr Fixed max() { return from_raw(max_raw); }
  static constexpr Fixed lsb() { return from_raw(1); }
  // 1.0 quantised into this format (saturated or wrapped if 1.0 is out of range).
  static constexpr Fixed one() {
    return Fixed::from_raw(detail::quantize<W, S, F, R, O>(std::int64_t{1}, 0));
  }

  constexpr storage_type bits() const { return bits_; }
  constexpr raw_type raw() const {
    if constexpr (S) {
      constexpr std::uint64_t sign = std::uint64_t{1} << (W - 1);
      return static_cast<raw_type>(static_cast<std::int64_t>(bits_ ^ sign) -
                                   static_cast<std::int64_t>(sign));
    } else {
      return bits_;
    }
  }
  constexpr UInt<W> to_uint() const { return UInt<W>::from_raw(bits_); }
  constexpr bool is_negative() const { return S && ((bits_ >> (W - 1)) & 1u) != 0; }

  // This value in format T: exact value rounded by T's rounding, then T's overflow.
  template <typename T>
  constexpr T convert_to() const {
    return T::from_raw(
        detail::quantize<T::width, T::is_signed, T::frac_bits, T::rounding, T::overflow>(
            static_cast<std::int64_t>(raw()), F));
  }
  // convert_to with the target spelled out; rounding and overflow default to this format's.
  template <int W2, bool S2, int F2, Rounding R2 = R, Overflow O2 = O>
  constexpr Fixed<W2, S2, F2, R2, O2> resize() const {
    return convert_to<Fixed<W2, S2, F2, R2, O2>>();
  }

  // Reporting only: the exact value as a double (exact for every format: |code| < 2^32).
  double to_double() const { return std::ldexp(static_cast<double>(raw()), -F); }
  // Tests only: v quantised by this format's rounding and overflow. |v * 2^F| >= 2^62 is
  // clamped to the range whatever the overflow mode; NaN gives 0.
  static Fixed from_double_for_test(double v) {
    if (std::isnan(v)) return Fixed{};
    const double s = std::ldexp(v, F);             // exact
    constexpr double big = 4611686018427387904.0;  // 2^62
    if (s >= big) return max();
    if (s <= -big) return min();
    double q = std::floor(s);
    if constexpr (R != Rounding::Truncate) {
      const double rem = s - q;  // exact
      if (rem > 0.5 || (rem == 0.5 && (R == Rounding::RoundHalfUp || std::fmod(q, 2.0) != 0.0)))
        q += 1.0;
    }
    return from_raw(detail::apply_overflow<W, S, O>(static_cast<std::int64_t>(q)));
  }

  friend constexpr bool operator==(Fixed a, Fixed b) = default;

 private:
  storage_type bits_ = 0;
};

template <typename T>
struct is_fixed : std::false_type {};
template <int W, bool S, int F, Rounding R, Overflow O>
struct is_fixed<Fixed<W, S, F, R, O>> : std::true_type {};
template <typename T>
inline constexpr bool is_fixed_v = is_fixed<T>::value;
template <typename T>
concept FixedType = is_fixed_v<T>;

// The same format with another rounding or overflow mode.
template <FixedType T, Rounding R2>
using with_rounding_t = Fixed<T::width, T::is_signed, T::frac_bits, R2, T::overflow>;
template <FixedType T, Overflow O2>
using with_overflow_t = Fixed<T::width, T::is_signed, T::frac_bits, T::rounding, O2>;

// Exact comparison of any two fixed-point values (formats may differ; nothing is rounded).
template <FixedType A, FixedType B>
constexpr std::strong_ordering compare(A a, B b) {
  constexpr int f = A::frac_bits > B::frac_bits ? A::frac_bits : B::frac_bits;
  static_assert(f - A::frac_bits <= 94 && f - B::frac_bits <= 94, "compare: F too far apart");
  const detail::i128 x = detail::i128{a.raw()} << (f - A::frac_bits);
  const detail::i128 y = detail::i128{b.raw()} << (f - B::frac_bits);
  return x < y ? std::strong_ordering::less
               : (x > y ? std::strong_ordering::greater : std::strong_ordering::equal);
}

template <FixedType A, FixedType B>
constexpr std::strong_ordering operator<=>(A a, B b) {
  return compare(a, b);
}
template <FixedType A, FixedType B>
requires(!std::is_same_v<A, B>) constexpr bool operator==(A a, B b) {
  return compare(a, b) == std::strong_ordering::equal;
}

// The code of an unsigned integer reinterpreted as the unsigned format T of the same width
// (e.g. a 12-bit alpha code read as Fixed<12, false, 12, ...>, value code / 4096).
template <FixedType T, int N>
constexpr T as_fixed(UInt<N> u) {
  static_assert(T::width == N, "as_fixed: widths differ");
  return T::from_bits(u.raw());
}

// An unsigned-fraction field code (value x / (2^N - 1)) quantised into T by T's rounding and
// overflow: the exact rational, rounded once. Needs T::frac_bits >= 0.
template <FixedType T, int N>
constexpr T ufrac_to_fixed(UInt<N> x) {
  static_assert(T::frac_bits >= 0 && N <= 62, "ufrac_to_fixed: F >= 0, N <= 62");
  const detail::u128 num = detail::u128{x.raw()} << T::frac_bits;
  const detail::u128 den = (detail::u128{1} << N) - 1;
  return T::from_raw(
      detail::quantize_ratio<T::width, T::is_signed, T::rounding, T::overflow>(num, den));
}

// A fixed-point value v as an N-bit unsigned-fraction code: v * (2^N - 1) rounded by R and
// clamped to [0, 2^N - 1] (e.g. an accumulated colour to an 8-bit output channel).
template <int N, Rounding R, FixedType T>
constexpr UInt<N> fixed_to_ufrac(T v) {
  static_assert(N <= 31, "fixed_to_ufrac: N <= 31");
  const std::int64_t num = static_cast<std::int64_t>(v.raw()) * ((std::int64_t{1} << N) - 1);
  return UInt<N>::from_raw(static_cast<std::uint64_t>(
      detail::quantize<N, false, 0, R, Overflow::Saturate>(num, T::frac_bits)));
}

}  // namespace vpsim::rtl
