// ReflectanceMap and Shader — illumination by diffuse and specular reflectance maps.
//
// Host side (build): a cube map of 6 faces × S × S entries (S = rmap_size) over directions in
// lighting space; texel (i, j) of face ±a is the direction (±1 on axis a, u, v on the next two
// axes cyclically) with u = -1 + 2i/(S-1), v = -1 + 2j/(S-1) (edge texels lie on the cube
// edges, so neighbouring faces agree there). Each entry holds, in double then rounded half
// even to U4.F (F = rmap_frac, saturated at 16 - 2^-F), the light sums of that direction
//   D = Σ_l I_l · f(N·L_l)        f = |x| bidirectional, max(0, x) else
//   S = Σ_l I_l · f(N·H_l)^exponent
// with lights and the eye vector rotated into lighting space by LR⁻¹ (Eq. 10). The material
// is applied after the lookup (apply_material), so that gradient-magnitude modulation can
// scale the emissive, diffuse and specular terms separately.
// Lookup (per sample, from the 16-bit block-normalised direction n): face = the axis of the
// largest |n_a| (ties: x, then y, then z) and its sign; u = n_b / |n_a| by the reciprocal
// unit (rtl::Reciprocal, 8-bit seed table, one Newton iteration, 28 internal fraction bits);
// texel coordinate t = (u + 1)(S - 1)/2 with rmap_coord_frac fraction bits (round half
// even); nearest entry or bilinear of four (lerps rounded half even to F).
// Material: kd = round(E·f_e) + round(round(K_d·D)·f_d), ks = round(round(K_s·S)·f_s)
// (registers E, K_d, K_s in U4.F; modulation factors f in U1.gm_frac, 1.0 when off).
// Shader: c'_k = min(1, round(c_k · kd) + round(ks · sc_k)) in U1.color_frac, sc the specular
// colour register; a zero gradient uses D = S = 0 (kd = emissive). Alpha passes unchanged.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipelines/datapath.h"
#include "pipelines/interpolate.h"
#include "rtl_models/fixed.h"
#include "rtl_models/recip.h"
#include "sim/math.h"
#include "sim/scene.h"

namespace vpsim::pipelines {

// Light sums (D, S) of a map entry, or the coefficients (kd, ks) after apply_material.
struct Reflectance {
  int64_t kd = 0;  // U4.rmap_frac
  int64_t ks = 0;
};

struct MaterialRegisters {
  int64_t emissive = 0, diffuse = 0, specular = 0;  // U4.rmap_frac
};

inline Reflectance apply_material(const Reflectance& sums, const MaterialRegisters& m, int64_t fe,
                                  int64_t fd, int64_t fs, int rf, int gf) {
  Reflectance r;
  r.kd = round_shift_half_even(m.emissive * fe, gf) +
         round_shift_half_even(round_shift_half_even(m.diffuse * sums.kd, rf) * fd, gf);
  r.ks = round_shift_half_even(round_shift_half_even(m.specular * sums.ks, rf) * fs, gf);
  return r;
}

// apply_material with the three factors 1.0 (2^gf: no modulation): round(x · 2^gf · 2^-gf) = x
// exactly, so kd = E + round(K_d·D) and ks = round(K_s·S), the same numbers
// (Shader.UnmodulatedMaterialIsTheModulatedOneAtOne).
inline Reflectance apply_material_unmodulated(const Reflectance& sums, const MaterialRegisters& m,
                                              int rf) {
  return {m.emissive + round_shift_half_even(m.diffuse * sums.kd, rf),
          round_shift_half_even(m.specular * sums.ks, rf)};
}

// Whether a sample's light depends on the direction of its normal at these modulation
// factors (a diffuse or specular term survives). Such a sample with a zero gradient is lit by
// the emissive term alone, while any non-zero gradient, however tiny, gets the full direction:
// Phong shading with a normalised gradient is discontinuous at g = 0, and the tiers count these
// samples (docs/datapath.md, "Zero and tiny gradients").
inline bool lit_by_direction(const MaterialRegisters& m, int64_t fd, int64_t fs) {
  return (m.diffuse != 0 && fd != 0) || (m.specular != 0 && fs != 0);
}

// Phong terms of a unit normal in lighting space, in double (the map's source and the exact
// form used for attribution).
struct PhongTerms {
  std::vector<dvec3> l, h;  // unit light and half vectors in lighting space
  std::vector<double> intensity;
  bool bidirectional = true;
  double emissive = 0, diffuse = 0, specular = 0, exponent = 1;
  // Light sums D, S of unit normal n (no material).
  void sums(const dvec3& n, double& d, double& s) const;
  Reflectance sums_fixed(const dvec3& n, int frac) const;
};

// Lights and eye vector (world space) rotated into lighting space by lr⁻¹ = lrᵀ.
PhongTerms make_phong_terms(const Shading& shading, const dvec3& to_viewer_world,
                            const dmat3& lighting_rotation);

class ReflectanceMap {
 public:
  using RecipIn = rtl::Fixed<15, false, 0, rtl::Rounding::Truncate, rtl::Overflow::Wrap>;
  using Recip = rtl::Reciprocal<RecipIn, 8, 1, 28>;

