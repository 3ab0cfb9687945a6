#include "sequencer/host/view_setup.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "sim/error.h"

namespace vpsim {
namespace {

constexpr double kSubsampleLimit = 2.0;         // voxels per pixel step, at most
constexpr double kSubsampleAllowance = 1e-12;   // relative, so that exactly 2 passes
constexpr double kSingularRatio = 1e-12;        // |det| / product of row norms
constexpr double kDiagonalTolerance = 1e-12;    // relative, for "G is diagonal"
constexpr double kSliceCountAllowance = 1e-12;  // relative, for floor((N−1)·z_sampling)

// --- Input checks ----------------------------------------------------------------------

void require_finite(const dmat4& m, const char* name) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(m[c][r]))
        fail("NonFiniteMatrix", "{} matrix entry (row {}, column {}) is {}", name, r, c, m[c][r]);
}

bool bottom_row_is_affine(const dmat4& m) {
  return m[0][3] == 0.0 && m[1][3] == 0.0 && m[2][3] == 0.0 && m[3][3] == 1.0;
}

// Linear 3×3 part of an affine 4×4 (column-major like GLM).
dmat3 linear_part(const dmat4& m) {
  dmat3 l(0.0);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) l[c][r] = m[c][r];
  return l;
}

dvec3 row_of(const dmat3& l, int r) {
  return dvec3(l[0][r], l[1][r], l[2][r]);
}

// |det| relative to the product of the row norms (1 for orthogonal rows, 0 when singular).
double singularity_ratio(const dmat3& l) {
  const double norms =
      glm::length(row_of(l, 0)) * glm::length(row_of(l, 1)) * glm::length(row_of(l, 2));
  if (!(norms > 0.0)) return 0.0;
  return std::abs(glm::determinant(l)) / norms;
}

// κ₂ of a 2×2 matrix [a b; c d] from its singular values, in a cancellation-free form:
// σ₁² + σ₂² = F, σ₁σ₂ = |ad − bc|, and F ± 2(ad − bc) are sums of squares.
double condition_2x2(double a, double b, double c, double d) {
  const double det = a * d - b * c;
  const double f = a * a + b * b + c * c + d * d;
  const double p = (a - d) * (a - d) + (b + c) * (b + c);  // F − 2·det
  const double q = (a + d) * (a + d) + (b - c) * (b - c);  // F + 2·det
  const double delta = std::abs(det);
  if (delta == 0.0) return std::numeric_limits<double>::infinity();
  return (f + std::sqrt(p * q)) / (2.0 * delta);
}

// --- Permutation ------------------------------------------------------------------------

// z_v = the voxel axis with the largest |ray component|; exact ties go to z, then y, then x.
int most_parallel_axis(const dvec3& d) {
  int k = 2;
  if (std::abs(d[1]) > std::abs(d[k])) k = 1;
  if (std::abs(d[0]) > std::abs(d[k])) k = 0;
  return k;
}

void set_permutation(ViewSetup& v) {
  const int k = most_parallel_axis(v.ray_voxel);
  v.axis = {(k + 1) % 3, (k + 2) % 3, k};  // x_v, y_v follow z_v in cyclic order
  v.flip = {false, false, v.ray_voxel[k] < 0.0};
  v.permutation = dmat4(0.0);
  v.permutation_inv = dmat4(0.0);
  v.permutation[3][3] = v.permutation_inv[3][3] = 1.0;
  for (int i = 0; i < 3; ++i) {
    const int a = v.axis[i];
    const double sign = v.flip[i] ? -1.0 : 1.0;
    const double shift = v.flip[i] ? v.volume_dims[a] - 1.0 : 0.0;
    v.permuted_dims[i] = v.volume_dims[a];
    // permuted_i = sign·voxel_a + shift  and  voxel_a = sign·permuted_i + shift.
    v.permutation[a][i] = sign;
    v.permutation[3][i] = shift;
    v.permutation_inv[i][a] = sign;
    v.permutation_inv[3][a] = shift;
  }
}

// --- Lighting space (Eq. 10) --------------------------------------------------------------

