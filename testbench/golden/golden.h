// Golden references: two double-precision renderers of a vpsim::Scene that sample the same
// points and therefore agree to rounding.
//
//  * render_golden  — shear-image order (paper §3, Eq. 1–8, Fig. 6): a voxelStepper makes
//    slices of z-interpolated samples, a sampleStepper walks x_s fastest, y_s, then z_s with
//    DDA increments from R⁻¹ and interpolates bilinearly within the slice buffer.
//  * render_raycast — full image order: one ray per pixel centre from the inverse of
//    VP·P·V·M·C, intersected with the same sample slices, trilinear in the 8 voxels.
//
// Both share the per-sample classification, shading and compositing code; docs/golden.md
// gives every convention and formula. Both use sim/ only.
#pragma once

#include <array>
#include <cstdint>
#include <functional>

#include "sim/image.h"
#include "sim/math.h"
#include "sim/scene.h"

namespace vpsim {

// Counters of one render.
struct GoldenStats {
  uint64_t samples = 0;              // samples inside the volume (and crop box) and processed
  uint64_t samples_skipped_ert = 0;  // inside samples not processed because their ray ended
  uint64_t rays = 0;                 // pixels of the image
  uint64_t rays_terminated = 0;      // rays stopped by early ray termination
  // Depth buffers: samples that failed the depth test (counted in `samples`, not blended),
  // inside samples not processed because their ray's later samples all fail it, such rays.
  uint64_t samples_failed_depth = 0;
  uint64_t samples_skipped_depth = 0;
  uint64_t rays_stopped_depth = 0;
  int slices = 0;                    // sample slices z_s = 0 .. slices-1
  int z_axis = 2;                    // unpermuted voxel axis chosen as z_v (0=x 1=y 2=z)
  bool z_flipped = false;            // z_v = N-1-z
  double seconds = 0.0;              // host wall time of the render
  // Interpolation lerps (one multiply each, over every channel) when the render was asked to
  // count them (count_lerps), else 0; lerp_channels: the channels each sample interpolates.
  // Per channel per sample: lerps / lerp_channels / samples (paper Table 1).
  uint64_t lerps = 0;
  int lerp_channels = 0;
};

// Shear-image order golden renderer; `threads` (at least 1) draw bands of image rows, and the
// image and counters are the same for any count.
Image render_golden(const Scene& scene, GoldenStats* stats = nullptr, int threads = 1);

// Full-image-order ray caster through the same sample slices (threads as render_golden).
Image render_raycast(const Scene& scene, GoldenStats* stats = nullptr, int threads = 1);
// The same, counting its trilinear interpolation's lerps into stats->lerps (the ray loop is
// compiled twice; render_raycast's has no counter). Same image and other counters.
Image render_raycast_counting_lerps(const Scene& scene, GoldenStats* stats = nullptr,
                                    int threads = 1);

// A VP500-like shear-warp variant, for counting interpolation cost (paper Table 1): rays
// through the pixels of a base plane on the voxel grid (z_v = 0), sheared with the view, one
// sample per voxel slice, bilinear within that slice (no interpolation in z); then the base
// plane's image is warped bilinearly onto the viewport. Counts its sample lerps into
// stats->lerps (the warp's are not per sample: warp_lerps). Refuses a z sampling other than 1
// (BadSamplingFactor): its samples lie on the voxel slices. docs/golden.md.
struct ShearWarpStats {
  GoldenStats golden;        // samples, rays (base-plane pixels), lerps, lerp_channels
  uint64_t warp_lerps = 0;   // lerps of the 2-D warp (4 channels x 3 per image pixel)
  int base_width = 0, base_height = 0;
};
Image render_shear_warp(const Scene& scene, ShearWarpStats* stats = nullptr);

namespace golden {

// Runs band(b) for b = 0 .. bands-1 on `bands` OpenMP threads (docs/performance.md,
// "Threads"); the first exception a band throws is rethrown once all have finished. Refuses
// a count below 1 (BadThreads).
void for_each_band(int bands, const std::function<void(int)>& band);

// The rows [first, last] of band b of `bands` over h rows (contiguous, in order).
inline void band_rows(int b, int bands, int h, int& first, int& last) {
  first = static_cast<int>(static_cast<long long>(b) * h / bands);
  last = static_cast<int>(static_cast<long long>(b + 1) * h / bands) - 1;
}

// The view factorisation of one scene (paper Eq. 1–7), computed in double.
struct ViewSetup {
  dmat4 voxel_to_image{1.0};  // T = VP·P·V·M·C, scaled so that its [3][3] entry is 1
  dmat4 image_to_voxel{1.0};  // T⁻¹
  dvec3 ray_dir_voxel{0.0};   // T⁻¹·(0,0,1,0): one unit of D along a ray, voxel coordinates

  // Permutation: permuted axis k (0=x_v, 1=y_v, 2=z_v) is unpermuted voxel axis axis[k];
  // z_v = N-1-z when flip_z.
  std::array<int, 3> axis{0, 1, 2};
  bool flip_z = false;
  std::array<int, 3> dims_p{0, 0, 0};  // volume dimensions along x_v, y_v, z_v
  dmat4 permute{1.0};                  // P: voxel -> permuted voxel

  dmat4 mp{1.0};     // M_p = T·P⁻¹: permuted voxel -> image (Eq. 2)
  dmat4 r{1.0};      // R: permuted voxel -> sample space (Eq. 4)
  dmat4 r_inv{1.0};  // R⁻¹: the DDA increments (Eq. 7)
  dmat4 dw{1.0};     // DW: sample space -> image (Eq. 3)
  double dDxs = 0.0, dDys = 0.0, dDzs = 0.0, depth0 = 0.0;  // Eq. 3 / Eq. 8

  double z_sampling = 1.0;  // dz_s/dz_v
  int slices = 0;           // number of sample slices covering z_v in [0, N_z-1]

  double sample_spacing = 1.0;     // Δ: object-space distance between samples on a ray
  double reference_spacing = 1.0;  // Δ₀
  double opacity_exponent = 1.0;   // Δ/Δ₀

  dmat3 gradient_to_world{1.0};          // ((M·C)⁻¹)ᵀ, 3×3
  dvec3 to_viewer_world{0.0, 0.0, 1.0};  // unit vector towards the viewer, world space
  double depth_near = 0.0;               // D at NDC z = -1
  double depth_far = 1.0;                // D at NDC z = +1 (depth of rays that hit nothing)
};

// Checks that the golden can render the scene; throws vpsim::Error with one of the codes
// NoVolume, InvalidVolume, BadField, EmptyTable, NonFiniteMatrix, SingularTransform,
// PerspectiveUnsupported, EmptyViewport, BadSamplingFactor, ErtNeedsFrontToBack, BadLight,
// BadReferenceSpacing, BadCropBox, BadModulation, BadClassifier.
void check_scene(const Scene& scene);

// check_scene, then the factorisation.
ViewSetup make_view_setup(const Scene& scene);

}  // namespace golden
}  // namespace vpsim
