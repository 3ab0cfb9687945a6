#include "testbench/scene/phantom.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "sim/error.h"

namespace vpsim {
namespace {

// One ellipsoid of the 3-D Shepp–Logan phantom: intensity added inside, semi-axes, centre,
// rotation about z in degrees. Table after the widely used "modified Shepp–Logan" 3-D set
// (Kak & Slaney geometry, Toft contrast); only the z rotations are kept.
struct Ellipsoid {
  double value, a, b, c, x0, y0, z0, phi_deg;
};
constexpr Ellipsoid kSheppLogan[] = {
    {1.0, .6900, .920, .810, 0, 0, 0, 0},     {-.8, .6624, .874, .780, 0, -.0184, 0, 0},
    {-.2, .1100, .310, .220, .22, 0, 0, -18}, {-.2, .1600, .410, .280, -.22, 0, 0, 18},
    {.1, .2100, .250, .410, 0, .35, -.15, 0}, {.1, .0460, .046, .050, 0, .1, .25, 0},
    {.1, .0460, .046, .050, 0, -.1, .25, 0},  {.1, .0460, .023, .050, -.08, -.605, 0, 0},
    {.1, .0230, .023, .020, 0, -.606, 0, 0},  {.1, .0230, .046, .020, .06, -.605, 0, 0},
};

double shepp_logan(double x, double y, double z) {
  double v = 0.0;
  for (const auto& e : kSheppLogan) {
    const double p = e.phi_deg * std::numbers::pi / 180.0;
    const double dx = x - e.x0, dy = y - e.y0, dz = z - e.z0;
    const double u = dx * std::cos(p) + dy * std::sin(p);
    const double w = -dx * std::sin(p) + dy * std::cos(p);
    if ((u * u) / (e.a * e.a) + (w * w) / (e.b * e.b) + (dz * dz) / (e.c * e.c) <= 1.0)
      v += e.value;
  }
  return v;
}

double marschner_lobb(double x, double y, double z) {
  constexpr double fm = 6.0, alpha = 0.25, pi = std::numbers::pi;
  const double r = std::sqrt(x * x + y * y);
  const double rho_r = std::cos(2.0 * pi * fm * std::cos(pi * r / 2.0));
  return (1.0 - std::sin(pi * z / 2.0) + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha));
}

double gaussians(double x, double y, double z) {
  struct Blob {
    double x, y, z, s, w;
  };
  constexpr Blob blobs[] = {{-0.3, -0.2, 0.1, 0.35, 0.9},
                            {0.35, 0.1, -0.2, 0.25, 0.7},
                            {0.0, 0.4, 0.3, 0.2, 0.6},
                            {0.1, -0.35, -0.35, 0.3, 0.5}};
  double v = 0.0;
  for (const auto& b : blobs) {
    const double d2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y) + (z - b.z) * (z - b.z);
    v += b.w * std::exp(-d2 / (2.0 * b.s * b.s));
  }
  return std::min(v, 1.0);
}

}  // namespace

std::int64_t& phantom_voxel_limit() {
  static std::int64_t limit = std::int64_t{4096} * 4096 * 4096;
  return limit;
}

Volume make_phantom(const PhantomSpec& spec) {
  for (int a = 0; a < 3; ++a)
    if (spec.dims[a] < 2 || spec.dims[a] > 4096)
      fail("ImpossibleSize", "phantom '{}': dimension {} = {} (allowed 2..4096)", spec.kind,
           "xyz"[a], spec.dims[a]);
  if (spec.bits != 8 && spec.bits != 16)
    fail("BadValue", "phantom '{}': bits = {} (8 or 16)", spec.kind, spec.bits);
  if (std::int64_t(spec.dims[0]) * spec.dims[1] * spec.dims[2] > phantom_voxel_limit())
    fail("TooLarge", "phantom '{}': {} x {} x {} voxels (this process allows at most {})",
         spec.kind, spec.dims[0], spec.dims[1], spec.dims[2], phantom_voxel_limit());

  double (*fn)(double, double, double) = nullptr;
  bool supersample = false;
  if (spec.kind == "shepp-logan") {
    fn = shepp_logan;
    supersample = true;
  } else if (spec.kind == "marschner-lobb") {
    fn = marschner_lobb;
  } else if (spec.kind == "gaussians") {
    fn = gaussians;
  } else if (spec.kind != "sphere") {
    fail("BadValue", "unknown phantom '{}' (shepp-logan, marschner-lobb, sphere, gaussians)",
         spec.kind);
  }

  Volume v;
  v.dims = spec.dims;
  v.word_bits = spec.bits;
  v.value_bits = spec.bits;
  v.words.resize(v.voxel_count());
  v.spacing = spec.spacing;
  v.correction = dmat4(1.0);
  for (int a = 0; a < 3; ++a) v.correction[a][a] = spec.spacing[a];
  v.native_type = "float64";
  v.source = "phantom:" + spec.kind;
  v.format = "procedural";
  const double maxcode = std::ldexp(1.0, spec.bits) - 1.0;
  v.mapping = {1.0 / maxcode, 0.0,
               fmt::format("code = round(value * {}), value in [0,1]", maxcode)};

  // Voxel index -> [-1, 1] across each axis.
  auto coord = [&](int a, double i) { return 2.0 * i / (spec.dims[a] - 1) - 1.0; };
  const double r2 = spec.radius * spec.radius;
  double vmin = 1e300, vmax = -1e300;
  for (int z = 0; z < spec.dims[2]; ++z)
    for (int y = 0; y < spec.dims[1]; ++y)
      for (int x = 0; x < spec.dims[0]; ++x) {
        double val = 0.0;
        if (fn && !supersample) {
          val = fn(coord(0, x), coord(1, y), coord(2, z));
        } else {
          for (int s = 0; s < 8; ++s) {
            const double px = coord(0, x + ((s & 1) ? 0.25 : -0.25));
            const double py = coord(1, y + ((s & 2) ? 0.25 : -0.25));
            const double pz = coord(2, z + ((s & 4) ? 0.25 : -0.25));
            val += fn ? fn(px, py, pz) : (px * px + py * py + pz * pz <= r2 ? 1.0 : 0.0);
          }
          val /= 8.0;
        }
        val = std::clamp(val, 0.0, 1.0);
        vmin = std::min(vmin, val);
        vmax = std::max(vmax, val);
        v.words[v.index(x, y, z)] = static_cast<uint16_t>(std::lround(val * maxcode));
      }
  v.native_min = vmin;
  v.native_max = vmax;
  v.validate();
  return v;
}

}  // namespace vpsim
