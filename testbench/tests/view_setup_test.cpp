// Tests of the host-side view setup (sequencer/host/view_setup): Eq. 1–7 and Eq. 10 of the
// shear-image order paper as property tests over many seeded random views, a hand-computed
// view, the permutation tie rule, the Eq. 5 conditioning bound, and every refusal.
#include "sequencer/host/view_setup.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <utility>

#include "sim/error.h"
#include "sim/scene.h"
#include "test_support.h"

namespace vpsim {
namespace {

constexpr double kPi = std::numbers::pi;

// --- Matrix builders -------------------------------------------------------------------------

// OpenGL glOrtho.
dmat4 ortho(double l, double r, double b, double t, double n, double f) {
  return mat4_from_rows({2 / (r - l), 0, 0, -(r + l) / (r - l),   //
                         0, 2 / (t - b), 0, -(t + b) / (t - b),   //
                         0, 0, -2 / (f - n), -(f + n) / (f - n),  //
                         0, 0, 0, 1});
}

// NDC [-1, 1] -> x_i in [-0.5, w - 0.5], y_i in [-0.5, h - 0.5], D in [dn, df].
dmat4 viewport(int w, int h, double dn = 0.0, double df = 1.0) {
  return mat4_from_rows({w / 2.0, 0, 0, (w - 1) / 2.0,        //
                         0, h / 2.0, 0, (h - 1) / 2.0,        //
                         0, 0, (df - dn) / 2, (df + dn) / 2,  //
                         0, 0, 0, 1});
}

dmat4 affine(const dmat3& l, const dvec3& t = dvec3(0.0)) {
  dmat4 m(l);
  m[3] = dvec4(t, 1.0);
  return m;
}

dmat3 rot_axis(int axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  dmat3 r(1.0);
  r[a][a] = c;
  r[b][a] = -s;
  r[a][b] = s;
  r[b][b] = c;
  return r;
}

// The 24 proper signed permutation matrices (axis-aligned orientations).
std::array<dmat3, 24> axis_aligned_rotations() {
  std::array<dmat3, 24> out;
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  int n = 0;
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      dmat3 m(0.0);
      for (int r = 0; r < 3; ++r) m[p[r]][r] = (signs >> r & 1) ? -1.0 : 1.0;
      if (glm::determinant(m) > 0) out[n++] = m;
    }
  return out;
}

Scene make_scene(std::array<int, 3> dims, const dmat4& model, const dmat4& view,
                 const dmat4& projection, const dmat4& vp, const dmat4& correction, int w, int h,
                 double z_sampling = 1.0) {
  auto vol = std::make_shared<Volume>();
  vol->dims = dims;
  Scene s;
  s.volume = vol;
  s.correction = correction;
  s.camera.model = model;
  s.camera.view = view;
  s.camera.projection = projection;
  s.camera.viewport = vp;
  s.camera.width = w;
  s.camera.height = h;
  s.z_sampling = z_sampling;
  return s;
}

// A plain front view: 100³ voxels, identity model/correction, `px` object units per pixel.
Scene front_view(double px_x, double px_y, int w = 64, int h = 48) {
  return make_scene({100, 100, 100}, dmat4(1.0), dmat4(1.0),
                    ortho(-px_x * w / 2, px_x * w / 2, -px_y * h / 2, px_y * h / 2, -500, 500),
                    viewport(w, h), dmat4(1.0), w, h);
}

double max_abs(const dmat4& m) {
  double x = 0.0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) x = std::max(x, std::abs(m[c][r]));
  return x;
}

double max_abs_diff(const dmat4& a, const dmat4& b) {
  double x = 0.0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) x = std::max(x, std::abs(a[c][r] - b[c][r]));
  return x;
}

// --- Small eigen/singular value helpers (independent of the unit under test) -------------

// Eigenvalues of a symmetric 3×3 by cyclic Jacobi rotations.
dvec3 sym_eigenvalues(dmat3 a) {
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[1][0] * a[1][0] + a[2][0] * a[2][0] + a[2][1] * a[2][1];
    if (off < 1e-30 * (a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2])) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[q][p] == 0.0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[q][p]);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        dmat3 j(1.0);
        j[p][p] = c;
        j[q][q] = c;
        j[q][p] = s;
        j[p][q] = -s;
        a = glm::transpose(j) * a * j;
      }
  }
  return dvec3(a[0][0], a[1][1], a[2][2]);
}

double cond3(const dmat3& m) {
  const dvec3 e = sym_eigenvalues(glm::transpose(m) * m);
  const double hi = std::max({e.x, e.y, e.z}), lo = std::min({e.x, e.y, e.z});
  return std::sqrt(hi / lo);
}

// κ₂ of a 2×3 matrix of rows r0, r1 (rank 2): from the eigenvalues of B·Bᵀ.
double cond2x3(const dvec3& r0, const dvec3& r1) {
  const double p = glm::dot(r0, r0), q = glm::dot(r0, r1), r = glm::dot(r1, r1);
  const double mean = (p + r) / 2, dev = std::hypot((p - r) / 2, q);
  const double hi = mean + dev, lo = (p * r - q * q) / hi;
  return std::sqrt(hi / lo);
}

// κ₂ of a 2×2 via its 2×3 embedding.
double cond2(double a, double b, double c, double d) {
  return cond2x3(dvec3(a, b, 0), dvec3(c, d, 0));
}

// --- Random views ---------------------------------------------------------------------------

enum class Kind { Random, AxisAligned, Tie45, Diagonal, VoxelTie };

struct ViewCase {
  Scene scene;
  Kind kind = Kind::Random;
  double anisotropy = 1.0;  // max/min voxel spacing
  double shear_deg = 0.0;   // angle of the sheared axis
  bool square_pixels = true;
  double target_vpp = 1.0;     // voxels per pixel the zoom was set to
  bool zoom_converged = true;  // false: a near-tie view whose permutation flips with rounding
  dvec3 w_row0{1, 0, 0}, w_row1{0, 1, 0};  // object -> image x_i, y_i, for κ₂(W)
};

