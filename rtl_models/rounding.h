// Rounding and overflow modes, and the one quantiser every fixed-point result goes through.
//
// Every value produced in a fixed-point format is the mathematically exact value of the
// operation, first rounded to the format's LSB by its Rounding mode and then brought into
// its range by its Overflow mode (docs/rtl_models.md, "Quantisation"). This header holds
// that rule once, on integers only: an exact value is given as an integer numerator `num`
// over the power-of-two denominator 2^frac_in, and the quantiser returns the integer code
// of the result (value = code * 2^-F).
#pragma once

#include <cstdint>
#include <type_traits>

namespace vpsim::rtl {

// How a value between two codes becomes a code.
//   Truncate       floor: toward -infinity, i.e. drop the low bits of the two's complement
//                  pattern (the cheapest hardware, biased by -1/2 LSB on average).
//   RoundHalfUp    nearest; a tie (exactly half an LSB) goes toward +infinity
//                  (add half an LSB, then drop bits).
//   RoundHalfEven  nearest; a tie goes to the even code (unbiased).
enum class Rounding { Truncate, RoundHalfUp, RoundHalfEven };

// How a rounded code outside the format's range becomes a code.
//   Wrap      keep the low W bits (two's complement modulo 2^W), as a W-bit wire does.
//   Saturate  clamp to the nearest end of the range [min, max].
enum class Overflow { Wrap, Saturate };

constexpr const char* to_string(Rounding r) {
  switch (r) {
    case Rounding::Truncate:
      return "Truncate";
    case Rounding::RoundHalfUp:
      return "RoundHalfUp";
    case Rounding::RoundHalfEven:
      return "RoundHalfEven";
  }
  return "?";
}

constexpr const char* to_string(Overflow o) {
  return o == Overflow::Wrap ? "Wrap" : "Saturate";
}

namespace detail {

__extension__ typedef __int128 i128;
__extension__ typedef unsigned __int128 u128;

// Smallest native word holding W bits (Verilator habit: unused high bits stay clear).
template <int W>
using storage_t = std::conditional_t<
    (W <= 8), std::uint8_t,
    std::conditional_t<(W <= 16), std::uint16_t,
                       std::conditional_t<(W <= 32), std::uint32_t, std::uint64_t>>>;

// The integer type of a code: signed or unsigned, same size as the storage word.
template <int W, bool S>
using raw_t = std::conditional_t<S, std::make_signed_t<storage_t<W>>, storage_t<W>>;

template <int W, bool S>
constexpr std::int64_t min_code() {
  return S ? -(std::int64_t{1} << (W - 1)) : 0;
}
template <int W, bool S>
constexpr std::int64_t max_code() {
  return S ? (std::int64_t{1} << (W - 1)) - 1 : (std::int64_t{1} << W) - 1;
}

// Number of bits of an integer type used as an intermediate (int64_t or i128).
template <typename I>
constexpr int bits_of() {
  return static_cast<int>(sizeof(I) * 8);
}

// num / 2^d rounded to an integer by R, for d >= 1. Requires |num| < 2^(bits(I)-2).
template <Rounding R, typename I>
constexpr I shift_right_round(I num, int d) {
  if (d >= bits_of<I>() - 1) {
    // |num / 2^d| < 1/2: floor is -1 or 0, the nearest integer is 0 (no tie is possible).
    if constexpr (R == Rounding::Truncate) return num < 0 ? I{-1} : I{0};
    return I{0};
  }
  const I q = num >> d;  // arithmetic shift: floor
  if constexpr (R == Rounding::Truncate) {
    return q;
  } else {
    const I rem = num & ((I{1} << d) - 1);  // num - q * 2^d, in [0, 2^d)
    const I half = I{1} << (d - 1);
    if constexpr (R == Rounding::RoundHalfUp) {
      return q + (rem >= half ? 1 : 0);
    } else {
      return q + ((rem > half || (rem == half && (q & 1) != 0)) ? 1 : 0);
    }
  }
}

// An integer q brought into the code range of a W-bit format by O.
template <int W, bool S, Overflow O, typename I>
constexpr std::int64_t apply_overflow(I q) {
  constexpr std::int64_t lo = min_code<W, S>();
  constexpr std::int64_t hi = max_code<W, S>();
  if constexpr (O == Overflow::Saturate) {
    if (q < I{lo}) return lo;
    if (q > I{hi}) return hi;
    return static_cast<std::int64_t>(q);
  } else {
    constexpr std::uint64_t mask = (std::uint64_t{1} << W) - 1;
    const std::uint64_t bits = static_cast<std::uint64_t>(q) & mask;  // low 64 bits, then W
    if constexpr (S) {
      constexpr std::uint64_t sign = std::uint64_t{1} << (W - 1);
      return static_cast<std::int64_t>(bits ^ sign) - static_cast<std::int64_t>(sign);
    } else {
      return static_cast<std::int64_t>(bits);
    }
  }
}

// The exact value num * 2^-frac_in quantised into the format <W, S, F, R, O>: returns the
// code c with value c * 2^-F. Requires |num| < 2^(bits(I)-2).
template <int W, bool S, int F, Rounding R, Overflow O, typename I>
constexpr std::int64_t quantize(I num, int frac_in) {
  const int d = frac_in - F;  // > 0: bits to drop; < 0: bits to append
  if (d > 0) return apply_overflow<W, S, O>(shift_right_round<R>(num, d));
  if (d == 0) return apply_overflow<W, S, O>(num);
  const int up = -d;  // exact: num * 2^up, only the range can be exceeded
  if constexpr (O == Overflow::Wrap) {
    if (up >= W) return 0;
    return apply_overflow<W, S, O>(static_cast<std::uint64_t>(num) << up);
  } else {
    constexpr std::int64_t lo = min_code<W, S>();
    constexpr std::int64_t hi = max_code<W, S>();
    if (num == 0) return 0;
    if (up >= 40) return num > 0 ? hi : lo;  // |num| >= 1, so |num * 2^up| > 2^33
    if (num > I{hi >> up}) return hi;
    if (num < I{-((-lo) >> up)}) return lo;  // ceil(lo / 2^up)
    return static_cast<std::int64_t>(num) << up;
  }
}

// Exact non-negative rational num/den (den > 0) quantised into <W, S, F, R, O>. Used where
// a format's value is not a binary fraction (unsigned-fraction fields: x / (2^n - 1)).
template <int W, bool S, Rounding R, Overflow O>
constexpr std::int64_t quantize_ratio(u128 num, u128 den) {
  u128 q = num / den;
  const u128 rem = num % den;
  if constexpr (R != Rounding::Truncate) {
    const u128 twice = rem * 2;
    if (twice > den) {
      ++q;
    } else if (twice == den) {
      if (R == Rounding::RoundHalfUp || (q & 1) != 0) ++q;
    }
  }
  constexpr std::int64_t hi = max_code<W, S>();
  if constexpr (O == Overflow::Saturate) {
    return q > static_cast<u128>(hi) ? hi : static_cast<std::int64_t>(q);
  } else {
    return apply_overflow<W, S, O>(static_cast<std::uint64_t>(q));
  }
}

// Position of the most significant set bit of a non-zero value (0 for 1).
constexpr int msb_index(std::uint64_t v) {
  return 63 - __builtin_clzll(v);
}

}  // namespace detail
}  // namespace vpsim::rtl
