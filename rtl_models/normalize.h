// Normalizer: the vector-normalisation unit (gradient direction and magnitude).
//
// Ports: in  g = (gx, gy, gz), three signed components of format Comp (W <= 16 bits);
//        out n = g / |g| in format Out per component, |g| in format Mag, and a zero flag.
// Datapath: s = gx^2 + gy^2 + gz^2 exactly (2W bits unsigned: at most 3 * 2^(2W-2));
//           r = 1/sqrt(s) by a RecipSqrt unit, kept unrounded (mantissa y, exponent);
//           n_i = g_i * r and |g| = s * r, each exact product rounded once into Out / Mag.
// A zero vector has no direction: the unit outputs n = (0, 0, 0), |g| = 0 and sets `zero`
// (never a division by zero; the seed table is not read).
// Error: every n_i within E_n * |g_i| / |g| (<= E_n) of g_i / |g| before the output
// rounding, |g| within E_n * |g|, with E_n the RecipSqrt bound (rtl_models/recip.h).
#pragma once

#include <array>
#include <cstdint>

#include "rtl_models/arith.h"
#include "rtl_models/fixed.h"
#include "rtl_models/recip.h"

namespace vpsim::rtl {

template <FixedType Comp, FixedType Out, FixedType Mag, int TableBits, int Iterations, int IW>
class Normalizer {
  static_assert(Comp::is_signed && Comp::width <= 16, "Normalizer: signed components, W <= 16");

 public:
  // Exact sum of three squares.
  using SumSq =
      Fixed<2 * Comp::width, false, 2 * Comp::frac_bits, Rounding::Truncate, Overflow::Wrap>;
  using Rsqrt = RecipSqrt<SumSq, TableBits, Iterations, IW>;

  struct Result {
    std::array<Out, 3> n{};
    Mag magnitude{};
    bool zero = false;
  };

  Result operator()(const std::array<Comp, 3>& g) {
    std::uint64_t s = 0;
    for (const Comp& c : g) {
      const std::int64_t r = c.raw();
      s += static_cast<std::uint64_t>(r * r);
    }
    Result out;
    if (s == 0) {
      out.zero = true;
      return out;
    }
    const ScaledValue r = rsqrt_.scaled(SumSq::from_raw(static_cast<std::int64_t>(s)));
    using I = detail::wide_t<Comp::width + IW + 1>;
    for (int i = 0; i < 3; ++i) {
      const I p = static_cast<I>(g[i].raw()) * static_cast<I>(r.y);
      out.n[i] = detail::make<Out>(p, Comp::frac_bits + r.frac);
    }
    const detail::i128 m = static_cast<detail::i128>(s) * r.y;
    out.magnitude = detail::make<Mag>(m, SumSq::frac_bits + r.frac);
    return out;
  }

  Rsqrt& rsqrt_unit() { return rsqrt_; }

 private:
  Rsqrt rsqrt_;
};

}  // namespace vpsim::rtl