class ViewGen {
 public:
  explicit ViewGen(uint64_t seed) : rng_(seed) {}

  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  double log_uni(double a, double b) { return std::exp(uni(std::log(a), std::log(b))); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  bool coin(double p) { return uni(0, 1) < p; }

  dmat3 random_rotation() {
    std::normal_distribution<double> g;
    double q[4];
    double n = 0;
    do {
      for (double& x : q) x = g(rng_);
      n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    } while (n < 1e-6);
    const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    return glm::transpose(dmat3(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                                2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                                2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)));
  }

  dvec3 random_unit() { return random_rotation()[0]; }

  // View rotation (world -> eye) whose rays (eye −z) travel along world direction `dir`.
  dmat3 look_along(const dvec3& dir) {
    const dvec3 f = glm::normalize(dir);
    dvec3 up = random_unit();
    while (glm::length(glm::cross(f, up)) < 0.1) up = random_unit();
    const dvec3 s = glm::normalize(glm::cross(f, up));
    const dvec3 u = glm::cross(s, f);
    dmat3 v;
    for (int c = 0; c < 3; ++c) {
      v[c][0] = s[c];
      v[c][1] = u[c];
      v[c][2] = -f[c];
    }
    return v;
  }

  ViewCase next(int index) {
    static const std::array<dmat3, 24> aligned = axis_aligned_rotations();
    ViewCase vc;
    const int k = index % 20;
    vc.kind = k < 8    ? Kind::Random
              : k < 11 ? Kind::AxisAligned
              : k < 14 ? Kind::Tie45
              : k < 16 ? Kind::Diagonal
                       : Kind::VoxelTie;
    const bool isotropic = vc.kind == Kind::Tie45 || vc.kind == Kind::Diagonal;

    // Volume.
    std::array<int, 3> dims;
    for (int& d : dims) d = coin(0.05) ? 1 + pick(3) : 2 + pick(400);

    // Correction: spacings within a decade (anisotropy ≤ 10), optional gantry-style shear of
    // one axis by up to 30°, and an origin.
    dvec3 spacing;
    const double base = log_uni(0.1, 3.0);
    if (isotropic) {
      spacing = dvec3(std::exp2(std::round(std::log2(base))));
    } else {
      for (int i = 0; i < 3; ++i) spacing[i] = base * std::pow(10.0, uni(0, 1));
      if (coin(0.05)) spacing = dvec3(base, base * 10, base);  // exactly 1:10
    }
    vc.anisotropy =
        std::max({spacing.x, spacing.y, spacing.z}) / std::min({spacing.x, spacing.y, spacing.z});
    dmat3 shear(1.0);
    if (!isotropic && coin(0.6)) {
      vc.shear_deg = coin(0.1) ? 30.0 : uni(0, 30);
      const double t = std::tan(vc.shear_deg * kPi / 180), phi = uni(0, 2 * kPi);
      const int a = pick(3);
      shear[a][(a + 1) % 3] = t * std::cos(phi);
      shear[a][(a + 2) % 3] = t * std::sin(phi);
    }
    const dmat3 c3 = shear * dmat3(spacing.x, 0, 0, 0, spacing.y, 0, 0, 0, spacing.z);
    const dvec3 origin(uni(-100, 100), uni(-100, 100), uni(-100, 100));
    const dmat4 correction = affine(c3, isotropic ? dvec3(0.0) : origin);

    // Model: a similarity (rotation, uniform scale, translation).
    dmat3 m3(1.0);
    double scale = isotropic ? 1.0 : log_uni(0.25, 4.0);
    if (vc.kind == Kind::Random || vc.kind == Kind::VoxelTie) m3 = random_rotation();
    if (vc.kind == Kind::AxisAligned) scale = std::exp2(pick(5) - 2);
    const dmat4 model = affine(scale * m3, dvec3(uni(-50, 50), uni(-50, 50), uni(-50, 50)));

    // View rotation by kind.
    dmat3 v3;
    switch (vc.kind) {
      case Kind::Random:
        v3 = random_rotation();
        break;
      case Kind::AxisAligned:
        v3 = aligned[(index / 20) % 24];
        break;
      case Kind::Tie45: {
        const int combo = (index / 20) % 144;  // 3 axes × ±45° × 24 orientations
        v3 = rot_axis(combo % 3, (combo / 3 % 2 ? -1 : 1) * kPi / 4) * aligned[combo / 6];
        break;
      }
      case Kind::Diagonal: {
        const int s = (index / 20) % 8;
        v3 = look_along(dvec3(s & 1 ? -1 : 1, s & 2 ? -1 : 1, s & 4 ? -1 : 1));
        break;
      }
      case Kind::VoxelTie: {
        // A voxel-space ray direction with two or three equal components.
        dvec3 d(0.0);
        const int s = pick(8);
        if (coin(0.5)) {
          d = dvec3(s & 1 ? -1 : 1, s & 2 ? -1 : 1, s & 4 ? -1 : 1);
        } else {
          const int zero = pick(3);
          for (int i = 0; i < 3; ++i) d[i] = i == zero ? uni(-0.99, 0.99) : (s >> i & 1 ? -1 : 1);
        }
        v3 = look_along(m3 * (c3 * d));
        break;
      }
    }
    const dmat4 view = affine(v3, dvec3(uni(-20, 20), uni(-20, 20), uni(-300, 300)));

    // Image, pixels, depth range.
    const int w = coin(0.03) ? 1 : 1 + pick(640), h = coin(0.03) ? 1 : 1 + pick(480);
    vc.square_pixels = !coin(0.1);
    const double aspect = vc.square_pixels ? 1.0 : log_uni(0.67, 1.5);  // pixel height / width
    double dn = 0.0, df = 1.0;
    if (coin(0.5)) {
      dn = uni(0, 0.9);
      df = uni(dn + 0.01, 1.0);
    } else if (coin(0.2)) {
      dn = uni(-5, 0);
      df = uni(1, 5);
    }
    const double near = uni(-2000, 0), far = near + uni(10, 4000);
    const double cx = uni(-100, 100), cy = uni(-100, 100);
    double zs = log_uni(0.5, 8.0);
    if (coin(0.2)) zs = std::array<double, 5>{0.5, 1.0, 2.0, 4.0, 8.0}[pick(5)];

    auto build = [&](double px) {
      const double hw = px * w / 2, hh = px * aspect * h / 2;
      return make_scene(dims, model, view, ortho(cx - hw, cx + hw, cy - hh, cy + hh, near, far),
                        viewport(w, h, dn, df), correction, w, h, zs);
    };
    // Zoom: measure voxels per pixel at a fine pixel size, then scale the pixel size so that
    // the image is 0.5× to 2× the volume's resolution (exact 0.5 and 2 included).
    // Near a tie the permutation (and so the voxels-per-pixel block) can change with the
    // rounding of the rescaled matrices; then rescale again with the new permutation.
    double px = 1e-3 * base;
    const double target = coin(0.1) ? (coin(0.5) ? 2.0 : 0.5) : log_uni(0.5, 2.0);
    const auto vpp_at = [&](double p) {
      try {
        return derive_view(build(p)).voxels_per_pixel;
      } catch (const Error& e) {
        if (e.code() != "CantSubsample") throw;
        return std::numeric_limits<double>::infinity();
      }
    };
    double vpp = vpp_at(px);
    for (int pass = 0; pass < 8 && std::abs(vpp / target - 1) > 1e-9; ++pass) {
      px *= std::isfinite(vpp) ? target / vpp : 0.5;
      vpp = vpp_at(px);
    }
    vc.zoom_converged = std::abs(vpp / target - 1) <= 1e-9;
    while (!std::isfinite(vpp)) vpp = vpp_at(px *= 0.99);
    vc.target_vpp = vpp;
    vc.scene = build(px);
    const dmat4 w4 = viewport(w, h, dn, df) * vc.scene.camera.projection * view * model;
    vc.w_row0 = dvec3(w4[0][0], w4[1][0], w4[2][0]);
    vc.w_row1 = dvec3(w4[0][1], w4[1][1], w4[2][1]);
    return vc;
  }

