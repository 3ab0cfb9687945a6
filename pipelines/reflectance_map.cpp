#include "pipelines/reflectance_map.h"

#include <algorithm>
#include <cmath>

#include "pipelines/interpolate.h"

namespace vpsim::pipelines {
namespace {

double power(double x, double e) {
  if (e == std::floor(e) && e >= 0.0 && e <= 64.0) {
    double r = 1.0, b = x;
    for (int k = static_cast<int>(e); k; k >>= 1, b *= b)
      if (k & 1) r *= b;
    return r;
  }
  return std::pow(x, e);
}

int64_t quantise_u4(double v, int frac) {
  const int64_t hi = (int64_t{16} << frac) - 1;
  return saturate(static_cast<int64_t>(std::nearbyint(std::ldexp(std::max(v, 0.0), frac))), 0, hi);
}

}  // namespace

void PhongTerms::sums(const dvec3& n, double& d, double& s) const {
  double sd = 0.0, ss = 0.0;
  for (std::size_t k = 0; k < l.size(); ++k) {
    double nl = glm::dot(n, l[k]), nh = glm::dot(n, h[k]);
    if (bidirectional) {
      nl = std::abs(nl);
      nh = std::abs(nh);
    } else {
      nl = std::max(0.0, nl);
      nh = std::max(0.0, nh);
    }
    sd += intensity[k] * nl;
    ss += intensity[k] * power(nh, exponent);
  }
  d = sd;
  s = ss;
}

Reflectance PhongTerms::sums_fixed(const dvec3& n, int frac) const {
  double d, s;
  sums(n, d, s);
  return {quantise_u4(d, frac), quantise_u4(s, frac)};
}

PhongTerms make_phong_terms(const Shading& s, const dvec3& to_viewer_world, const dmat3& lr) {
  PhongTerms t;
  const dmat3 lr_inv = glm::transpose(lr);
  const dvec3 v = lr_inv * to_viewer_world;
  for (const Light& light : s.lights) {
    const dvec3 l = lr_inv * glm::normalize(light.direction);
    const dvec3 hv = l + v;
    const double hn = glm::length(hv);
    t.l.push_back(l);
    t.h.push_back(hn > 0.0 ? hv / hn : dvec3(0.0));
    t.intensity.push_back(light.intensity);
  }
  t.bidirectional = s.bidirectional;
  t.emissive = s.material.emissive;
  t.diffuse = s.material.diffuse;
  t.specular = s.material.specular;
  t.exponent = s.material.exponent;
  return t;
}

ReflectanceMap::ReflectanceMap(const PhongTerms& terms, const DatapathConfig& c)
    : s_(c.rmap_size), bilinear_(c.rmap_bilinear), frac_(c.rmap_frac), cf_(c.rmap_coord_frac) {
  map_.resize(static_cast<std::size_t>(6) * s_ * s_);
  for (int face = 0; face < 6; ++face) {
    const int a = face / 2;
    const double sign = (face & 1) ? -1.0 : 1.0;
    for (int j = 0; j < s_; ++j)
      for (int i = 0; i < s_; ++i) {
        dvec3 d(0.0);
        d[a] = sign;
        d[(a + 1) % 3] = -1.0 + 2.0 * i / (s_ - 1);
        d[(a + 2) % 3] = -1.0 + 2.0 * j / (s_ - 1);
        map_[(static_cast<std::size_t>(face) * s_ + j) * s_ + i] =
            terms.sums_fixed(glm::normalize(d), frac_);
      }
  }
}

Reflectance ReflectanceMap::lookup(const std::array<int32_t, 3>& n) {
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
  const int64_t half = static_cast<int64_t>(s_ - 1) << (cf_ - 1);
  const int64_t y = static_cast<int64_t>(r.y);
  auto coord = [&](int32_t nb) {
    const int64_t t = round_shift<rtl::Rounding::RoundHalfEven>(nb * y * half, r.frac) + half;
    return saturate(t, 0, 2 * half);
  };
  const int64_t tu = coord(n[(a + 1) % 3]), tv = coord(n[(a + 2) % 3]);
  const Reflectance* f = &map_[static_cast<std::size_t>(face) * s_ * s_];
  if (!bilinear_) {
    const int64_t i = round_shift<rtl::Rounding::RoundHalfUp>(tu, cf_);
    const int64_t j = round_shift<rtl::Rounding::RoundHalfUp>(tv, cf_);
    return f[j * s_ + i];
  }
  const int64_t mask = (int64_t{1} << cf_) - 1;
  const int i0 = static_cast<int>(tu >> cf_), j0 = static_cast<int>(tv >> cf_);
  const int64_t wu = tu & mask, wv = tv & mask;
  const int i1 = wu ? i0 + 1 : i0, j1 = wv ? j0 + 1 : j0;
  const Reflectance &p00 = f[j0 * s_ + i0], &p01 = f[j0 * s_ + i1], &p10 = f[j1 * s_ + i0],
                    &p11 = f[j1 * s_ + i1];
  Reflectance out;
  out.kd =
      lerp_code(lerp_code(p00.kd, p01.kd, wu, cf_), lerp_code(p10.kd, p11.kd, wu, cf_), wv, cf_);
  out.ks =
      lerp_code(lerp_code(p00.ks, p01.ks, wu, cf_), lerp_code(p10.ks, p11.ks, wu, cf_), wv, cf_);
  return out;
}

}  // namespace vpsim::pipelines