  ReflectanceMap() = default;
  ReflectanceMap(const PhongTerms& terms, const DatapathConfig& c);
  // The chip's lookup unit alone (no texels: the chip reads them from its SRAM).
  explicit ReflectanceMap(const DatapathConfig& c)
      : s_(c.rmap_size), bilinear_(c.rmap_bilinear), frac_(c.rmap_frac), cf_(c.rmap_coord_frac) {}

  // Reflectance for a block-normalised direction (largest |n_a| in [2^14, 2^15)).
  Reflectance lookup(const std::array<int32_t, 3>& n) {
    return lookup(n, [this](std::size_t i) -> const Reflectance& { return map_[i]; });
  }
  // The same with the texels read through read_texel(i), i = (face · S + j) · S + i_u: the chip
  // reads them from its reflectance-map SRAM (loaded with texels()).
  template <class Texel>
  Reflectance lookup(const std::array<int32_t, 3>& n, Texel&& read_texel) {
    // The default coordinate fraction and map size as constants.
    return at_widths<kDefaultWidths.rmap_coord_frac, kDefaultWidths.rmap_size>(
        [&](auto cf, auto s) { return lookup_at(n, read_texel, cf, s); }, cf_, s_);
  }
  const std::vector<Reflectance>& texels() const { return map_; }

  int size() const { return s_; }
  const Reflectance& texel(int face, int i, int j) const {
    return map_[(static_cast<std::size_t>(face) * s_ + j) * s_ + i];
  }
  uint64_t reciprocal_reads() const { return recip_.seed_table().reads(); }

 private:
  int s_ = 32;
  bool bilinear_ = true;
  int frac_ = 12;
  int cf_ = 8;
  std::vector<Reflectance> map_;
  Recip recip_;
  // lookup's arithmetic with cf = cf_ and s = s_, each an int or a Width<N> (pipelines/
  // datapath.h).
  template <class Texel, class Cf, class S>
  Reflectance lookup_at(const std::array<int32_t, 3>& n, Texel& read_texel, Cf cf, S s);
};

template <class Texel, class Cf, class S>
Reflectance ReflectanceMap::lookup_at(const std::array<int32_t, 3>& n, Texel& read_texel, Cf cf,
                                      S s) {
  const int32_t ax = n[0] < 0 ? -n[0] : n[0], ay = n[1] < 0 ? -n[1] : n[1],
                az = n[2] < 0 ? -n[2] : n[2];
  int a = 0;
  int32_t m = ax;
  if (ay > m) {
    a = 1;
    m = ay;
  }
  if (az > m) {
    a = 2;
    m = az;
  }
  const int face = 2 * a + (n[a] < 0 ? 1 : 0);
  const rtl::ScaledValue r = recip_.scaled(RecipIn::from_raw(m));
  // t = (u + 1)(S - 1)/2 with cf fraction bits; half = (S - 1) · 2^(cf - 1).
  const int64_t half = static_cast<int64_t>(s - 1) << (cf - 1);
  const int64_t y = static_cast<int64_t>(r.y);
  auto coord = [&](int32_t nb) {
    const int64_t t = round_shift<rtl::Rounding::RoundHalfEven>(nb * y * half, r.frac) + half;
    return saturate(t, 0, 2 * half);
  };
  const int64_t tu = coord(n[(a + 1) % 3]), tv = coord(n[(a + 2) % 3]);
  const std::size_t f = static_cast<std::size_t>(face) * std::size_t(s) * std::size_t(s);
  if (!bilinear_) {
    const int64_t i = round_shift<rtl::Rounding::RoundHalfUp>(tu, cf);
    const int64_t j = round_shift<rtl::Rounding::RoundHalfUp>(tv, cf);
    return read_texel(f + std::size_t(j * s + i));
  }
  const int64_t mask = (int64_t{1} << cf) - 1;
  const int i0 = static_cast<int>(tu >> cf), j0 = static_cast<int>(tv >> cf);
  const int64_t wu = tu & mask, wv = tv & mask;
  const int i1 = wu ? i0 + 1 : i0, j1 = wv ? j0 + 1 : j0;
  const Reflectance p00 = read_texel(f + std::size_t(j0 * s + i0));
  const Reflectance p01 = read_texel(f + std::size_t(j0 * s + i1));
  const Reflectance p10 = read_texel(f + std::size_t(j1 * s + i0));
  const Reflectance p11 = read_texel(f + std::size_t(j1 * s + i1));
  Reflectance out;
  out.kd = lerp_code(lerp_code(p00.kd, p01.kd, wu, cf), lerp_code(p10.kd, p11.kd, wu, cf), wv, cf);
  out.ks = lerp_code(lerp_code(p00.ks, p01.ks, wu, cf), lerp_code(p10.ks, p11.ks, wu, cf), wv, cf);
  return out;
}

// Shader arithmetic: colour channel c (U1.cf) by kd, plus ks · sc (sc: U1.cf register).
inline int64_t shade_channel(int64_t c, int64_t sc, const Reflectance& r, int cf, int rf) {
  const int64_t v = round_shift<rtl::Rounding::RoundHalfEven>(c * r.kd, rf) +
                    round_shift<rtl::Rounding::RoundHalfEven>(sc * r.ks, rf);
  const int64_t one = int64_t{1} << cf;
  return v > one ? one : v;
}

}  // namespace vpsim::pipelines
