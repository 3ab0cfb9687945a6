// vpsim::ViewSetup — the host-side ("controlling software") derivation of the shear-image
// rendering parameters for one view (shear-image order paper §3.1–3.3 and §5).
//
// From the application's Model, View, Projection (orthographic) and Viewport matrices and the
// volume's Correction matrix it derives the Permutation PM, M_p (Eq. 2), the depth warp DW
// (Eq. 3), the resampling transform R (Eq. 4) through Eq. 5 and Eq. 6, its inverse R⁻¹ whose
// entries are the sequencer's stepping increments (Eq. 7, Fig. 6), depth0, the number of sample
// slices, the sample spacing along the rays, and the lighting-space factorisation of Eq. 10
// (gradient correction matrix G). Everything is double precision. docs/view-setup.md states
// the conventions, the permutation and tie rules, the conditioning bound and the refusals.
#pragma once

#include <array>
#include <string>

#include "sim/math.h"
#include "sim/scene.h"

namespace vpsim {

struct ViewSetup {
  // --- Inputs, as used -------------------------------------------------------------------
  std::array<int, 3> volume_dims{0, 0, 0};  // voxel x, y, z (unpermuted)
  // The first voxel of the active sub-volume in the stored volume (unpermuted; 0 = the whole
  // volume): volume_dims are then the box's and voxel u of the view is stored voxel base + u.
  std::array<int, 3> volume_base{0, 0, 0};
  int width = 0;                            // image size in pixels
  int height = 0;
  double z_sampling = 1.0;    // samples per permuted-voxel step along z_v (0.5..8)
  dmat4 voxel_to_image{1.0};  // VP·P·V·M·C, Eq. 1's left-hand side

  // Ray direction in (unpermuted) voxel coordinates: (VP·P·V·M·C)⁻¹·(0,0,1,0), i.e. the voxel
  // step that moves one unit of depth D along a ray (constant x_i, y_i).
  dvec3 ray_voxel{0.0, 0.0, 1.0};

  // --- Permutation (voxel -> permuted voxel) ----------------------------------------------
  dmat4 permutation{1.0};      // PM
  dmat4 permutation_inv{1.0};  // PM⁻¹
  // axis[i] = the voxel axis (0=x, 1=y, 2=z) that permuted axis i (x_v, y_v, z_v) is;
  // flip[i] = permuted axis i runs backwards (coordinate = N−1−voxel). Only z_v is flipped.
  std::array<int, 3> axis{0, 1, 2};
  std::array<bool, 3> flip{false, false, false};
  std::array<int, 3> permuted_dims{0, 0, 0};  // N along x_v, y_v, z_v

  // --- Eq. 2: M_p = VP·P·V·M·C·PM⁻¹ (permuted voxel -> image) -----------------------------
  dmat4 mp{1.0};

  // --- Eq. 3: depth warp DW (sample -> image) ---------------------------------------------
  dmat4 depth_warp{1.0};
  double dD_xs = 0.0;   // dDx_s: change of depth per pixel step in x_s
  double dD_ys = 0.0;   // dDy_s
  double dD_zs = 0.0;   // dDz_s: change of depth per sample step along the ray (> 0)
  double depth0 = 0.0;  // depth of sample (0, 0, 0)

  // --- Eq. 4 and Eq. 7: resampling R (permuted voxel -> sample) and R⁻¹ ----------------
  dmat4 resample{1.0};
  dmat4 resample_inv{1.0};
  // Entries of R⁻¹ (Eq. 7), the stepping increments of Fig. 6.
  double dxv_xs = 0.0, dxv_ys = 0.0, dxv_zs = 0.0;
  double dyv_xs = 0.0, dyv_ys = 0.0, dyv_zs = 0.0;
  double dzv_zs = 1.0;                                       // = 1 / z_sampling
  double origin_xv = 0.0, origin_yv = 0.0, origin_zv = 0.0;  // permuted voxel of sample 0
  // Loop bounds of Fig. 6 (exclusive): z_s < last_slice, y_s < last_row, x_s < last_column.
  // last_slice is the number of sample slices covering z_v ∈ [0, N_zv − 1].
  int last_slice = 0;
  int last_row = 0;     // = height
  int last_column = 0;  // = width

  // --- Derived figures -----------------------------------------------------------------
  // Distance between consecutive samples on a ray: |C·PM⁻¹·R⁻¹·e_z| and |M·C·PM⁻¹·R⁻¹·e_z|.
  double sample_spacing_object = 0.0;
  double sample_spacing_world = 0.0;
  // Largest |entry| of the voxels-per-pixel block [dxv_xs dxv_ys; dyv_xs dyv_ys]; at most 2.
  double voxels_per_pixel = 0.0;
  // Voxels per pixel in the image plane: the square root of the area, in voxel units, of one
  // pixel's footprint on the plane perpendicular to the ray in voxel space,
  // sqrt(1 / (|det L|·|ray_voxel|)) with L the linear part of voxel_to_image
  // (docs/view-setup.md, "Voxels per pixel"). 0.5 for a front view at 2 pixels per voxel.
  double voxels_per_pixel_image = 0.0;
  // κ₂ of Eq. 5's 2×2 matrix A = [dx_s x_v  dy_s x_v; dx_s y_v  dy_s y_v].
  double eq5_condition = 1.0;

  // --- Eq. 10: lighting space --------------------------------------------------------------
  // (M·C)₃ₓ₃ = LR·LS with LR orthogonal (a rotation when det(M·C) > 0) and LS lower-triangular
  // with a positive diagonal, so that G = (LS⁻¹)ᵀ is upper-triangular, the form of the
  // hardware gradient-correction matrix. Gradients in voxel space map to lighting space by G;
  // lights and the eye vector map from world to lighting space by LR⁻¹ = LRᵀ.
  dmat3 lighting_rotation{1.0};              // LR
  dmat3 lighting_shear_scale{1.0};           // LS
  dmat3 gradient_correction{1.0};            // G
  bool gradient_correction_diagonal = true;  // unsheared: 3 multiplies instead of 6
};

// Derives the view setup of `scene` (its camera, correction, volume dims and z_sampling).
// Throws vpsim::Error with code NonFiniteMatrix, NonAffineMatrix, PerspectiveUnsupported,
// EmptyViewport, InvalidVolume, BadSamplingFactor, SingularTransform or CantSubsample.
ViewSetup derive_view(const Scene& scene);

// Multi-line human-readable listing of every field.
std::string describe(const ViewSetup& v);

}  // namespace vpsim