// (M·C)₃ₓ₃ = LR·LS with LS lower-triangular, positive diagonal (a QL factorisation), by
// Gram–Schmidt from the last column to the first, each step orthogonalised twice.
void set_lighting(ViewSetup& v, const dmat3& mc) {
  dmat3 q(0.0), ls(0.0);
  for (int j = 2; j >= 0; --j) {
    dvec3 a = mc[j];
    for (int pass = 0; pass < 2; ++pass)
      for (int i = j + 1; i < 3; ++i) {
        const double h = glm::dot(q[i], a);
        ls[j][i] += h;  // column j, row i
        a -= h * q[i];
      }
    const double n = glm::length(a);
    ls[j][j] = n;
    q[j] = a / n;
  }
  double diag = 0.0, off = 0.0;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) {
      double& largest = r == c ? diag : off;
      largest = std::max(largest, std::abs(ls[c][r]));
    }
  v.gradient_correction_diagonal = off <= kDiagonalTolerance * diag;
  if (v.gradient_correction_diagonal)
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r)
        if (r != c) ls[c][r] = 0.0;
  v.lighting_rotation = q;
  v.lighting_shear_scale = ls;
  // G = (LS⁻¹)ᵀ; LS⁻¹ is lower-triangular, so G is upper-triangular. Forward substitution keeps
  // the zeros exact.
  dmat3 inv(0.0);
  for (int c = 0; c < 3; ++c) {
    inv[c][c] = 1.0 / ls[c][c];
    for (int r = c + 1; r < 3; ++r) {
      double s = 0.0;
      for (int k = c; k < r; ++k) s += ls[k][r] * inv[c][k];
      inv[c][r] = -s / ls[r][r];
    }
  }
  v.gradient_correction = glm::transpose(inv);
}

}  // namespace