 private:
  std::mt19937_64 rng_;
};

// The numeric bound on κ₂(A) over the tested domain (square pixels, similarity M, rigid V,
// anisotropy ≤ 10, shear ≤ 30°): √3 · 10 · κ₂(shear 30°), κ₂(shear θ) = ((t + √(t²+4))/2)²,
// t = tan θ; for 30° that is (7 + √13)/6.
const double kShear30Cond = (7.0 + std::sqrt(13.0)) / 6.0;
const double kEq5Bound = std::sqrt(3.0) * 10.0 * kShear30Cond;

struct Worst {
  double eq1 = 0, rrinv = 0, kappa_a = 0, kappa_ratio = 0, chain_ratio = 0, origin = 0, spacing = 0,
         lighting = 0;
  int views = 0, ties = 0, sheared = 0, flipped = 0, zoom_retries = 0;
  std::array<int, 3> zv_counts{0, 0, 0};
};

// --- Property test over random views ------------------------------------------------------------

TEST(ViewSetup, PropertiesOverRandomViews) {
  constexpr int kViews = 40000;
  ViewGen gen(0x5eed'1000'2003ULL);
  Worst worst;
  int failures = 0;
  for (int i = 0; i < kViews; ++i) {
    const ViewCase vc = gen.next(i);
    const Scene& s = vc.scene;
    const ViewSetup v = derive_view(s);
    ++worst.views;
    const auto fail_here = [&](const std::string& what) {
      ADD_FAILURE() << "view " << i << ": " << what << "\n" << describe(v);
      return ++failures > 10;
    };

    // Eq. 1: VP·P·V·M·C = DW·R·PM, entrywise to 1e-12·max(1, max|entry|).
    const dmat4 lhs =
        s.camera.viewport * s.camera.projection * s.camera.view * s.camera.model * s.correction;
    const double eq1 =
        max_abs_diff(lhs, v.depth_warp * v.resample * v.permutation) / std::max(1.0, max_abs(lhs));
    worst.eq1 = std::max(worst.eq1, eq1);
    if (eq1 > 1e-12 && fail_here("Eq. 1 error " + std::to_string(eq1))) break;

    // Eq. 4: third row of R has zeros in the first two columns; R·R⁻¹ = I.
    if ((v.resample[0][2] != 0.0 || v.resample[1][2] != 0.0) && fail_here("R row 3")) break;
    const double rr =
        max_abs_diff(v.resample * v.resample_inv, dmat4(1.0)) / std::max(1.0, max_abs(v.resample));
    worst.rrinv = std::max(worst.rrinv, rr);
    if (rr > 1e-12 && fail_here("R·R⁻¹ error " + std::to_string(rr))) break;

    // Permutation: z_v most parallel to the rays (ties allowed), rays travel +z_v, only z_v
    // flipped, x_v, y_v cyclic after z_v, PM consistent with axis/flip.
    const dvec3 d = dvec3(glm::inverse(lhs) * dvec4(0, 0, 1, 0));
    const double dz = std::abs(d[v.axis[2]]);
    const double dx = std::abs(d[v.axis[0]]), dy = std::abs(d[v.axis[1]]);
    if ((dz < dx * (1 - 1e-12) || dz < dy * (1 - 1e-12)) && fail_here("z_v not most parallel"))
      break;
    if (std::abs(dz - std::max(dx, dy)) <= 1e-9 * dz) ++worst.ties;
    const double dzv = (v.flip[2] ? -1.0 : 1.0) * d[v.axis[2]];
    if (!(dzv > 0) && fail_here("rays do not travel +z_v")) break;
    if (!(v.dD_zs > 0) && fail_here("dDz_s not positive")) break;
    if ((v.flip[0] || v.flip[1] || v.axis[0] != (v.axis[2] + 1) % 3 ||
         v.axis[1] != (v.axis[2] + 2) % 3) &&
        fail_here("axis order"))
      break;
    const std::array<int, 3>& n = s.volume->dims;
    for (int t = 0; t < 8; ++t) {  // volume corners map to the permuted box corners
      const dvec4 p(t & 1 ? n[0] - 1 : 0, t & 2 ? n[1] - 1 : 0, t & 4 ? n[2] - 1 : 0, 1);
      const dvec4 q = v.permutation * p;
      for (int a = 0; a < 3; ++a) {
        const double expect = v.flip[a] ? n[v.axis[a]] - 1 - p[v.axis[a]] : p[v.axis[a]];
        if (q[a] != expect) ADD_FAILURE() << "view " << i << ": PM corner " << t;
      }
      if (max_abs_diff(v.permutation_inv * v.permutation, dmat4(1.0)) != 0.0)
        ADD_FAILURE() << "view " << i << ": PM⁻¹";
    }
    for (int a = 0; a < 3; ++a)
      if (v.permuted_dims[a] != n[v.axis[a]]) ADD_FAILURE() << "view " << i << ": dims";
    ++worst.zv_counts[v.axis[2]];
    worst.flipped += v.flip[2];
    worst.sheared += vc.shear_deg > 0;

    // Sample (0,0,0) lies at image (0, 0, depth0) and on z_v = 0; any sample (x_s, y_s, z_s)
    // lies at image (x_s, y_s, depth0 + dDx_s x_s + dDy_s y_s + dDz_s z_s).
    if (v.origin_zv != 0.0 && fail_here("origin_zv")) break;
    for (int t = 0; t < 4; ++t) {
      const dvec4 smp =
          t == 0 ? dvec4(0, 0, 0, 1)
                 : dvec4(gen.pick(v.width), gen.pick(v.height), gen.pick(v.last_slice), 1);
      const dvec4 pv = v.resample_inv * smp;
      const dvec4 img = lhs * (v.permutation_inv * pv);
      const dvec4 expect(smp.x, smp.y,
                         v.depth0 + v.dD_xs * smp.x + v.dD_ys * smp.y + v.dD_zs * smp.z, 1);
      const double scale = std::max(1.0, max_abs(lhs)) *
                           std::max({1.0, std::abs(pv.x), std::abs(pv.y), std::abs(pv.z)});
      const double err = std::max({std::abs(img.x - expect.x), std::abs(img.y - expect.y),
                                   std::abs(img.z - expect.z)}) /
                         scale;
      worst.origin = std::max(worst.origin, err);
      if (err > 1e-12 && fail_here("sample position error " + std::to_string(err))) break;
      if (std::abs(pv.z - smp.z / s.z_sampling) > 1e-12 * (1 + smp.z))
        ADD_FAILURE() << "view " << i << ": z_v of slice " << smp.z;
    }

    // Slices cover z_v ∈ [0, N−1] and no more.
    const double nz1 = v.permuted_dims[2] - 1.0;
    if (((v.last_slice - 1) * v.dzv_zs > nz1 * (1 + 1e-12) || v.last_slice * v.dzv_zs <= nz1) &&
        fail_here("last_slice"))
      break;

    // Can't-subsample limit respected; zoom as constructed.
    if (v.voxels_per_pixel > 2 * (1 + 1e-12) && fail_here("voxels per pixel")) break;
    worst.zoom_retries += !vc.zoom_converged;
    if (vc.zoom_converged && v.voxels_per_pixel < 0.5 * (1 - 1e-9) && fail_here("zoom < 0.5"))
      break;
    if (std::abs(v.voxels_per_pixel / vc.target_vpp - 1) > 1e-9 &&
        fail_here("zoom " + std::to_string(v.voxels_per_pixel) + " vs " +
                  std::to_string(vc.target_vpp)))
      break;

    // Sample spacing: |C·d| scaled to one z_s step (1/z_sampling along z_v).
    const dmat3 c3(s.correction), m3(s.camera.model);
    const double step = v.dzv_zs / dz;
    const double so = glm::length(c3 * d) * step, sw = glm::length(m3 * (c3 * d)) * step;
    const double sp = std::max(std::abs(so / v.sample_spacing_object - 1),
                               std::abs(sw / v.sample_spacing_world - 1));
    worst.spacing = std::max(worst.spacing, sp);
    if (sp > 1e-12 && fail_here("sample spacing")) break;

    // Eq. 5 conditioning: κ₂(A) ≤ √3·κ₂(B) ≤ √3·κ₂(C)·κ₂(W), and the domain bound.
    const double ka = cond2(v.resample[0][0], v.resample[0][1], v.resample[1][0], v.resample[1][1]);
    const dvec3 b0(lhs[0][0], lhs[1][0], lhs[2][0]), b1(lhs[0][1], lhs[1][1], lhs[2][1]);
    const double kb = cond2x3(b0, b1);
    const double kw = cond2x3(vc.w_row0, vc.w_row1);
    const double kc = cond3(c3);
    if (std::abs(ka / v.eq5_condition - 1) > 1e-9 && fail_here("eq5_condition")) break;
    worst.kappa_a = std::max(worst.kappa_a, ka);
    worst.kappa_ratio = std::max(worst.kappa_ratio, ka / (std::sqrt(3.0) * kb));
    worst.chain_ratio = std::max(worst.chain_ratio, kb / (kc * kw));
    if (ka > std::sqrt(3.0) * kb * (1 + 1e-9) && fail_here("κ(A) > √3 κ(B)")) break;
    if (kb > kc * kw * (1 + 1e-9) && fail_here("κ(B) > κ(C) κ(W)")) break;
    if (vc.square_pixels && std::abs(kw - 1) > 1e-9 && fail_here("κ(W) ≠ 1")) break;
    if (vc.square_pixels && ka > kEq5Bound * (1 + 1e-9) && fail_here("κ(A) above bound")) break;

    // Eq. 10: LR orthogonal, LR·LS = (M·C)₃, LS lower-triangular with positive diagonal,
    // G = (LS⁻¹)ᵀ upper-triangular, diagonal exactly when unsheared.
    const dmat3 mc = m3 * c3, lr = v.lighting_rotation, ls = v.lighting_shear_scale,
                g = v.gradient_correction;
    double lerr = 0;
    const dmat3 orth = glm::transpose(lr) * lr - dmat3(1.0), fact = lr * ls - mc,
                gi = g * glm::transpose(ls) - dmat3(1.0);
    double mcmax = 0;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) {
        mcmax = std::max(mcmax, std::abs(mc[c][r]));
        lerr = std::max({lerr, std::abs(orth[c][r]), std::abs(gi[c][r])});
        if (r < c && ls[c][r] != 0.0) ADD_FAILURE() << "view " << i << ": LS not lower";
        if (r > c && g[c][r] != 0.0) ADD_FAILURE() << "view " << i << ": G not upper";
      }
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) lerr = std::max(lerr, std::abs(fact[c][r]) / mcmax);
    worst.lighting = std::max(worst.lighting, lerr);
    if (lerr > 1e-12 && fail_here("lighting factorisation " + std::to_string(lerr))) break;
    if (!(ls[0][0] > 0 && ls[1][1] > 0 && ls[2][2] > 0) && fail_here("LS diagonal")) break;
    if (v.gradient_correction_diagonal != (vc.shear_deg == 0.0) && fail_here("G diagonal flag"))
      break;
  }
  std::cout << std::setprecision(10) << "views " << worst.views << " (exact or near ties "
            << worst.ties << ", sheared " << worst.sheared << ", z_v = x/y/z " << worst.zv_counts[0]
            << "/" << worst.zv_counts[1] << "/" << worst.zv_counts[2] << ", flipped "
            << worst.flipped << ", zoom not at target " << worst.zoom_retries
            << ")\n  worst Eq. 1 relative error " << worst.eq1 << "\n  worst R·R⁻¹ error "
            << worst.rrinv << "\n  worst sample-position error " << worst.origin
            << "\n  worst spacing relative error " << worst.spacing
            << "\n  worst lighting factorisation error " << worst.lighting << "\n  worst κ(A) "
            << worst.kappa_a << " (bound " << kEq5Bound << ")"
            << "\n  worst κ(A) / (√3 κ(B)) " << worst.kappa_ratio << "\n  worst κ(B) / (κ(C) κ(W)) "
            << worst.chain_ratio << "\n";
  RecordProperty("views", worst.views);
  RecordProperty("worst_eq1", std::to_string(worst.eq1));
  RecordProperty("worst_kappa_a", std::to_string(worst.kappa_a));
  EXPECT_GE(worst.views, 10000);
  EXPECT_GT(worst.ties, 1000);
  EXPECT_GT(worst.zv_counts[0], 1000);
  EXPECT_GT(worst.zv_counts[1], 1000);
  EXPECT_GT(worst.zv_counts[2], 1000);
}

