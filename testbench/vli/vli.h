// vpsim::vli — a host API in the shape of the VolumePro 1000 host library (VLI 3.1,
// ../shared/docs/VLI_NOTES.md): a volume, a rendering context (camera, lookup tables, lights,
// material, blending, crop, cut planes, depth tests), and a render call that takes and returns
// colour and depth buffers. Every call returns a named status; nothing is silently ignored:
// what vpsim does not model yet is accepted as a call and answered with NotSupported.
//
// The API is a front end over the scene (sim/scene.h): a Volume and a Context together are one
// Scene. The YAML scene file is one way of filling them (load_scene, context_from_yaml), and
// to_yaml writes them back (the round trip is the identity, vli_roundtrip_test). A render
// writes the context as scene text and reads it back over the volume (parse_scene_over), so a
// context is checked by exactly the rules of a scene file, then calls the tier's renderer as
// `vpsim render` does. docs/host-api.md describes every call.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sim/scene.h"

namespace vpsim::vli {

// ---- status codes -------------------------------------------------------------------------

enum class Status {
  OK,
  NotSupported,     // a VLI feature vpsim does not model yet (docs/host-api.md lists them)
  BadArgument,      // a value out of range, an unknown name, a missing or conflicting key
  InvalidVolume,    // volume data inconsistent, or a field that does not fit it
  BadFile,          // a volume or table file missing, unreadable, malformed or of a type not read
  TooLarge,         // more host memory than the limit (docs/scene.md, Ranges)
  CantSubsample,    // the image more than 2x coarser than the volume (VLI's refusal)
  TransformError,   // singular, non-finite, non-affine or perspective matrices; empty viewport
  ClassifierError,  // lookup tables and combining units the classifier cannot hold
  ModelError,       // the cycle model found a fault (deadlock, unwritten memory, ...)
  LinkError,        // the command stream or the board link failed (framing, flow control, no board)
  OutOfMemory,      // the host could not allocate a buffer
  Internal,         // an unexpected failure (a bug: please report it)
};
// "OK", "NotSupported", ... (the enumerator's name).
const char* status_name(Status s);

// The status of a vpsim refusal code ("BadSamplingFactor" -> BadArgument, ...; every code the
// sources raise is mapped, vli_status_test checks). An unknown code is Internal.
Status status_of_code(const std::string& code);
// Whether `code` is one of the mapped codes.
bool is_known_code(const std::string& code);

// What a call returns: the status, vpsim's own refusal code (e.g. "CantSubsample",
// "UnknownKey"; empty when OK) and the message naming the problem.
struct Result {
  Status status = Status::OK;
  std::string code;
  std::string message;
  bool ok() const { return status == Status::OK; }
  static Result not_supported(const std::string& what);
};

// ---- volume -------------------------------------------------------------------------------

class Volume;
class Context;
Result context_from_yaml(const std::string& yaml, Volume& volume, Context& context,
                         const std::string& source);
Result load_scene(const std::filesystem::path& file, Volume& volume, Context& context,
                  const std::vector<std::string>& overrides);

// A volume as the host holds it (VLIVolume): voxel codes, the field layout and the Correction
// matrix (voxel -> object). `description` is the scene file's volume section (YAML) when the
// volume came from a file or a phantom, so to_yaml can write a whole scene; a volume made from
// memory has none.
class Volume {
 public:
  Volume() = default;
  // A volume file or DICOM folder (every format of docs/volumes.md); float data quantised to
  // float_bits (8..16).
  static Result load(const std::filesystem::path& file, Volume& out, int float_bits = 16);
  // A procedural phantom (shepp-logan, marschner-lobb, sphere, gaussians), bits 8 or 16.
  static Result phantom(const std::string& kind, std::array<int, 3> dims, int bits, Volume& out);
  // Voxel codes from memory, x fastest (8- or 16-bit words); value_bits 0 = the highest bit
  // set in the data (at least 1), spacing in object units per voxel step.
  static Result from_words(std::array<int, 3> dims, int word_bits, std::vector<uint16_t> words,
                           dvec3 spacing, int value_bits, Volume& out);

