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

}  // namespace vpsim::pipelines
