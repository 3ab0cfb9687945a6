// DatapathSetup — what the host ("controlling software") programs into the datapath for one
// view, before a frame: the field extractors, the lookup tables and combining-unit opcodes of
// the classifier, the opacity-correction table, the gradient-correction matrix, the
// reflectance maps and material registers, the gradient-magnitude unit and its table, the
// sample-filter bounds, the compositor's registers (blend mode, termination threshold, depth),
// and the fixed-point DDA registers of the SampleStepper (Fig. 6), each rounded once from the
// double-precision view setup (ViewSetup).
//
// Both bit-true tiers start from these register and table values, as a real chip and its
// functional model would be given the same host programming: the functional renderer
// (testbench/functional) reads them directly, the chip (sequencer::Chip) receives the tables
// through its table SRAMs and the registers through its units. docs/datapath.md lists every
// register's width; docs/cycle-model.md says what the two tiers share and what they do not.
#pragma once

#include <cstdint>
#include <vector>

#include "pipelines/classifier.h"
#include "pipelines/combiner.h"
#include "pipelines/compositor.h"
#include "pipelines/cut_plane.h"
#include "pipelines/datapath.h"
#include "pipelines/depth_test.h"
#include "pipelines/face_filter.h"
#include "pipelines/field.h"
#include "pipelines/gradient_correction.h"
#include "pipelines/gradient_magnitude.h"
#include "pipelines/opacity_correction.h"
#include "pipelines/reflectance_map.h"
#include "sequencer/depth_inputs.h"
#include "sequencer/host/view_setup.h"
#include "sim/scene.h"

namespace vpsim::sequencer {

// Sample-filter registers: bounds as codes of the signal they compare (inclusive).
struct FilterRegisters {
  bool any = false, gm = false, alpha = false, acc = false;
  FaceFilter face = FaceFilter::Off;  // pipelines/face_filter.h, against the DDA's z_s step
  std::int64_t gm_lo = 0, gm_hi = 0;        // relative gradient magnitude u (16 fraction bits)
  std::int64_t alpha_lo = 0, alpha_hi = 0;  // sample alpha, U1.color_frac
  std::int64_t acc_lo = 0, acc_hi = 0;      // accumulated alpha, U1.color_frac
};

struct DatapathSetup {
  pipelines::DatapathConfig cfg;
  ViewSetup view;
  int nx = 0, ny = 0, nz = 0;             // permuted volume dimensions
  int pf = 20, wb = 12, up = 4, cf = 16;  // position, weight, extra and colour fraction bits
  // Voxel fields: the classified field (leaf 0), the other leaves' fields, the gradient field.
  pipelines::FieldExtractor field;
  std::vector<pipelines::FieldExtractor> leaf_fields;
  pipelines::FieldExtractor grad_field;
  bool same_field = true;  // the gradient field is the classified field
  bool forward_gradient = false;
  // Classification.
  bool classify_first = false, cf_weighted = false;
  pipelines::Classifier classifier;
  std::vector<pipelines::Classifier> leaf_classifier;
  Classification cls;
  int leaves = 1;
  bool multi = false;  // interpolate-first with several fields: channels {v0..v3, g}
  // Opacity correction, gradient correction, illumination.
  bool correct = false, shade = false;
  pipelines::OpacityCorrector opacity;
  pipelines::GradientCorrector gcorr;
  dmat3 g_double{1.0};
  pipelines::PhongTerms phong;
  pipelines::ReflectanceMap rmap;
  pipelines::MaterialRegisters material;
  std::int64_t spec_color[3] = {0, 0, 0};
  // Gradient magnitude (modulation and the magnitude filter).
  GradientModulation gm;
  bool need_magnitude = false;
  pipelines::GradientMagnitudeUnit gmu;
  FilterRegisters filters;
  // Compositing and output.
  pipelines::CompositorConfig comp;
  // Depth unit (pipelines/depth_test.h): the D0, D1 tests, the combine, the write filters.
  pipelines::DepthTestConfig depth;
  bool depth_layers = false;  // the scene has colour_in or colour_back (last blend)
  bool depth_in = false, depth_back = false;  // which of the two
  LastBlend last_blend = LastBlend::FrontToBack;  // how colour_back is combined (LAST_BLEND_MODE)
  double depth_far = 1.0;     // viewport depth of the far plane
  std::int64_t far_code = 0;  // its depth code: the depth of rays that record none
  // Fixed-point DDA registers (Fig. 6): origin and increments, pf fraction bits; depth DDA
  // with depth_frac fraction bits.
  std::int64_t ox = 0, oy = 0, oz = 0, dxx = 0, dxy = 0, dxz = 0, dyx = 0, dyy = 0, dyz = 0,
               dzz = 0;
  std::int64_t d0 = 0, dDx = 0, dDy = 0, dDz = 0;
  // The depth DDA at sample (x_s, y_s) of slice z_s (Eq. 8): affine in each index.
  std::int64_t depth_at(int xs, int ys, int zs) const {
    return d0 + std::int64_t(zs) * dDz + std::int64_t(ys) * dDy + std::int64_t(xs) * dDx;
  }
  std::int64_t zmax = 0;  // (N_z - 1) << pf
  // Border (Scene::border, docs/datapath.md "Border"): a sample is inside along x_v (y_v) when
  // -2^pf < x_v < N·2^pf, i.e. x_v in [xlo, xhi]; a cell index -1 or N reads the border
  // record (Value) or the record of the nearest edge voxel (Edge). The border record is what
  // the record unit makes of voxel word border.value: its value (or leaf values, or
  // classify-first RGBA) and three zero gradient differences, in the records' layout (colour
  // channels first: 1 or 4; then the gradients).
  bool border_edge = false;
  std::uint32_t border_word = 0;
  std::int64_t xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  std::int32_t border_record[7] = {0, 0, 0, 0, 0, 0, 0};
  // Crop (docs/datapath.md, "Crop and cut planes"): the three slabs' bounds (unpermuted axes,
  // pf bits) and the crop function as an 8-entry truth table (bit x + 2y + 4z of the slab
  // tests): the per-slab inverts, the AND/OR logic and the output invert folded in.
  bool crop = false;
  std::int64_t crop_lo[3] = {0, 0, 0}, crop_hi[3] = {0, 0, 0};  // unpermuted axes, pf bits
  std::uint8_t crop_function = 0x80;                            // U8 truth table
  // Cut planes (pipelines/cut_plane.h): how many are on, and their registers.
  int cut_planes = 0;
  pipelines::CutPlaneRegisters cut[kMaxCutPlanes];