  // VLI field layout: 1..4 fields of 4..16 bits inside the voxel word (checked on render).
  Result set_fields(const std::vector<Field>& fields);
  Result set_correction(const dmat4& voxel_to_object);
  // VLIVolume::SetActiveSubVolume(VLIVolumeRange): the box of `size` voxels from `origin`
  // (inclusive lo = origin, hi = origin + size - 1) is the part rendered, acting as the volume
  // (docs/scene.md, "Active sub-volume"); it must lie inside the volume (BadArgument otherwise).
  // clear_active_sub_volume() renders the whole volume again.
  Result set_active_sub_volume(std::array<int, 3> size, std::array<int, 3> origin);
  void clear_active_sub_volume() { active_ = {}; }
  const ActiveSubVolume& active_sub_volume() const { return active_; }

  bool valid() const { return data_ != nullptr; }
  const vpsim::Volume& data() const { return *data_; }
  std::shared_ptr<const vpsim::Volume> shared() const { return data_; }
  const std::vector<Field>& fields() const { return fields_; }
  const dmat4& correction() const { return correction_; }
  const std::string& description() const { return description_; }

 private:
  friend Result context_from_yaml(const std::string& yaml, Volume& volume, Context& context,
                                  const std::string& source);
  friend Result load_scene(const std::filesystem::path& file, Volume& volume, Context& context,
                           const std::vector<std::string>& overrides);
  std::shared_ptr<const vpsim::Volume> data_;
  std::vector<Field> fields_;
  dmat4 correction_{1.0};
  ActiveSubVolume active_;
  std::string description_;
};

// ---- context parts ------------------------------------------------------------------------

// VLILookupTable: 256 or 4096 entries of 8-bit R, G, B and 12-bit alpha.
class LookupTable {
 public:
  LookupTable() = default;
  static Result from_entries(const std::vector<ClassTable::Entry>& entries, LookupTable& out);
  // Piecewise-linear control points [x, r, g, b, a] in [0, 1], sampled as a scene file's
  // `points` are (testbench/scene/transfer_function.h).
  static Result from_points(const std::vector<std::array<double, 5>>& points, int size,
                            LookupTable& out);
  const ClassTable& table() const { return table_; }

 private:
  ClassTable table_;
};

// VLICamera: the four matrices (column-major, OpenGL conventions, parallel projection) and the
// image size. The helpers build them as a scene file's camera section does.
struct Camera {
  dmat4 model{1.0}, view{1.0}, projection{1.0}, viewport{1.0};
  int width = 0, height = 0;
  // Orbit about the volume's centre (docs/scene.md, Conventions); zoom 1 = the bounding sphere
  // fills the smaller image side; depth range [0, 1].
  static Result orbit(const Volume& volume, int width, int height, double azimuth_deg,
                      double elevation_deg, double roll_deg, double zoom, Camera& out);
};

// VLILight: directional, world space, pointing from the scene towards the light.
struct DirectionalLight {
  dvec3 direction{0.0, 0.0, 1.0};
  double intensity = 1.0;
};

// VLICutPlane: a x + b y + c z + d = 0 in voxel space, thickness and falloff in voxels.
struct CutPlane {
  std::array<double, 4> plane{0.0, 0.0, 1.0, 0.0};
  double thickness = 1.0;
  double falloff = 0.0;
  bool keep_inside = true;
};

// VLICrop: three slabs (x, y, z ranges in voxels) and how they combine (docs/scene.md,
// "Crop"): a preset, or Custom with the per-slab inverts, the pair and combine operators and
// the output invert given here (the other presets ignore those four).
struct Crop {
  enum class Preset {
    SubVolume,
    Cross,
    Fence,
    InvertedSubVolume,
    InvertedCross,
    InvertedFence,
    Custom
  };
  Preset preset = Preset::SubVolume;
  dvec3 lo{0.0}, hi{0.0};
  std::array<bool, 3> invert{false, false, false};
  CropOp pair = CropOp::And, combine = CropOp::And;
  bool invert_output = false;
};

// VLIContext::DepthTest (one per depth buffer), in VLI's order and numbering (kDepthTestFail
// = 0 .. kDepthTestPass = 7; the scene's never .. always). How the two results combine is
// vpsim::DepthCombine (VLIContext::DepthCombineFunction: All, And, Or, Xor = 0..3), what a
// buffer records vpsim::DepthWrite (None, FirstHit, Termination; sim/scene.h).
enum class DepthTest { Fail, Less, LessEqual, Equal, GreaterEqual, Greater, NotEqual, Pass };

// ---- context ------------------------------------------------------------------------------

// VLIContext: everything of a render but the volume.
class Context {
 public:
  Context();

