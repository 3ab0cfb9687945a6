// Arithmetic primitives of the datapath: rounding multiplier, adders (wrapping or
// saturating), negation, linear interpolation unit.
//
// Each takes operands of any fixed-point formats and names its result format T; the result
// is the exact mathematical value of the operation rounded by T::rounding, then wrapped or
// saturated by T::overflow — one rounding, no hidden intermediate format. The exact value is
// formed in a 64-bit integer when it fits in 61 bits, otherwise in 128 bits; which one is a
// compile-time choice from the operand widths and does not change any result.
//
// Full-precision result formats (FullProduct, FullSum, FullDiff) are the narrowest formats
// that hold every exact result, so converting into them never rounds or overflows.
#pragma once

#include <cstdint>
#include <type_traits>

#include "rtl_models/fixed.h"

namespace vpsim::rtl {

namespace detail {

// Intermediate integer for exact values of up to `bits` magnitude bits.
template <int Bits>
using wide_t = std::conditional_t<(Bits <= 61), std::int64_t, i128>;

template <FixedType T, typename I>
constexpr T make(I num, int frac_in) {
  return T::from_raw(
      quantize<T::width, T::is_signed, T::frac_bits, T::rounding, T::overflow>(num, frac_in));
}

constexpr int max_int(int a, int b) {
  return a > b ? a : b;
}

// Both operands aligned to the larger fraction count: magnitude bits of each, and of a sum.
template <FixedType A, FixedType B>
struct Aligned {
  static constexpr int frac = max_int(A::frac_bits, B::frac_bits);
  static constexpr int bits =
      max_int(A::width + frac - A::frac_bits, B::width + frac - B::frac_bits) + 1;
  static_assert(bits <= 125, "operand formats too far apart to align exactly");
  using I = wide_t<bits>;
  static constexpr I a(A x) { return static_cast<I>(x.raw()) << (frac - A::frac_bits); }
  static constexpr I b(B y) { return static_cast<I>(y.raw()) << (frac - B::frac_bits); }
};

}  // namespace detail

// ---- Full-precision formats ---------------------------------------------------------------

// Holds every exact product of an A and a B (width WA + WB, fraction FA + FB).
template <FixedType A, FixedType B, Rounding R = Rounding::Truncate, Overflow O = Overflow::Wrap>
using FullProduct =
    Fixed<A::width + B::width, (A::is_signed || B::is_signed), A::frac_bits + B::frac_bits, R, O>;

namespace detail {
// Integer bits (sign included) of T once placed in a signed (Sig) or unsigned container.
template <FixedType T, bool Sig>
constexpr int int_bits_in() {
  return T::width - T::frac_bits + ((Sig && !T::is_signed) ? 1 : 0);
}
}  // namespace detail

// Holds every exact a + b.
template <FixedType A, FixedType B, Rounding R = Rounding::Truncate, Overflow O = Overflow::Wrap>
using FullSum =
    Fixed<detail::max_int(detail::int_bits_in<A, (A::is_signed || B::is_signed)>(),
                          detail::int_bits_in<B, (A::is_signed || B::is_signed)>()) +
              1 + detail::max_int(A::frac_bits, B::frac_bits),
          (A::is_signed || B::is_signed), detail::max_int(A::frac_bits, B::frac_bits), R, O>;

// Holds every exact a - b (always signed).
template <FixedType A, FixedType B, Rounding R = Rounding::Truncate, Overflow O = Overflow::Wrap>
using FullDiff =
    Fixed<((A::is_signed || B::is_signed)
               ? detail::max_int(detail::int_bits_in<A, true>(), detail::int_bits_in<B, true>())
               : detail::max_int(A::width - A::frac_bits, B::width - B::frac_bits)) +
              1 + detail::max_int(A::frac_bits, B::frac_bits),
          true, detail::max_int(A::frac_bits, B::frac_bits), R, O>;

// ---- Rounding multiplier --------------------------------------------------------------------

// a * b quantised into T (one rounding of the exact product).
template <FixedType T, FixedType A, FixedType B>
constexpr T mul(A a, B b) {
  using I = detail::wide_t<A::width + B::width>;
  const I p = static_cast<I>(a.raw()) * static_cast<I>(b.raw());
  return detail::make<T>(p, A::frac_bits + B::frac_bits);
}

// a * b exactly, in the full-precision product format.
template <FixedType A, FixedType B>
constexpr FullProduct<A, B> mul_full(A a, B b) {
  return mul<FullProduct<A, B>>(a, b);
}

// ---- Adders ---------------------------------------------------------------------------------

// a + b quantised into T.
template <FixedType T, FixedType A, FixedType B>
constexpr T add(A a, B b) {
  using Al = detail::Aligned<A, B>;
  return detail::make<T>(Al::a(a) + Al::b(b), Al::frac);
}

// a - b quantised into T.
template <FixedType T, FixedType A, FixedType B>
constexpr T sub(A a, B b) {
  using Al = detail::Aligned<A, B>;
  return detail::make<T>(Al::a(a) - Al::b(b), Al::frac);
}

// -a quantised into T.
template <FixedType T, FixedType A>
constexpr T neg(A a) {
  return detail::make<T>(-static_cast<std::int64_t>(a.raw()), A::frac_bits);
}

// |a| quantised into T.
template <FixedType T, FixedType A>
constexpr T abs(A a) {
  const std::int64_t r = a.raw();
  return detail::make<T>(r < 0 ? -r : r, A::frac_bits);
}

// Saturating adder/subtractor: the result in A's format, clamped to its range whatever A's
// own overflow mode (same fraction bits, so nothing is rounded).
template <FixedType A>
constexpr A sat_add(A a, A b) {
  return A::from_raw(add<with_overflow_t<A, Overflow::Saturate>>(a, b).raw());
}
template <FixedType A>
constexpr A sat_sub(A a, A b) {
  return A::from_raw(sub<with_overflow_t<A, Overflow::Saturate>>(a, b).raw());
}

// ---- Linear interpolation unit ----------------------------------------------------------

// a + w * (b - a) quantised into T, for a weight w of any non-negative-fraction format
// (typically Fixed<Ww, false, Ww, ...>: w in [0, 1 - 2^-Ww]). The value is exact before the
// one rounding into T. When T's grid contains A's (F_T >= F_A), T does not overflow and T
// rounds by Truncate or RoundHalfUp, this is bit-identical to the usual hardware form
// a + round_T(w * (b - a)); with RoundHalfEven the two differ on ties when a's last bit in T
// is odd (the exact form is the unbiased one).
template <FixedType T, FixedType A, FixedType B, FixedType Wt>
constexpr T lerp(A a, B b, Wt w) {
  static_assert(Wt::frac_bits >= 0, "lerp: weight needs F >= 0");
  using Al = detail::Aligned<A, B>;  // Al::bits bounds |b - a| as well
  constexpr int bits = detail::max_int(Al::bits + Wt::frac_bits, Al::bits + Wt::width) + 1;
  static_assert(bits <= 125, "lerp: formats too wide");
  using I = detail::wide_t<bits>;
  const I x = static_cast<I>(Al::a(a));
  const I d = static_cast<I>(Al::b(b)) - x;
  const I num = (x << Wt::frac_bits) + static_cast<I>(w.raw()) * d;
  return detail::make<T>(num, Al::frac + Wt::frac_bits);
}

}  // namespace vpsim::rtl