// The bound is tight in its ingredients: the 30° shear's condition number is (7 + √13)/6.
TEST(ViewSetup, ShearConditionFormula) {
  dmat3 sh(1.0);
  sh[2][1] = std::tan(kPi / 6);
  EXPECT_NEAR(cond3(sh), kShear30Cond, 1e-12);
  EXPECT_NEAR(cond3(dmat3(1, 0, 0, 0, 10, 0, 0, 0, 1)), 10.0, 1e-12);
  EXPECT_NEAR(kEq5Bound, 30.6156, 1e-4);
  // The submultiplicative κ₂(shear)·κ₂(scale) over-estimates sup κ₂(C) on the domain; a grid
  // over spacings (decade box, 21 steps per axis), sheared axis and shear direction gives the
  // figure quoted in docs/view-setup.md.
  double sup_c = 0;
  const double t = std::tan(kPi / 6);
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j)
      for (int k = 0; k <= 20; ++k)
        for (int a = 0; a < 3; ++a)
          for (int f = 0; f < 36; ++f) {
            dmat3 s(1.0);
            s[a][(a + 1) % 3] = t * std::cos(f * kPi / 18);
            s[a][(a + 2) % 3] = t * std::sin(f * kPi / 18);
            const dmat3 c = s * dmat3(std::pow(10, i / 20.0), 0, 0, 0, std::pow(10, j / 20.0), 0, 0,
                                      0, std::pow(10, k / 20.0));
            sup_c = std::max(sup_c, cond3(c));
          }
  std::cout << std::setprecision(10) << "grid sup κ(C) " << sup_c << ", √3·sup κ(C) "
            << std::sqrt(3.0) * sup_c << "\n";
  EXPECT_LE(sup_c, 10 * kShear30Cond);
  EXPECT_GE(sup_c, 13.7);
}