  // The face filter's ray direction (pipelines/face_filter.h) in the frame of the differences
  // D, which run along the unpermuted axes' directions in permuted order: the DDA's increments
  // per z_s, negated on a flipped axis (z_v runs against its voxel axis there; only z flips).
  bool face_passes(const std::int32_t* d) const {
    return pipelines::face_passes(filters.face, d, dxz, dyz, view.flip[2] ? -dzz : dzz);
  }

  // Unpermuted position codes of permuted position (x_v, y_v, z_v).
  void unpermute(std::int64_t xv, std::int64_t yv, std::int64_t zv, std::int64_t* u) const {
    u[view.axis[0]] = xv;
    u[view.axis[1]] = yv;
    u[view.axis[2]] = view.flip[2] ? zmax - zv : zv;
  }
  // Whether permuted position (x_v, y_v, z_v) (pf-bit codes) is inside the crop.
  bool inside_crop(std::int64_t xv, std::int64_t yv, std::int64_t zv) const {
    std::int64_t u[3];
    unpermute(xv, yv, zv, u);
    int bits = 0;
    for (int a = 0; a < 3; ++a)
      if (u[a] >= crop_lo[a] && u[a] <= crop_hi[a]) bits |= 1 << a;
    return (crop_function >> bits) & 1;
  }
  // The cut planes' product weight (cf fraction bits) at (x_v, y_v, z_v).
  std::int64_t cut_weight(std::int64_t xv, std::int64_t yv, std::int64_t zv) const {
    std::int64_t u[3];
    unpermute(xv, yv, zv, u);
    return pipelines::cut_weight(cut, cut_planes, u, pf, cf);
  }
};

// The host's programming for `scene` with datapath widths `cfg` (validated). The scene must
// have passed the scene checks (fields, tables, matrices); the view setup's refusals
// (CantSubsample, SingularTransform, ...) propagate.
DatapathSetup make_datapath_setup(const Scene& scene, const pipelines::DatapathConfig& cfg);

// The depth unit's input buffers of `scene` as the host sends them (DepthInputs): the depth
// buffers the tests read (DepthTestConfig::reads), the colour layers as U1.F codes
// (pipelines::layer_code).
DepthInputs depth_inputs(const Scene& scene, const DatapathSetup& setup);

}  // namespace vpsim::sequencer