ViewSetup derive_view(const Scene& scene) {
  const Camera& cam = scene.camera;

  // --- Refusals -------------------------------------------------------------------------
  require_finite(cam.model, "Model");
  require_finite(cam.view, "View");
  require_finite(cam.projection, "Projection");
  require_finite(cam.viewport, "Viewport");
  require_finite(scene.correction, "Correction");
  if (cam.width <= 0 || cam.height <= 0)
    fail("EmptyViewport", "image size is {}×{} pixels; both must be positive", cam.width,
         cam.height);
  if (!(scene.z_sampling >= 0.5 && scene.z_sampling <= 8.0))
    fail("BadSamplingFactor", "Z sampling factor {} is outside [0.5, 8]", scene.z_sampling);
  if (!scene.volume) fail("InvalidVolume", "the scene has no volume");
  if (scene.active.enabled)
    for (int a = 0; a < 3; ++a)
      if (scene.active.lo[a] < 0 || scene.active.hi[a] < scene.active.lo[a] ||
          scene.active.hi[a] >= scene.volume->dims[a])
        fail("BadValue",
             "active_subvolume {} = {}..{}: 0 <= lo <= hi <= {} (the volume's size - 1)", "xyz"[a],
             scene.active.lo[a], scene.active.hi[a], scene.volume->dims[a] - 1);
  // With an active sub-volume the box is the volume (sim/scene.h, ActiveSubVolume).
  const std::array<int, 3> dims = scene.active_dims();
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    fail("InvalidVolume", "volume dimensions {}×{}×{} are not all positive", dims[0], dims[1],
         dims[2]);
  if (!bottom_row_is_affine(cam.projection))
    fail("PerspectiveUnsupported",
         "Projection bottom row is ({}, {}, {}, {}), not (0, 0, 0, 1): only orthographic "
         "(parallel) projection is supported",
         cam.projection[0][3], cam.projection[1][3], cam.projection[2][3], cam.projection[3][3]);
  const std::pair<const dmat4*, const char*> affine[] = {{&cam.model, "Model"},
                                                         {&cam.view, "View"},
                                                         {&cam.viewport, "Viewport"},
                                                         {&scene.correction, "Correction"}};
  for (const auto& [m, name] : affine)
    if (!bottom_row_is_affine(*m))
      fail("NonAffineMatrix", "{} bottom row is ({}, {}, {}, {}), not (0, 0, 0, 1)", name,
           (*m)[0][3], (*m)[1][3], (*m)[2][3], (*m)[3][3]);
  if (cam.viewport[0][0] * cam.viewport[1][1] - cam.viewport[1][0] * cam.viewport[0][1] == 0.0)
    fail("EmptyViewport", "Viewport matrix maps NDC x, y onto a region of zero area");

  ViewSetup v;
  v.volume_dims = dims;
  v.volume_base = scene.active_lo();
  v.width = cam.width;
  v.height = cam.height;
  v.z_sampling = scene.z_sampling;
  v.voxel_to_image =
      cam.viewport * cam.projection * cam.view * cam.model * scene.active_correction();
  const dmat3 l = linear_part(v.voxel_to_image);
  if (!(singularity_ratio(l) > kSingularRatio)) {
    std::string which = "the product";
    const std::pair<const dmat4*, const char*> parts[] = {{&cam.model, "Model"},
                                                          {&cam.view, "View"},
                                                          {&cam.projection, "Projection"},
                                                          {&cam.viewport, "Viewport"},
                                                          {&scene.correction, "Correction"}};
    for (const auto& [m, name] : parts)
      if (!(singularity_ratio(linear_part(*m)) > kSingularRatio)) {
        which = std::string(name) + " matrix";
        break;
      }
    fail("SingularTransform", "VP·P·V·M·C is singular (|det| / row norms = {:.3g}); {} is singular",
         singularity_ratio(l), which);
  }

  // --- Rays and Permutation ---------------------------------------------------------------
  // d = L⁻¹·e_z = (row0 × row1) / det(L): orthogonal to the x_i and y_i rows, one unit of D.
  v.ray_voxel = glm::cross(row_of(l, 0), row_of(l, 1)) / glm::determinant(l);
  set_permutation(v);

  // --- Eq. 2 ----------------------------------------------------------------------------
  v.mp = v.voxel_to_image * v.permutation_inv;
  const dmat4& mp = v.mp;  // mp[col][row]
  const double dxi_xv = mp[0][0], dxi_yv = mp[1][0], dxi_zv = mp[2][0], x0_i = mp[3][0];
  const double dyi_xv = mp[0][1], dyi_yv = mp[1][1], dyi_zv = mp[2][1], y0_i = mp[3][1];
  const double dD_xv = mp[0][2], dD_yv = mp[1][2], dD_zv = mp[2][2], d0_i = mp[3][2];

  // --- Eq. 4, known part: rows x_s, y_s of R equal rows x_i, y_i of M_p; slices -----------
  // z_s = dz_s z_v · z_v + Z0_s with dz_s z_v = z_sampling and Z0_s = 0 (slice 0 on z_v = 0).
  const double dzs_zv = scene.z_sampling;
  const double z0_s = 0.0;

  // --- Eq. 5: [dDx_s dDy_s]ᵀ = A⁻¹ [dDx_v dDy_v]ᵀ, A = [dx_s x_v dy_s x_v; dx_s y_v dy_s y_v] -
  const double a00 = dxi_xv, a01 = dyi_xv, a10 = dxi_yv, a11 = dyi_yv;
  const double det_a = a00 * a11 - a01 * a10;
  v.dD_xs = (a11 * dD_xv - a01 * dD_yv) / det_a;
  v.dD_ys = (a00 * dD_yv - a10 * dD_xv) / det_a;
  v.eq5_condition = condition_2x2(a00, a01, a10, a11);

  // --- Eq. 6, solved for the depth unknowns (the host fixes dz_s z_v and Z0_s) ------------
  v.dD_zs = (dD_zv - v.dD_xs * dxi_zv - v.dD_ys * dyi_zv) / dzs_zv;
  v.depth0 = d0_i - v.dD_xs * x0_i - v.dD_ys * y0_i - v.dD_zs * z0_s;

  // --- Eq. 3 ------------------------------------------------------------------------------
  v.depth_warp = dmat4(1.0);
  v.depth_warp[0][2] = v.dD_xs;
  v.depth_warp[1][2] = v.dD_ys;
  v.depth_warp[2][2] = v.dD_zs;
  v.depth_warp[3][2] = v.depth0;

  // --- Eq. 4 ------------------------------------------------------------------------------
  v.resample = dmat4(1.0);
  for (int c = 0; c < 4; ++c) {
    v.resample[c][0] = mp[c][0];
    v.resample[c][1] = mp[c][1];
  }
  v.resample[0][2] = 0.0;
  v.resample[1][2] = 0.0;
  v.resample[2][2] = dzs_zv;
  v.resample[3][2] = z0_s;

  // --- Eq. 7: R⁻¹ ----------------------------------------------------------------------------
  // With T = [dx_s x_v dx_s y_v; dy_s x_v dy_s y_v] = Aᵀ:
  //   z_v = (z_s − Z0_s) / dz_s z_v,  (x_v, y_v) = T⁻¹·((x_s, y_s) − (dx_s z_v, dy_s z_v)·z_v − t).
  v.dxv_xs = a11 / det_a;  // T⁻¹ = [t11 −t01; −t10 t00] / det, t01 = a10, t10 = a01
  v.dxv_ys = -a10 / det_a;
  v.dyv_xs = -a01 / det_a;
  v.dyv_ys = a00 / det_a;
  v.dzv_zs = 1.0 / dzs_zv;
  v.origin_zv = (0.0 - z0_s) * v.dzv_zs;  // +0, not −0
  // (x_s, y_s) moved by one z_s step at fixed x_v, y_v.
  const double cx = dxi_zv * v.dzv_zs, cy = dyi_zv * v.dzv_zs;
  v.dxv_zs = -(v.dxv_xs * cx + v.dxv_ys * cy);
  v.dyv_zs = -(v.dyv_xs * cx + v.dyv_ys * cy);
  const double tx = x0_i + dxi_zv * v.origin_zv, ty = y0_i + dyi_zv * v.origin_zv;
  v.origin_xv = -(v.dxv_xs * tx + v.dxv_ys * ty);
  v.origin_yv = -(v.dyv_xs * tx + v.dyv_ys * ty);
  v.resample_inv = dmat4(1.0);
  const double inv_rows[3][4] = {{v.dxv_xs, v.dxv_ys, v.dxv_zs, v.origin_xv},
                                 {v.dyv_xs, v.dyv_ys, v.dyv_zs, v.origin_yv},
                                 {0.0, 0.0, v.dzv_zs, v.origin_zv}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) v.resample_inv[c][r] = inv_rows[r][c];

  // --- Can't subsample: at most 2 voxels per pixel step along x_v or y_v -------------------
  v.voxels_per_pixel = std::max(std::max(std::abs(v.dxv_xs), std::abs(v.dxv_ys)),
                                std::max(std::abs(v.dyv_xs), std::abs(v.dyv_ys)));
  if (v.voxels_per_pixel > kSubsampleLimit * (1.0 + kSubsampleAllowance))
    fail("CantSubsample",
         "the image is {:.6g}× coarser than the volume (a pixel step moves {:.6g} voxels along "
         "x_v or y_v; at most {} allowed): enlarge the image or use a coarser volume",
         v.voxels_per_pixel, v.voxels_per_pixel, kSubsampleLimit);

  // --- Slices, loop bounds, spacing ------------------------------------------------------
  const double n_z = v.permuted_dims[2];
  v.last_slice =
      static_cast<int>(std::floor((n_z - 1.0) * dzs_zv * (1.0 + kSliceCountAllowance))) + 1;
  v.last_row = v.height;
  v.last_column = v.width;
  const dvec4 step_perm(v.dxv_zs, v.dyv_zs, v.dzv_zs, 0.0);
  const dvec4 step_object = scene.correction * (v.permutation_inv * step_perm);
  v.sample_spacing_object = glm::length(dvec3(step_object));
  v.sample_spacing_world = glm::length(dvec3(cam.model * step_object));
  // A pixel's prism holds 1/|det L| voxels per unit of D and is |ray_voxel| voxels long per
  // unit of D: its cross-section perpendicular to the ray has 1/(|det L|·|ray_voxel|) voxel
  // units of area.
  v.voxels_per_pixel_image =
      std::sqrt(1.0 / (std::abs(glm::determinant(l)) * glm::length(v.ray_voxel)));

  // --- Lighting space -----------------------------------------------------------------------
  set_lighting(v, linear_part(cam.model) * linear_part(scene.correction));

  // Entries overflow only for absurd inputs (|entries| near the double range).
  for (const dmat4* m : {&v.mp, &v.depth_warp, &v.resample, &v.resample_inv})
    if (!all_finite(*m))
      fail("SingularTransform", "view setup overflowed double precision (entries too large)");
  return v;
}