// An adversarial search of the tested domain for the largest κ₂(A): the worst corners of the
// anisotropy box, a 30° shear of each axis in several directions, and view directions refined
// by a local random search from the voxel diagonals and edge ties.
TEST(ViewSetup, Eq5BoundAdversarialSearch) {
  ViewGen gen(77);
  double worst = 0;
  const dvec3 corners[] = {{1, 1, 10},  {1, 10, 1},  {10, 1, 1},
                           {1, 10, 10}, {10, 1, 10}, {10, 10, 1}};
  const auto kappa = [](const dmat3& c3, const dvec3& dir_voxel) {
    // Orthographic square-pixel view whose rays run along C·dir_voxel in object space.
    const dvec3 f = glm::normalize(c3 * dir_voxel);
    const dvec3 up = std::abs(f.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
    const dvec3 sd = glm::normalize(glm::cross(f, up)), u = glm::cross(sd, f);
    dmat3 v;
    for (int c = 0; c < 3; ++c) {
      v[c][0] = sd[c];
      v[c][1] = u[c];
      v[c][2] = -f[c];
    }
    const Scene s = make_scene({64, 64, 64}, dmat4(1.0), affine(v), ortho(-8, 8, -8, 8, -500, 500),
                               viewport(256, 256), affine(c3), 256, 256);
    return derive_view(s).eq5_condition;
  };
  for (const dvec3& sp : corners)
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 8; ++k) {
        dmat3 sh(1.0);
        const double t = std::tan(kPi / 6), phi = k * kPi / 4;
        sh[a][(a + 1) % 3] = t * std::cos(phi);
        sh[a][(a + 2) % 3] = t * std::sin(phi);
        const dmat3 c3 = sh * dmat3(sp.x, 0, 0, 0, sp.y, 0, 0, 0, sp.z);
        for (int start = 0; start < 8; ++start) {
          dvec3 best(start & 1 ? -1 : 1, start & 2 ? -1 : 1, start & 4 ? -1 : 1);
          double kbest = kappa(c3, best);
          for (int step = 0; step < 60; ++step) {
            const double r = 0.3 * std::pow(0.93, step);
            const dvec3 trial = best + r * gen.random_unit();
            const double kt = kappa(c3, trial);
            if (kt > kbest) kbest = kt, best = trial;
          }
          worst = std::max(worst, kbest);
        }
      }
  std::cout << std::setprecision(10) << "adversarial worst κ(A) " << worst << " (bound "
            << kEq5Bound << ")\n";
  RecordProperty("adversarial_worst_kappa_a", std::to_string(worst));
  EXPECT_LE(worst, kEq5Bound);
}