  Result set_camera(const Camera& camera);
  // Lookup table `index` (0..3) indexed by field `field`: table 0 is the classifier's first
  // leaf, tables 1..3 more leaves (VLI: 4 at most, one of 4096 entries). Setting table k > 0
  // needs tables 0..k-1 set; clear_tables keeps table 0 only.
  Result set_lookup_table(int index, const LookupTable& table, int field = 0);
  Result clear_tables();
  // Combining unit (0, 1, 2 = final) opcodes for R, G, B, A (docs/scene.md, Combining opcodes).
  Result set_combine(int unit, const std::array<CombineOp, 4>& ops);
  Result set_classify_order(ClassifyOrder order, bool opacity_weighted_colour);
  Result set_gradient_field(int field);  // -1 = the classified field

  Result set_lights(const std::vector<DirectionalLight>& lights);
  Result set_material(const Material& material);
  Result set_shading(bool enabled, bool bidirectional);
  Result set_gradient_modulation(const GradientModulation& modulation);
  Result set_gradient_filter(GradientFilter filter);

  Result set_blend(BlendMode mode, bool opacity_weighted = true, int extremum_channel = 3);
  // VLI SetLastBlendMode: how the back layer (colour1) is combined with each ray's result
  // (docs/scene.md "Last blend"; scene key last_blend). A value outside the six modes is
  // BadArgument.
  Result set_last_blend(LastBlend mode);
  Result set_early_ray_termination(bool enabled, double threshold);
  Result set_opacity_correction(bool enabled, double reference_spacing = 0.0);
  Result set_z_sampling(double samples_per_voxel);
  Result set_filters(const SampleFilters& filters);
  Result set_border(const Border& border);
  Result set_depth_output(DepthOutput output);

  Result set_crop(const Crop& crop);
  Result clear_crop();
  // Up to 4 cut planes (kMaxCutPlanes; TooManyCutPlanes beyond); clear_cut_planes removes all.
  Result add_cut_plane(const CutPlane& plane);
  Result clear_cut_planes();
  // Depth buffers (docs/host-api.md "Depth buffers"; scene keys depth_buffers.d0/d1). VLI
  // SetDepthTest(buffer, test) for both buffers at once or for one (buffer 0 = depth0, the
  // near bound; 1 = depth1, the far bound); a test outside Fail..Pass or a buffer other than
  // 0 or 1 is BadArgument naming the range, and the context is left unchanged.
  Result set_depth_tests(DepthTest test0, DepthTest test1);
  Result set_depth_test(int buffer, DepthTest test);
  // VLI SetDepthCombineFunction: All (the tests ignored), And (the default), Or, Xor.
  Result set_depth_combine(DepthCombine combine);
  // VLI SetDepthUpdateFilter(buffer, ...): what the buffer records (None, the default;
  // FirstHit; Termination). VLI's FilterTest bits per buffer are not modelled: the context's
  // sample filters (set_filters) gate blending and depth writes alike.
  Result set_depth_update_filter(int buffer, DepthWrite write);
  // The code every entry of a buffer holds when render is given no buffer for it (scene key
  // depth_buffers.dK.clear; 0 .. kMaxDepthCode, default kMaxDepthCode = the far plane).
  Result set_depth_clear(int buffer, uint32_t code);

  void set_name(const std::string& name) { scene_.name = name; }
  // The scene this context stands for (volume, fields and correction unset).
  const Scene& scene() const { return scene_; }

