// vpsim::Scene — one render job: volume, field layout, view, classification, lighting,
// blending. Every tier (golden, raycast, functional, cycle) renders from this description.
// It is plain data; the YAML reader (testbench/scene) fills it and docs/scene.md documents it.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/math.h"
#include "sim/volume.h"

namespace vpsim {

// A voxel field: `bits` bits at bit `position` of the voxel word (VLI: 4..16 bits).
enum class FieldFormat { UnsignedFraction, UnsignedInteger };
struct Field {
  int position = 0;
  int bits = 8;
  FieldFormat format = FieldFormat::UnsignedFraction;
};

// Lookup table of 256 or 4096 entries: 8-bit R, G, B and 12-bit alpha (VLI format).
struct ClassTable {
  struct Entry {
    uint8_t r = 0, g = 0, b = 0;
    uint16_t a = 0;  // 0..4095
  };
  std::vector<Entry> entries;
  int size() const { return static_cast<int>(entries.size()); }
};

enum class ClassifyOrder { InterpolateFirst, ClassifyFirst };

// Combining-unit opcodes (VLI: 64, one per colour channel, every result clamped to [0, 1]).
// A and B are the unit's two inputs, values in [0, 1].
//  * 16 logic ops: the two-input Boolean functions applied bit by bit to the channel codes
//    (8-bit R, G, B; 12-bit A: code = round(v·(2^n - 1)), half up): Zero, And, AAndNotB, A,
//    NotAAndB, B, Xor, Or, Nor, Xnor, NotB, AOrNotB, NotA, NotAOrB, Nand, One (A, B, Zero,
//    One pass or set values exactly).
//  * 8 clamped add/subtract forms: A+B, A+1-B, 1-A+B, 2-A-B, 1-A-B, B-A, A-B, A+B-1.
//  * 8 min/max forms: min or max of (A or 1-A) against (B or 1-B).
//  * 32 multiply forms (final unit only): k·X·Y and 1 - k·X·Y for X = A or 1-A, Y = B or 1-B,
//    k = 1, 2, 4, 8.
enum class CombineOp : uint8_t {
  Zero,
  And,
  AAndNotB,
  A,
  NotAAndB,
  B,
  Xor,
  Or,
  Nor,
  Xnor,
  NotB,
  AOrNotB,
  NotA,
  NotAOrB,
  Nand,
  One,
  APlusB,
  APlus1MinusB,
  OneMinusAPlusB,
  TwoMinusAMinusB,
  OneMinusAMinusB,
  BMinusA,
  AMinusB,
  APlusBMinus1,
  MinAB,
  Min1AB,
  MinA1B,
  Min1A1B,
  MaxAB,
  Max1AB,
  MaxA1B,
  Max1A1B,
  Mul1AB,  // first of 32: index = Mul1AB + 8·log2(k) + 4·(1 - x form) + 2·(1-A) + (1-B)
  MulLast = Mul1AB + 31,
};
inline bool is_multiply(CombineOp op) {
  return op >= CombineOp::Mul1AB;
}

// One more leaf of the classifier tree: a lookup table indexed by its own field.
struct ClassLeaf {
  int field = 0;
  ClassTable table;
};

struct Classification {
  ClassifyOrder order = ClassifyOrder::InterpolateFirst;
  int field = 0;                  // index into Scene::fields
  bool opacity_weighted = false;  // classify-first: interpolate alpha*colour, then divide
  ClassTable table;
  // Multi-field classification (VLI): leaves 1..3 in `more` (up to 4 tables; only one may
  // have 4096 entries). The tree: 2 leaves: final(L0, L1); 3: final(unit0(L0, L1), L2);
  // 4: final(unit0(L0, L1), unit1(L2, L3)). ops[u][c]: the opcode of unit u (0, 1, 2 = final)
  // for channel c (R, G, B, A); multiplies only in the final unit.
  std::vector<ClassLeaf> more;
  std::array<std::array<CombineOp, 4>, 3> ops{
      {{CombineOp::A, CombineOp::A, CombineOp::A, CombineOp::A},
       {CombineOp::A, CombineOp::A, CombineOp::A, CombineOp::A},
       {CombineOp::A, CombineOp::A, CombineOp::A, CombineOp::A}}};
  int gradient_field = -1;  // field whose central differences shade the sample; -1 = `field`
  int leaves() const { return 1 + static_cast<int>(more.size()); }
  int shading_field() const { return gradient_field >= 0 ? gradient_field : field; }
};

// Directional light in world space; `direction` points from the scene towards the light.
struct Light {
  dvec3 direction{0.0, 0.0, 1.0};
  double intensity = 1.0;
};

struct Material {
  double emissive = 0.2;
  double diffuse = 0.7;
  double specular = 0.3;
  double exponent = 20.0;
  dvec3 specular_color{1.0, 1.0, 1.0};
};

struct Shading {
  bool enabled = false;
  bool bidirectional = true;  // |N.L| (both faces lit) instead of max(0, N.L)
  std::vector<Light> lights;
  Material material;
};

// None: the accumulator is never changed (the image is the clear colour; only depth is
// produced). Replace: each sample that passes the filters (and is inside every crop and cut
// plane) replaces the accumulator, so the last such sample along the ray wins
// (docs/golden.md, "Compositing"). Appended after the others: the enum value is the
// BLEND_MODE register code (docs/command-stream.md).
enum class BlendMode { FrontToBack, BackToFront, Mip, MinIp, SumAndCount, None, Replace };
enum class DepthOutput { FirstNonZero, Termination };

// Gradient filter at voxels, per axis, neighbours clamped to the volume:
//   CentralDifference  (v(u + 1) - v(u - 1)) / 2
//   ForwardDifference  v(u + 1) - v(u)          (intermediate difference, half a voxel ahead)
enum class GradientFilter { CentralDifference, ForwardDifference };

struct Blend {
  BlendMode mode = BlendMode::FrontToBack;
  // Compositing modes: colour is weighted by the sample's alpha in the blend equation
  // (C += (1-A) a c). When false the sample colour is taken as already weighted (C += (1-A) c).
  bool opacity_weighted = true;
  int extremum_channel = 3;  // MIP / MinIP: 0=R 1=G 2=B 3=A (MIP = max alpha)
};

struct EarlyRayTermination {
  bool enabled = false;
  double threshold = 1.0;  // accumulated alpha at which a ray stops (0..1)
};

struct OpacityCorrection {
  bool enabled = true;
  // Sample spacing (object units) for which the table's alphas are meant; 0 = smallest voxel
  // spacing of the volume. alpha' = 1 - (1 - alpha)^(spacing / reference).
  double reference_spacing = 0.0;
};

// Gradient-magnitude modulation (VLI): factors in [0, 1] from a short table indexed by the
// gradient magnitude m = |∇v| in world space (field-value units per world unit, the length
// of the gradient the shading uses), table position m / full_scale · (n - 1), the table a
// piecewise-linear function of its entries, clamped beyond its ends. Each enabled term is
// multiplied by the factor: the sample's opacity (before opacity correction), and the
// emissive, diffuse and specular coefficients of the shading.
struct GradientModulation {
  bool opacity = false;
  bool emissive = false;
  bool diffuse = false;
  bool specular = false;
  double full_scale = 1.0;              // magnitude at the last entry (> 0)
  std::vector<double> table{0.0, 1.0};  // at least 2 entries in [0, 1]; a linear ramp
  bool any() const { return opacity || emissive || diffuse || specular; }
};

// Sample filters (VLI): a sample is composited (and may set depth) only when every enabled
// range holds, inclusive: the gradient magnitude (units of GradientModulation), the sample's
// alpha after classification, modulation and opacity correction, and the ray's accumulated
// alpha before the sample.
struct FilterRange {
  bool enabled = false;
  double lo = 0.0;
  double hi = 1.0;
  bool pass(double v) const { return !enabled || (v >= lo && v <= hi); }
};
// The face filter (VLI: front or back facing) passes a sample whose shading gradient ∇v faces
// the viewer (Front: ∇v·V < 0 with V the world direction towards the viewer, so the value grows
// away from the viewer: a denser region's surface seen from outside) or faces away (Back:
// ∇v·V > 0); a zero dot product (zero gradient, or one across the ray) passes neither
// (docs/datapath.md, "Face filter").
enum class FaceFilter { Off, Front, Back };
struct SampleFilters {
  FilterRange gradient_magnitude;
  FilterRange sample_alpha;
  FilterRange accumulated_alpha;
  FaceFilter face = FaceFilter::Off;
  bool any() const {
    return gradient_magnitude.enabled || sample_alpha.enabled || accumulated_alpha.enabled ||
           face != FaceFilter::Off;
  }
};

// Crop (VLI): three slabs in voxel coordinates (unpermuted), slab a the positions with
// lo[a] <= u_a <= hi[a] (inclusive), each optionally inverted, combined by two-level logic
// (docs/scene.md, "Crop"):
//   P_xy = X pair Y, P_yz = Y pair Z, P_zx = Z pair X;  F = P_xy combine P_yz combine P_zx;
//   inside = F xor invert_output,
// where X, Y, Z are the slab tests after their inverts and pair, combine are AND or OR.
// Presets: sub-volume (AND, AND: X∧Y∧Z), 3-D cross (AND, OR: at least two slabs), 3-D fence
// (OR, OR: at least one slab) and their inversions (invert_output). Samples outside are
// skipped.
enum class CropOp { And, Or };
struct CropBox {
  bool enabled = false;
  dvec3 lo{0.0, 0.0, 0.0};
  dvec3 hi{0.0, 0.0, 0.0};
  bool invert[3] = {false, false, false};  // per-slab invert
  CropOp pair = CropOp::And;
  CropOp combine = CropOp::And;
  bool invert_output = false;
};

// Cut planes (VLI): plane a·x + b·y + c·z + d = 0 in unpermuted voxel coordinates, (a, b, c)
// not zero (normalised on load, d scaled with it). Signed distance s = n·u + d of a sample
// at u. The slab is 0 <= s <= thickness; with falloff f > 0 the sample's opacity is multiplied
// by a weight that ramps linearly from 1 at the slab's faces to 0 at distance f outside them
// (keep_inside), or the complement 1 - that weight (keep outside). Several planes multiply.
constexpr int kMaxCutPlanes = 4;  // VLI_NOTES: "a small fixed number (4 is mentioned)"
struct CutPlane {
  dvec4 plane{0.0, 0.0, 1.0, 0.0};  // a, b, c, d as given
  double thickness = 1.0;           // voxels, >= 0
  double falloff = 0.0;             // voxels, >= 0 (0 = a hard edge)
  bool keep_inside = true;
  double norm() const {
    return std::sqrt(plane.x * plane.x + plane.y * plane.y + plane.z * plane.z);
  }
  dvec3 normal() const { return dvec3(plane.x, plane.y, plane.z) / norm(); }  // unit
  double d() const { return plane.w / norm(); }  // voxels, for the unit normal
};

// Border handling (VLI: border value or edge): samples within one voxel outside the volume
// along the permuted in-plane axes x_v, y_v are processed, reading the voxels beyond the
// volume as `value` (a voxel word; zero gradient) or as the nearest edge voxel (`Edge`), so a
// sample's contribution is continuous across a face (docs/golden.md, "Border").
enum class BorderMode { Value, Edge };
struct Border {
  BorderMode mode = BorderMode::Value;
  uint32_t value = 0;  // voxel word, 0 .. 2^word_bits - 1
};

// Active sub-volume (VLI: VLIVolume::SetActiveSubVolume, "that portion of the volume to be
// used for rendering"): the box of voxels lo..hi (unpermuted, inclusive) acts as the volume.
// Rays, the voxel fetch, the border and the gradients see only the box (a neighbour outside it
// is read as the border, exactly as beyond the volume's faces), and every other voxel-space
// key (crop, cut planes) counts from the box's corner lo. The box stays where it is in the
// world: its voxel u is the volume's voxel lo + u (Scene::active_correction). The volume's
// data are not copied (docs/scene.md, "Active sub-volume").
struct ActiveSubVolume {
  bool enabled = false;
  std::array<int, 3> lo{0, 0, 0};
  std::array<int, 3> hi{0, 0, 0};
};

// Depth buffers and colour layers (VLI Render(context, colour0, depth0, colour1, depth1);
// paper §4 and Fig. 10; docs/scene.md, "Depth buffers"). Each depth buffer holds one 24-bit
// code per pixel (0 .. kMaxDepthCode = the viewport's near .. far depth, row y_i = 0 first).
// A sample whose depth code is d (its depth D rounded half up to round(D·(2^24 − 1)))
// passes buffer k's test when `d TEST buffer_k[pixel]`; the two results are combined into the
// sample's depth pass (All: every sample passes, the tests ignored; And, Or, Xor), and a
// sample that fails it is neither blended nor recorded. Front to back, a ray whose later
// samples must all fail too (And, a failed <, ≤ or = with d beyond the entry) is done. A
// buffer may also be written: it then receives, per pixel, the depth of the sample its write
// filter selects (DepthWrite: FirstHit, the first blended sample with alpha > 0 — a depth mask
// of the visible surface; Termination, the first sample after which the accumulated alpha
// reaches the early-ray-termination threshold — picking), or keeps its entry where no sample
// was selected. The rays start from `colour_in` (the front layer, premultiplied RGBA; empty =
// transparent black) and `colour_back` (the back layer) is combined with each ray's result at
// the end of the frame by the last blend (VLI SetLastBlendMode; `last_blend`, below). Colour
// layers and Termination writes need front-to-back blending.
constexpr uint32_t kMaxDepthCode = 0xFFFFFF;  // VLI: kVLIMaxDepthValue
enum class DepthTest { Never, Less, LessEqual, Equal, GreaterEqual, Greater, NotEqual, Always };
enum class DepthCombine { All, And, Or, Xor };
enum class DepthWrite { None, FirstHit, Termination };
struct DepthBuffer {
  DepthTest test = DepthTest::Always;
  std::vector<uint32_t> codes;     // width * height codes; empty = every pixel holds `clear`
  uint32_t clear = kMaxDepthCode;  // the code of every pixel when `codes` is empty
  DepthWrite write = DepthWrite::None;
  uint32_t at(std::size_t pixel) const { return codes.empty() ? clear : codes[pixel]; }
};
// The last blend (VLI SetLastBlendMode: only the first six blend modes): how the back layer's
// entry B = (C_b, A_b) is combined with a ray's result (C, A) — the result is the accumulator,
// B the sample the blend mode is given (docs/scene.md, "Last blend"):
//   FrontToBack (kVLIBlendFTBPreWeighted)            C += (1 − A)·C_b,      A += (1 − A)·A_b
//   FrontToBackUnweighted (kVLIBlendFTBNotWeighted)  C += (1 − A)·A_b·C_b,  A += (1 − A)·A_b
//   BackToFront (kVLIBlendBTFPreWeighted)            C = C_b + (1 − A_b)·C, A = A_b + (1 − A_b)·A
//   BackToFrontUnweighted (kVLIBlendBTFNotWeighted)  C = A_b·C_b + (1 − A_b)·C, A as BackToFront
//   Replace (kVLIBlendReplace)                       C = C_b, A = A_b
//   None (kVLIBlendNone)                             the result is kept
// "Weighted" as VLI means it: the layer's colour is already weighted by its alpha
// (premultiplied); unweighted colour is weighted by A_b in the blend. Without colour_back the
// mode has nothing to combine and changes nothing. Enumerator order = LAST_BLEND_MODE code.
enum class LastBlend {
  FrontToBack,
  FrontToBackUnweighted,
  BackToFront,
  BackToFrontUnweighted,
  Replace,
  None
};
struct DepthBuffers {
  DepthBuffer buffer[2];  // D0 (normally the near bound), D1 (normally the far bound)
  DepthCombine combine = DepthCombine::And;
  std::vector<double> colour_in;    // 4 per pixel, premultiplied, [0, 1]; empty = none
  std::vector<double> colour_back;  // 4 per pixel, [0, 1] (premultiplied unless last_blend is
                                    // an unweighted mode); empty = none
  LastBlend last_blend = LastBlend::FrontToBack;
};

// Embedded polygons (paper §4; docs/geometry.md): meshes rasterised on the host with OpenGL
// into colour and depth layers, or layers made elsewhere (EXR files), rendered with the volume
// by the multi-pass sequence of Fig. 10. Plain data: paths as the scene file resolved them.
struct GeometryMesh {
  std::string file;             // OBJ or PLY
  dmat4 model{1.0};             // mesh coordinates -> the volume's object space
  dvec3 colour{1.0, 1.0, 1.0};  // [0, 1] each
  double opacity = 1.0;         // [0, 1]; 1 = opaque (one layer), below 1 = depth-peeled
};
struct Geometry {
  std::vector<GeometryMesh> meshes;
  std::vector<std::string> layer_files;  // colour + depth EXR per layer, front to back
  int max_layers = 8;                    // translucent layers peeled at most (1..64)
  bool any() const { return !meshes.empty() || !layer_files.empty(); }
};

// Camera transforms (OpenGL conventions, parallel projection). Image space: pixel centres at
// integer (x_i, y_i), x_i in [0, width), y_i in [0, height), depth D in the viewport range.
struct Camera {
  dmat4 model{1.0};
  dmat4 view{1.0};
  dmat4 projection{1.0};
  dmat4 viewport{1.0};
  int width = 0;
  int height = 0;
  // The product VP * P * V * M (object -> image).
  dmat4 object_to_image() const { return viewport * projection * view * model; }
};

struct Scene {
  std::string name;
  std::string source;  // scene file, or "<embedded>"
  std::string hash;    // 64-bit FNV-1a of the scene text after overrides, hex
  std::shared_ptr<const Volume> volume;
  dmat4 correction{1.0};  // voxel -> object
  std::vector<Field> fields{Field{}};
  Camera camera;
  Classification classification;
  Shading shading;
  Blend blend;
  EarlyRayTermination ert;
  OpacityCorrection opacity_correction;
  double z_sampling = 1.0;  // samples per voxel step along the permuted z axis (0.5..8)
  CropBox crop;
  std::vector<CutPlane> cut_planes;  // at most kMaxCutPlanes
  GradientModulation gradient_modulation;
  SampleFilters filters;
  DepthOutput depth_output = DepthOutput::FirstNonZero;
  DepthBuffers depth;  // input depth tests and colour layers (none by default)
  Geometry geometry;   // embedded polygons (vpsim render's multi-pass driver; none by default)
  GradientFilter gradient_filter = GradientFilter::CentralDifference;
  Border border;
  ActiveSubVolume active;

  // The box's first voxel (in the volume) and its size; the whole volume when not enabled.
  std::array<int, 3> active_lo() const {
    return active.enabled ? active.lo : std::array<int, 3>{0, 0, 0};
  }
  std::array<int, 3> active_dims() const {
    if (!active.enabled) return volume ? volume->dims : std::array<int, 3>{0, 0, 0};
    return {active.hi[0] - active.lo[0] + 1, active.hi[1] - active.lo[1] + 1,
            active.hi[2] - active.lo[2] + 1};
  }
  // Box voxel -> object: C * translate(lo) (C when not enabled).
  dmat4 active_correction() const {
    if (!active.enabled) return correction;
    dmat4 t(1.0);
    t[3] = dvec4(active.lo[0], active.lo[1], active.lo[2], 1.0);
    return correction * t;
  }
  // VP * P * V * M * C (voxel -> image), Eq. 1's left-hand side; with an active sub-volume the
  // voxel is the box's (C * translate(lo)).
  dmat4 voxel_to_image() const { return camera.object_to_image() * active_correction(); }
};

}  // namespace vpsim