// --- A view computed by hand ----------------------------------------------------------------

TEST(ViewSetup, HandComputedFrontView) {
  // 10³ voxels, identity model/view/correction, a 10×10 image over x, y ∈ [−5, 5], near 0,
  // far 20: x_i = x + 4.5, y_i = y + 4.5, D = −z/20. Rays travel −z, so z_v = 9 − z.
  const Scene s = make_scene({10, 10, 10}, dmat4(1.0), dmat4(1.0), ortho(-5, 5, -5, 5, 0, 20),
                             viewport(10, 10), dmat4(1.0), 10, 10, 2.0);
  const ViewSetup v = derive_view(s);
  EXPECT_EQ(v.axis, (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(v.flip, (std::array<bool, 3>{false, false, true}));
  EXPECT_DOUBLE_EQ(v.ray_voxel.z, -20.0);
  EXPECT_DOUBLE_EQ(v.depth0, -9.0 / 20);  // voxel z = 9 is the front slice
  EXPECT_DOUBLE_EQ(v.dD_xs, 0.0);
  EXPECT_DOUBLE_EQ(v.dD_ys, 0.0);
  EXPECT_DOUBLE_EQ(v.dD_zs, 1.0 / 40);  // half a voxel per sample
  EXPECT_DOUBLE_EQ(v.dxv_xs, 1.0);
  EXPECT_DOUBLE_EQ(v.dyv_ys, 1.0);
  EXPECT_DOUBLE_EQ(v.dxv_ys, 0.0);
  EXPECT_DOUBLE_EQ(v.dzv_zs, 0.5);
  EXPECT_DOUBLE_EQ(v.origin_xv, -4.5);
  EXPECT_DOUBLE_EQ(v.origin_yv, -4.5);
  EXPECT_EQ(v.last_slice, 19);  // z_v = 0, 0.5, ..., 9
  EXPECT_EQ(v.last_row, 10);
  EXPECT_EQ(v.last_column, 10);
  EXPECT_DOUBLE_EQ(v.sample_spacing_object, 0.5);
  EXPECT_DOUBLE_EQ(v.eq5_condition, 1.0);
  EXPECT_TRUE(v.gradient_correction_diagonal);
  const std::string text = describe(v);
  for (const char* key : {"M_p (Eq. 2", "DW (Eq. 3", "R (Eq. 4", "R^-1 (Eq. 7", "depth0",
                          "z_v = -z", "19 slices", "G = (LS^-1)^T", "diagonal: 3 multiplies"})
    EXPECT_NE(text.find(key), std::string::npos) << key << "\n" << text;
}

// --- Voxels per pixel in the image plane (docs/view-setup.md, "Voxels per pixel") ----------
// Tolerance of the hand-computed figures: the figure is sqrt(1 / (|det L|·|d|)) from about a
// dozen double operations (the matrix product, det, the cross product, a length, a sqrt),
// each within 2^-53 relative, so 1e-14 relative holds with a tenfold margin; a wrong formula
// is off by a factor of at least √2 (0.5 against 0.3536 below).
constexpr double kVppTolerance = 1e-14;

TEST(ViewSetup, ImagePlaneVoxelsPerPixelOfAFrontViewAtTwoPixelsPerVoxel) {
  // 10³ unit voxels, x, y ∈ [−5, 5] onto 20×20 pixels: 2 pixels per voxel, so a pixel covers
  // half a voxel along each image axis: 0.5 in the image plane, and the per-axis step 0.5.
  const Scene s = make_scene({10, 10, 10}, dmat4(1.0), dmat4(1.0), ortho(-5, 5, -5, 5, 0, 20),
                             viewport(20, 20), dmat4(1.0), 20, 20);
  const ViewSetup v = derive_view(s);
  EXPECT_NEAR(v.voxels_per_pixel_image, 0.5, 0.5 * kVppTolerance);
  EXPECT_NEAR(v.voxels_per_pixel, 0.5, 0.5 * kVppTolerance);
  EXPECT_NE(describe(v).find("voxels per pixel in the image plane: 0.5\n"), std::string::npos)
      << describe(v);
}

TEST(ViewSetup, ImagePlaneVoxelsPerPixelOfAnisotropicVoxelsSeenFromTheSide) {
  // Spacing 1 × 1 × 2 mm, seen along voxel x (the model turns object x onto the eye's −z):
  // image x_i follows object z (voxel z · 2 mm), y_i follows y. 20 pixels over 10 mm: a pixel
  // is 0.5 mm, i.e. 0.5 voxels along y and 0.25 along z, an area of 0.125 voxel units in the
  // plane perpendicular to the ray: sqrt(0.125) = 0.353553. The per-axis step (the chip's
  // limit) is the larger, 0.5.
  dmat3 turn(0.0);  // columns: images of object x, y, z in eye coordinates
  turn[0][2] = -1;  // object x -> eye −z (away from the viewer)
  turn[1][1] = 1;   // object y -> eye y
  turn[2][0] = 1;   // object z -> eye x
  const dmat4 correction = affine(dmat3(1, 0, 0, 0, 1, 0, 0, 0, 2));
  const Scene s = make_scene({8, 10, 5}, affine(turn), dmat4(1.0), ortho(-5, 5, -5, 5, -20, 20),
                             viewport(20, 20), correction, 20, 20);
  const ViewSetup v = derive_view(s);
  EXPECT_EQ(v.axis[2], 0);  // rays along voxel x
  EXPECT_NEAR(v.voxels_per_pixel_image, std::sqrt(0.125), std::sqrt(0.125) * kVppTolerance);
  EXPECT_NEAR(v.voxels_per_pixel, 0.5, 0.5 * kVppTolerance);
}

TEST(ViewSetup, ImagePlaneVoxelsPerPixelIsPixelOverSpacingForIsotropicVoxelsAtAnyRotation) {
  // Isotropic 0.5 mm voxels, 64 pixels over 16 mm: 0.25 mm = half a voxel per pixel whatever
  // the rotation, while the per-axis step moves with it (0.5/√2 at 45° about the view axis,
  // larger where the slices are sheared). Then sheared, anisotropic views checked against the
  // slice-area form: figure² = |det T⁻¹| · |d_k| / |d| (the sheared slice's pixel area times
  // the cosine between the ray and z_v), computed from other entries (T⁻¹ through Eq. 7's
  // 2×2 inverse, κ ≤ 30.6): 1e-12 relative is 30 × a few 1e-16 roundings with a large margin.
  const dmat4 correction = affine(dmat3(0.5));
  for (const dvec3 axis : {dvec3(1, 2, 3), dvec3(0, 1, 0), dvec3(-1, 1, 1), dvec3(3, -1, 0.5)})
    for (double deg : {0.0, 17.0, 45.0, 71.0, 130.0}) {
      const dmat4 model = glm::rotate(dmat4(1.0), deg * kPi / 180, glm::normalize(axis));
      const Scene s = make_scene({32, 32, 32}, model, dmat4(1.0), ortho(-8, 8, -8, 8, -40, 40),
                                 viewport(64, 64), correction, 64, 64);
      const ViewSetup v = derive_view(s);
      EXPECT_NEAR(v.voxels_per_pixel_image, 0.5, 0.5 * kVppTolerance) << deg;
    }
  const double t = std::tan(20 * kPi / 180);
  const dmat3 c3(0.5, 0, 0, 0, 0.5, 0, 0, 2 * t, 2);  // gantry tilt, spacing 0.5 × 0.5 × 2
  for (double deg : {0.0, 25.0, 60.0, 100.0}) {
    const dmat4 model = glm::rotate(dmat4(1.0), deg * kPi / 180, glm::normalize(dvec3(1, 1, 0)));
    const Scene s = make_scene({64, 64, 32}, model, dmat4(1.0), ortho(-32, 32, -32, 32, -200, 200),
                               viewport(128, 128), affine(c3), 128, 128);
    const ViewSetup v = derive_view(s);
    const double det_t_inv = std::abs(v.dxv_xs * v.dyv_ys - v.dxv_ys * v.dyv_xs);
    const double cosine = std::abs(v.ray_voxel[v.axis[2]]) / glm::length(v.ray_voxel);
    const double slice_form = std::sqrt(det_t_inv * cosine);
    EXPECT_NEAR(v.voxels_per_pixel_image, slice_form, slice_form * 1e-12) << deg;
  }
}

TEST(ViewSetup, AnisotropicShearedGradientCorrection) {
  // Gantry tilt: the z axis leans 20° towards y; spacing 0.5 × 0.5 × 2.
  dmat3 c3(0.5, 0, 0, 0, 0.5, 0, 0, 2 * std::tan(20 * kPi / 180), 2);
  const Scene s =
      make_scene({64, 64, 32}, dmat4(1.0), dmat4(1.0), ortho(-32, 32, -32, 32, -100, 100),
                 viewport(128, 128), affine(c3), 128, 128);
  const ViewSetup v = derive_view(s);
  EXPECT_FALSE(v.gradient_correction_diagonal);
  const dmat3 g = v.gradient_correction;
  EXPECT_TRUE(g[1][0] != 0.0 || g[2][0] != 0.0 || g[2][1] != 0.0);  // sheared: 6 multiplies
  // G maps a voxel-space gradient to the lighting-space normal: for f = world y, the voxel
  // gradient is (∂f/∂x_v) = C₃ᵀ·(0,1,0) and G·that is LRᵀ·(0,1,0).
  const dvec3 grad_voxel = glm::transpose(c3) * dvec3(0, 1, 0);
  const dvec3 n_light = g * grad_voxel;
  const dvec3 expect = glm::transpose(v.lighting_rotation) * dvec3(0, 1, 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(n_light[k], expect[k], 1e-14);
}

// --- Tie rule, with exactly representable matrices ----------------------------------------

ViewSetup tie_view(const dvec3& ray_world) {
  // A view matrix made of small integers whose third row is −ray: the ray direction in voxel
  // coordinates is computed without rounding, so ties are exact.
  const dvec3 f = ray_world;
  dvec3 up = std::abs(f.y) < std::abs(f.x) || std::abs(f.y) < std::abs(f.z) ? dvec3(0, 1, 0)
                                                                            : dvec3(1, 0, 0);
  const dvec3 s = glm::cross(f, up), u = glm::cross(s, f);
  dmat3 v(0.0);
  for (int c = 0; c < 3; ++c) {
    v[c][0] = s[c];
    v[c][1] = u[c];
    v[c][2] = -f[c];
  }
  return derive_view(make_scene({8, 8, 8}, dmat4(1.0), affine(v), ortho(-8, 8, -8, 8, -64, 64),
                                viewport(32, 32), dmat4(1.0), 32, 32));
}

TEST(ViewSetup, TieRulePrefersZThenY) {
  struct Case {
    dvec3 ray;
    int zv;
  };
  const Case cases[] = {{{1, 0, 1}, 2},   {{-1, 0, 1}, 2},   {{1, 0, -1}, 2}, {{0, 1, 1}, 2},
                        {{0, -1, -1}, 2}, {{1, 1, 0}, 1},    {{-1, 1, 0}, 1}, {{1, -1, 0}, 1},
                        {{1, 1, 1}, 2},   {{-1, -1, -1}, 2}, {{1, -1, 1}, 2}, {{2, 1, 1}, 0},
                        {{1, 2, 1}, 1},   {{1, 1, 2}, 2},    {{-2, 1, 1}, 0}};
  for (const Case& c : cases) {
    const ViewSetup v = tie_view(c.ray);
    const dvec3 d = v.ray_voxel;
    EXPECT_EQ(v.axis[2], c.zv) << "ray " << c.ray.x << "," << c.ray.y << "," << c.ray.z;
    EXPECT_EQ(v.flip[2], d[c.zv] < 0) << "ray " << c.ray.x << "," << c.ray.y << "," << c.ray.z;
    EXPECT_EQ(v.axis[0], (c.zv + 1) % 3);
    EXPECT_EQ(v.axis[1], (c.zv + 2) % 3);
    // The tie really is exact in the ray direction the unit computed.
    if (c.ray.x == c.ray.z || -c.ray.x == c.ray.z) {
      EXPECT_EQ(std::abs(d.x), std::abs(d.z));
    }
  }
}

TEST(ViewSetup, AllAxisAlignedOrientations) {
  for (const dmat3& r : axis_aligned_rotations()) {
    const ViewSetup v =
        derive_view(make_scene({5, 6, 7}, dmat4(1.0), affine(r), ortho(-4, 4, -3, 3, -10, 10),
                               viewport(16, 12), dmat4(1.0), 16, 12));
    // Rays travel along world −(third row of r), one voxel axis exactly.
    const dvec3 ray = -dvec3(r[0][2], r[1][2], r[2][2]);
    int k = 0;
    while (ray[k] == 0) ++k;
    EXPECT_EQ(v.axis[2], k);
    EXPECT_EQ(v.flip[2], ray[k] < 0);
    EXPECT_EQ(v.dxv_zs, 0.0);
    EXPECT_EQ(v.dyv_zs, 0.0);
    EXPECT_EQ(v.dD_xs, 0.0);
    EXPECT_EQ(v.dD_ys, 0.0);
    const std::array<int, 3> dims{5, 6, 7};
    EXPECT_EQ(v.last_slice, dims[k]);
  }
}

// --- Refusals -------------------------------------------------------------------------------

std::string refusal_code(const Scene& s, std::string* message = nullptr) {
  try {
    derive_view(s);
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.code();
  }
  return "accepted";
}

TEST(ViewSetup, RefusesNonFiniteEntries) {
  const char* names[] = {"Model", "View", "Projection", "Viewport", "Correction"};
  for (int which = 0; which < 5; ++which)
    for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
      Scene s = front_view(1, 1);
      dmat4* m[] = {&s.camera.model, &s.camera.view, &s.camera.projection, &s.camera.viewport,
                    &s.correction};
      (*m[which])[2][1] = bad;  // row 1, column 2
      std::string msg;
      EXPECT_EQ(refusal_code(s, &msg), "NonFiniteMatrix") << names[which];
      EXPECT_NE(msg.find(names[which]), std::string::npos) << msg;
      EXPECT_NE(msg.find("row 1, column 2"), std::string::npos) << msg;
    }
}

TEST(ViewSetup, RefusesSingularTransform) {
  Scene s = front_view(1, 1);
  s.camera.model[1][1] = 0.0;  // flattens y
  std::string msg;
  EXPECT_EQ(refusal_code(s, &msg), "SingularTransform");
  EXPECT_NE(msg.find("Model"), std::string::npos) << msg;
  s = front_view(1, 1);
  s.correction = affine(dmat3(1, 0, 0, 0, 1, 0, 1, 0, 0));  // z axis along x
  EXPECT_EQ(refusal_code(s, &msg), "SingularTransform");
  EXPECT_NE(msg.find("Correction"), std::string::npos) << msg;
}

TEST(ViewSetup, RefusesPerspectiveAndNonAffine) {
  Scene s = front_view(1, 1);
  s.camera.projection = mat4_from_rows({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1.2, -2.2, 0, 0, -1, 0});
  EXPECT_EQ(refusal_code(s), "PerspectiveUnsupported");
  s = front_view(1, 1);
  s.camera.model[3][3] = 2.0;
  EXPECT_EQ(refusal_code(s), "NonAffineMatrix");
}

TEST(ViewSetup, RefusesEmptyViewport) {
  const std::array<std::pair<int, int>, 4> sizes{{{0, 10}, {10, 0}, {-4, 10}, {10, -1}}};
  for (auto [w, h] : sizes) {
    Scene s = front_view(1, 1);
    s.camera.width = w;
    s.camera.height = h;
    EXPECT_EQ(refusal_code(s), "EmptyViewport") << w << "×" << h;
  }
  Scene s = front_view(1, 1);
  s.camera.viewport[0][0] = 0.0;
  EXPECT_EQ(refusal_code(s), "EmptyViewport");
}

TEST(ViewSetup, SamplingFactorRange) {
  for (double zs : {0.4, 8.5, 0.0, -1.0, std::nan("")}) {
    Scene s = front_view(1, 1);
    s.z_sampling = zs;
    EXPECT_EQ(refusal_code(s), "BadSamplingFactor") << zs;
  }
  for (double zs : {0.5, 1.0, 3.0, 8.0}) {
    Scene s = front_view(1, 1);
    s.z_sampling = zs;
    EXPECT_EQ(refusal_code(s), "accepted") << zs;
    EXPECT_EQ(derive_view(s).last_slice, static_cast<int>(std::floor(99 * zs)) + 1);
  }
}

TEST(ViewSetup, RefusesMissingVolume) {
  Scene s = front_view(1, 1);
  s.volume = nullptr;
  EXPECT_EQ(refusal_code(s), "InvalidVolume");
}

TEST(ViewSetup, CantSubsampleBeyondTwoVoxelsPerPixel) {
  std::string msg;
  EXPECT_EQ(refusal_code(front_view(2.0, 2.0)), "accepted");
  EXPECT_EQ(refusal_code(front_view(2.0, 1.0)), "accepted");
  EXPECT_EQ(refusal_code(front_view(2.01, 1.0), &msg), "CantSubsample");
  EXPECT_NE(msg.find("2.01"), std::string::npos) << msg;
  EXPECT_EQ(refusal_code(front_view(1.0, 2.01), &msg), "CantSubsample");
  EXPECT_NE(msg.find("2.01"), std::string::npos) << msg;
  // Exactly 2 after rounding through a rotated, non-square, odd-sized view.
  for (int t = 0; t < 64; ++t) {
    ViewGen gen(1234 + t);
    Scene s = front_view(1.0, 1.0, 37 + t, 23 + 2 * t);
    s.camera.view = affine(gen.random_rotation(), dvec3(3, -7, 1));
    const double vpp = derive_view(s).voxels_per_pixel;
    for (double target : {2.0, 2.0 * (1 + 1e-9)}) {
      Scene z = s;
      const double k = target / vpp;
      z.camera.projection[0][0] /= k;
      z.camera.projection[1][1] /= k;
      EXPECT_EQ(refusal_code(z), target == 2.0 ? "accepted" : "CantSubsample") << t;
    }
  }
}

}  // namespace
}  // namespace vpsim