std::string describe(const ViewSetup& v) {
  auto axis_name = [&](int i) {
    static const char* names[] = {"x", "y", "z"};
    return fmt::format("{}{}", v.flip[i] ? "-" : "+", names[v.axis[i]]);
  };
  auto mat3 = [](const dmat3& m) {
    std::string out;
    for (int r = 0; r < 3; ++r)
      out += fmt::format("  [{:12.6g} {:12.6g} {:12.6g}]\n", m[0][r], m[1][r], m[2][r]);
    return out;
  };
  std::string s;
  s += fmt::format("volume {}×{}×{}, image {}×{}, z sampling {}\n", v.volume_dims[0],
                   v.volume_dims[1], v.volume_dims[2], v.width, v.height, v.z_sampling);
  s += "VP·P·V·M·C (voxel -> image):\n" + format_mat4(v.voxel_to_image);
  s += fmt::format("ray direction (voxel, per unit D): ({:.6g}, {:.6g}, {:.6g})\n", v.ray_voxel.x,
                   v.ray_voxel.y, v.ray_voxel.z);
  s += fmt::format(
      "permutation: x_v = {}, y_v = {}, z_v = {} (flipped: {}); permuted dims {}×{}×{}\n",
      axis_name(0), axis_name(1), axis_name(2), v.flip[2] ? "N-1-z" : "no", v.permuted_dims[0],
      v.permuted_dims[1], v.permuted_dims[2]);
  s += "PM (voxel -> permuted voxel):\n" + format_mat4(v.permutation);
  s += "M_p (Eq. 2, permuted voxel -> image):\n" + format_mat4(v.mp);
  s += "DW (Eq. 3, sample -> image):\n" + format_mat4(v.depth_warp);
  s += fmt::format("  dDx_s {:.9g}  dDy_s {:.9g}  dDz_s {:.9g}  depth0 {:.9g}\n", v.dD_xs, v.dD_ys,
                   v.dD_zs, v.depth0);
  s += "R (Eq. 4, permuted voxel -> sample):\n" + format_mat4(v.resample);
  s += "R^-1 (Eq. 7, sample -> permuted voxel):\n" + format_mat4(v.resample_inv);
  s += fmt::format(
      "  dx_v: x_s {:.9g}  y_s {:.9g}  z_s {:.9g}\n  dy_v: x_s {:.9g}  y_s {:.9g}  z_s {:.9g}\n"
      "  dz_v z_s {:.9g}\n  origin (x_v, y_v, z_v) = ({:.9g}, {:.9g}, {:.9g})\n",
      v.dxv_xs, v.dxv_ys, v.dxv_zs, v.dyv_xs, v.dyv_ys, v.dyv_zs, v.dzv_zs, v.origin_xv,
      v.origin_yv, v.origin_zv);
  s += fmt::format("loops: z_s < {} slices, y_s < {} rows, x_s < {} columns\n", v.last_slice,
                   v.last_row, v.last_column);
  s += fmt::format("sample spacing along rays: {:.9g} object units, {:.9g} world units\n",
                   v.sample_spacing_object, v.sample_spacing_world);
  s += fmt::format("voxels per pixel step (max): {:.6g} (limit 2); Eq. 5 condition {:.6g}\n",
                   v.voxels_per_pixel, v.eq5_condition);
  s += fmt::format("voxels per pixel in the image plane: {:.6g}\n", v.voxels_per_pixel_image);
  s += "LR (lighting rotation, Eq. 10):\n" + mat3(v.lighting_rotation);
  s += "LS (lighting shear-scale):\n" + mat3(v.lighting_shear_scale);
  s += fmt::format("G = (LS^-1)^T (gradient correction, {}):\n", v.gradient_correction_diagonal
                                                                     ? "diagonal: 3 multiplies"
                                                                     : "sheared: 6 multiplies");
  s += mat3(v.gradient_correction);
  return s;
}

}  // namespace vpsim