 private:
  friend Result context_from_yaml(const std::string& yaml, Volume& volume, Context& context,
                                  const std::string& source);
  friend Result load_scene(const std::filesystem::path& file, Volume& volume, Context& context,
                           const std::vector<std::string>& overrides);
  Scene scene_;
};

// ---- scenes and YAML ------------------------------------------------------------------------

// The scene of a volume and a context (not yet checked: render and check_scene check it).
Scene combine(const Volume& volume, const Context& context);
// The volume and context of a scene file, with -p style overrides "key.path=value" (declared
// above).
// Scene text (without a volume section) read over `volume`: the fields and correction the text
// gives are set on `volume`, the rest fills `context`.
// (declared above; source names the text in messages, e.g. "<context>").
// The context (and the volume's fields and correction) as scene text; with_volume adds the
// volume's section (NotSupported for a volume made from memory, which has no file). The depth
// buffers' settings are written as depth_buffers; entries the context holds in memory (a scene
// file's layer files, read by load_scene) have no text: NotSupported.
Result to_yaml(const Volume& volume, const Context& context, std::string& yaml,
               bool with_volume = false);
// Checks volume + context by the scene file's rules (what render does before rendering).
Result check_scene(const Volume& volume, const Context& context, Scene* checked = nullptr);
struct RenderBuffers;
// The same with render's input buffers in place (sizes, values, and what they need of the
// context: colour layers need blend mode front_to_back).
Result check_scene(const Volume& volume, const Context& context, const RenderBuffers& buffers,
                   Scene* checked);

// ---- render -----------------------------------------------------------------------------

enum class Tier { Golden, Raycast, Functional, Cycle };
Result parse_tier(const std::string& name, Tier& out);  // golden | raycast | functional | cycle
const char* tier_name(Tier t);

// Input buffers of the render call: volume.Render(context, colour0, depth0, colour1, depth1)
// (docs/host-api.md "Input and output buffers"). Pixel i is (i % width, i / width), row
// y = 0 at the bottom, as RenderOutput; an empty buffer is absent.
//   colour0_in: the front layer, 4 floats per pixel (premultiplied R, G, B, A in [0, 1]); the
//               rays start from it (scene key colour_in).
//   depth0_in:  the near bound, 1 float per pixel, depth in [0, 1] (the viewport depth range):
//               depth buffer D0's entries (depth_buffers.d0), code round(D·(2^24 − 1)).
//   colour1_in: the back layer, 4 floats per pixel, combined by the last blend (colour_back).
//   depth1_in:  the far bound: depth buffer D1's entries (depth_buffers.d1).
// A buffer not of the image's size is ImageSizeMismatch, a NaN or out-of-range value
// ValueOutOfRange, each naming the buffer (status BadArgument). A depth buffer given here
// replaces the context's entries for that buffer (its clear code, or a scene file's file).
struct RenderBuffers {
  std::vector<float> colour0_in, depth0_in, colour1_in, depth1_in;
};

// The render's output: RGBA per pixel (4 floats, row y = 0 at the bottom, as sim/image.h) and
// one depth per pixel in the viewport depth range; the bit-true tiers' digest (hex; empty for
// golden and raycast); counters by name (docs/host-api.md lists them).
// depth_written[k]: depth buffer D_k after the frame when the context gives it a write filter
// (set_depth_update_filter; empty otherwise), 1 float per pixel in [0, 1]: code / (2^24 − 1)
// for the bit-true tiers, which also return the 24-bit codes in depth_written_codes[k] (the
// codes the digest covers); a float read back as depth0_in/depth1_in gives the same code.
struct RenderOutput {
  int width = 0, height = 0;
  std::vector<float> rgba;
  std::vector<float> depth;
  std::vector<float> depth_written[2];
  std::vector<uint32_t> depth_written_codes[2];
  std::string digest;
  std::map<std::string, double> stats;
};

struct RenderOptions {
  Tier tier = Tier::Functional;
  std::vector<std::string> datapath;      // functional/cycle: name=value (docs/datapath.md)
  std::string hw_config;                  // cycle: hardware YAML ("" = defaults)
  std::vector<std::string> hw_overrides;  // cycle: key=value
};

Result render(const Volume& volume, const Context& context, const RenderOptions& options,
              RenderOutput& out, const RenderBuffers& buffers = {});

// ---- scene comparison ---------------------------------------------------------------------

// The fields in which two scenes differ ("camera.model", "classification.table[12]", ...),
// compared value by value (doubles exactly); empty when equal. The volume is compared by its
// dims, word size and words. Used by the round-trip tests; shares no code with the YAML
// writer or reader.
std::vector<std::string> scene_differences(const Scene& a, const Scene& b);

}  // namespace vpsim::vli
