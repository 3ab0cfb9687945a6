// UInt<N>: a plain N-bit unsigned code (voxel fields, table indices, colour channels), and
// the two VLI field-conversion families that change its width (VLI_NOTES.md, "Field formats").
//
//   unsigned integer   value = code. Widened with zeros on the left, narrowed by dropping the
//                      left bits (i.e. modulo 2^M).
//   unsigned fraction  value = code / (2^N - 1), so 0 is 0.0 and all ones is 1.0. Widened by
//                      repeating the code's bits from the top (bit replication), narrowed by
//                      rounding to the nearest M-bit code of the same value.
//
// Storage is the smallest native word that holds N bits; the unused high bits are always
// clear (a UInt can only be built through from_raw, which keeps the low N bits).
#pragma once

#include <compare>
#include <cstdint>

#include "rtl_models/rounding.h"

namespace vpsim::rtl {

template <int N>
class UInt {
  static_assert(N >= 1 && N <= 64, "UInt<N>: 1 <= N <= 64");

 public:
  static constexpr int width = N;
  using storage_type = detail::storage_t<N>;
  static constexpr storage_type mask =
      static_cast<storage_type>(N == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << N) - 1);

  constexpr UInt() = default;

  // The low N bits of `raw` (the left bits of a wider value are dropped, as on an N-bit wire).
  static constexpr UInt from_raw(std::uint64_t raw) {
    UInt u;
    u.v_ = static_cast<storage_type>(raw & mask);
    return u;
  }
  static constexpr UInt zero() { return UInt{}; }
  static constexpr UInt max() { return from_raw(mask); }

  constexpr storage_type raw() const { return v_; }
  // Bit i (0 = least significant).
  constexpr bool bit(int i) const { return ((v_ >> i) & 1u) != 0; }
  // Bits [Lo, Lo + M) as an M-bit code.
  template <int M, int Lo = 0>
  constexpr UInt<M> slice() const {
    static_assert(Lo >= 0 && M >= 1 && Lo + M <= N, "UInt::slice out of range");
    return UInt<M>::from_raw(static_cast<std::uint64_t>(v_) >> Lo);
  }

  friend constexpr bool operator==(UInt a, UInt b) = default;
  friend constexpr auto operator<=>(UInt a, UInt b) = default;

 private:
  storage_type v_ = 0;
};

// ---- Unsigned integer fields -------------------------------------------------------------

// N -> M bits, M >= N: zeros on the left (value unchanged).
template <int M, int N>
constexpr UInt<M> uint_widen(UInt<N> x) {
  static_assert(M >= N, "uint_widen: target narrower than source");
  return UInt<M>::from_raw(x.raw());
}

// N -> M bits, M <= N: the left N - M bits are dropped (value modulo 2^M).
template <int M, int N>
constexpr UInt<M> uint_narrow(UInt<N> x) {
  static_assert(M <= N, "uint_narrow: target wider than source");
  return UInt<M>::from_raw(x.raw());
}

// Either direction by the unsigned-integer rule.
template <int M, int N>
constexpr UInt<M> uint_resize(UInt<N> x) {
  return UInt<M>::from_raw(x.raw());
}

// ---- Unsigned fraction fields ------------------------------------------------------------

// N -> M bits, M >= N: the N-bit code repeated from the top and cut to M bits, e.g. 4 -> 10
// bits: abcd -> abcdabcdab. The result is within 1 M-bit LSB of the exact value
// x * (2^M - 1) / (2^N - 1), exact at both ends and whenever N divides M
// (docs/rtl_models.md derives the bound).
template <int M, int N>
constexpr UInt<M> ufrac_widen(UInt<N> x) {
  static_assert(M >= N && M <= 64, "ufrac_widen: need N <= M <= 64");
  const std::uint64_t v = x.raw();
  std::uint64_t r = 0;
  int shift = M - N;  // where the next copy's least significant bit lands
  for (; shift > 0; shift -= N) r |= v << shift;
  r |= v >> (-shift);
  return UInt<M>::from_raw(r);
}

// N -> M bits, M <= N: the M-bit code nearest to the same value,
// round(x * (2^M - 1) / (2^N - 1)). No ties exist (2^N - 1 is odd), so this is the unique
// nearest code; 0 and all-ones map to 0 and all-ones.
template <int M, int N>
constexpr UInt<M> ufrac_narrow(UInt<N> x) {
  static_assert(M <= N && N <= 62, "ufrac_narrow: need M <= N <= 62");
  constexpr std::uint64_t den = (std::uint64_t{1} << N) - 1;
  constexpr std::uint64_t scale = (std::uint64_t{1} << M) - 1;
  if constexpr (N + M + 1 <= 64) {
    const std::uint64_t num = 2 * x.raw() * scale + den;
    return UInt<M>::from_raw(num / (2 * den));
  } else {
    const detail::u128 num = detail::u128{2} * x.raw() * scale + den;
    return UInt<M>::from_raw(static_cast<std::uint64_t>(num / (detail::u128{2} * den)));
  }
}

// Either direction by the unsigned-fraction rule.
template <int M, int N>
constexpr UInt<M> ufrac_resize(UInt<N> x) {
  if constexpr (M >= N) {
    return ufrac_widen<M>(x);
  } else {
    return ufrac_narrow<M>(x);
  }
}

}  // namespace vpsim::rtl
