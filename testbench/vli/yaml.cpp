// The context as scene text and back: to_yaml writes every field of the scene a volume and a
// context stand for; reading goes through the scene file reader (parse_scene_over), so a
// context is checked by the rules of docs/scene.md.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "sim/error.h"
#include "testbench/scene/scene_file.h"
#include "testbench/vli/vli.h"
#include "testbench/vli/vli_internal.h"

namespace vpsim::vli {
namespace {

// Doubles in their shortest form that reads back as the same double.
std::string num(double v) {
  return fmt::format("{}", v);
}

std::string vec3(const dvec3& v) {
  return fmt::format("[{}, {}, {}]", num(v.x), num(v.y), num(v.z));
}

// 4 rows of 4 (the scene file's matrix form; GLM is column-major: m[column][row]).
std::string matrix(const dmat4& m) {
  std::string out = "[";
  for (int r = 0; r < 4; ++r)
    out += fmt::format("{}[{}, {}, {}, {}]", r ? ", " : "", num(m[0][r]), num(m[1][r]),
                       num(m[2][r]), num(m[3][r]));
  return out + "]";
}

const char* flag(bool b) {
  return b ? "true" : "false";
}

// A table as control points at its own sample positions x = i / (n - 1), each entry's codes
// as fractions (code / 255, alpha / 4095): the reader's sampling gives back every entry
// (round(255 · (r / 255)) = r), so any table round-trips without a table file.
std::string table(const ClassTable& t) {
  std::string out = fmt::format("{{size: {}, points: [", t.size());
  const int n = t.size();
  for (int i = 0; i < n; ++i) {
    const auto& e = t.entries[i];
    out += fmt::format("{}[{}, {}, {}, {}, {}]", i ? ", " : "", num(double(i) / (n - 1)),
                       num(e.r / 255.0), num(e.g / 255.0), num(e.b / 255.0), num(e.a / 4095.0));
  }
  return out + "]}";
}

std::string ops(const std::array<CombineOp, 4>& o) {
  return fmt::format("[{}, {}, {}, {}]", combine_op_name(o[0]), combine_op_name(o[1]),
                     combine_op_name(o[2]), combine_op_name(o[3]));
}

std::string scene_text(const Volume& volume, const Context& context, bool with_volume) {
  const Scene& s = context.scene();
  std::string y;
  y += fmt::format("name: {}\n", quoted(s.name));
  if (with_volume) y += fmt::format("volume: {}\n", volume.description());
  y += "fields:\n";
  for (const Field& f : volume.fields())
    y += fmt::format(
        "  - {{position: {}, bits: {}, format: {}}}\n", f.position, f.bits,
        f.format == FieldFormat::UnsignedInteger ? "unsigned_integer" : "unsigned_fraction");
  y += fmt::format("correction: {}\n", matrix(volume.correction()));
  if (const ActiveSubVolume& a = volume.active_sub_volume(); a.enabled)
    y += fmt::format("active_subvolume: {{lo: [{}, {}, {}], hi: [{}, {}, {}]}}\n", a.lo[0], a.lo[1],
                     a.lo[2], a.hi[0], a.hi[1], a.hi[2]);
  const Camera c{s.camera.model,    s.camera.view,  s.camera.projection,
                 s.camera.viewport, s.camera.width, s.camera.height};
  y += fmt::format(
      "camera:\n  image: [{}, {}]\n  model: {}\n  view: {}\n  projection: {}\n  viewport: {}\n",
      c.width, c.height, matrix(c.model), matrix(c.view), matrix(c.projection), matrix(c.viewport));
  const Classification& k = s.classification;
  y += fmt::format(
      "classification:\n  order: {}\n  field: {}\n  opacity_weighted: {}\n  gradient_field: "
      "{}\n  table: {}\n",
      k.order == ClassifyOrder::ClassifyFirst ? "classify_first" : "interpolate_first", k.field,
      flag(k.opacity_weighted), k.gradient_field, table(k.table));
  if (!k.more.empty()) {
    y += "  tables:\n";
    for (const ClassLeaf& l : k.more)
      y += fmt::format("    - {{field: {}, table: {}}}\n", l.field, table(l.table));
  }
  y += fmt::format("  combine: {{unit0: {}, unit1: {}, final: {}}}\n", ops(k.ops[0]), ops(k.ops[1]),
                   ops(k.ops[2]));
  const Shading& sh = s.shading;
  y += fmt::format("shading:\n  enabled: {}\n  bidirectional: {}\n  lights: [", flag(sh.enabled),
                   flag(sh.bidirectional));
  for (std::size_t i = 0; i < sh.lights.size(); ++i)
    y += fmt::format("{}{{direction: {}, intensity: {}}}", i ? ", " : "",
                     vec3(sh.lights[i].direction), num(sh.lights[i].intensity));
  const Material& m = sh.material;
  y += fmt::format(
      "]\n  material: {{emissive: {}, diffuse: {}, specular: {}, exponent: {}, specular_color: "
      "{}}}\n",
      num(m.emissive), num(m.diffuse), num(m.specular), num(m.exponent), vec3(m.specular_color));
  y += fmt::format("blend: {{mode: {}, opacity_weighted: {}, channel: {}}}\n",
                   to_string(s.blend.mode), flag(s.blend.opacity_weighted),
                   "rgba"[s.blend.extremum_channel & 3]);
  y += fmt::format("last_blend: {}\n", to_string(s.depth.last_blend));
  // The depth buffers' tests, clear codes and write filters (their entries from memory are not
  // text: to_yaml refuses them, check_scene puts them back after reading).
  static const char* const kTests[] = {"never",         "less",    "less_equal", "equal",
                                       "greater_equal", "greater", "not_equal",  "always"};
  static const char* const kWrites[] = {"none", "first_hit", "termination"};
  static const char* const kCombines[] = {"all", "and", "or", "xor"};
  y += "depth_buffers:\n";
  for (int k = 0; k < 2; ++k) {
    const DepthBuffer& b = s.depth.buffer[k];
    y += fmt::format("  d{}: {{test: {}, clear: {}, write: {}}}\n", k,
                     kTests[static_cast<int>(b.test) & 7], b.clear,
                     kWrites[std::min(static_cast<int>(b.write), 2)]);
  }
  y += fmt::format("  combine: {}\n", kCombines[static_cast<int>(s.depth.combine) & 3]);
  y += fmt::format("early_ray_termination: {{enabled: {}, threshold: {}}}\n", flag(s.ert.enabled),
                   num(s.ert.threshold));
  y += fmt::format("opacity_correction: {{enabled: {}, reference_spacing: {}}}\n",
                   flag(s.opacity_correction.enabled), num(s.opacity_correction.reference_spacing));
  y += fmt::format("z_sampling: {}\n", num(s.z_sampling));
  auto op = [](CropOp o) { return o == CropOp::And ? "and" : "or"; };
  y += fmt::format(
      "crop: {{enabled: {}, lo: {}, hi: {}, preset: custom, pair: {}, combine: {}, invert_x: {}, "
      "invert_y: {}, invert_z: {}, invert_output: {}}}\n",
      flag(s.crop.enabled), vec3(s.crop.lo), vec3(s.crop.hi), op(s.crop.pair), op(s.crop.combine),
      flag(s.crop.invert[0]), flag(s.crop.invert[1]), flag(s.crop.invert[2]),
      flag(s.crop.invert_output));
  if (!s.cut_planes.empty()) {
    y += "cut_planes:\n";
    for (const vpsim::CutPlane& c : s.cut_planes)
      y += fmt::format("  - {{plane: [{}, {}, {}, {}], thickness: {}, falloff: {}, keep: {}}}\n",
                       num(c.plane[0]), num(c.plane[1]), num(c.plane[2]), num(c.plane[3]),
                       num(c.thickness), num(c.falloff), c.keep_inside ? "inside" : "outside");
  }
  y += fmt::format("depth_output: {}\n",
                   s.depth_output == DepthOutput::Termination ? "termination" : "first_nonzero");
  y += fmt::format("gradient_filter: {}\n",
                   s.gradient_filter == GradientFilter::ForwardDifference ? "forward" : "central");
  y += fmt::format("border: {{mode: {}, value: {}}}\n",
                   s.border.mode == BorderMode::Edge ? "edge" : "value", s.border.value);
  const GradientModulation& g = s.gradient_modulation;
  y += fmt::format(
      "gradient_modulation: {{opacity: {}, emissive: {}, diffuse: {}, specular: {}, full_scale: "
      "{}, table: [",
      flag(g.opacity), flag(g.emissive), flag(g.diffuse), flag(g.specular), num(g.full_scale));
  for (std::size_t i = 0; i < g.table.size(); ++i) y += (i ? ", " : "") + num(g.table[i]);
  y += "]}\n";
  // A filter's range is part of the scene only while it is enabled (an absent key = pass).
  std::string filters;
  for (auto [key, r] : {std::pair{"gradient_magnitude", &s.filters.gradient_magnitude},
                        {"sample_alpha", &s.filters.sample_alpha},
                        {"accumulated_alpha", &s.filters.accumulated_alpha}})
    if (r->enabled)
      filters +=
          fmt::format("{}{}: [{}, {}]", filters.empty() ? "" : ", ", key, num(r->lo), num(r->hi));
  if (s.filters.face != FaceFilter::Off)
    filters += fmt::format("{}face: {}", filters.empty() ? "" : ", ",
                           s.filters.face == FaceFilter::Front ? "front" : "back");
  y += fmt::format("filters: {{{}}}\n", filters);
  return y;
}

}  // namespace

namespace {

// Entries the context holds in memory (a scene file's depth_buffers.dK.file, colour_in,
// colour_back): not writable as scene text.
std::string in_memory_layer(const Scene& s) {
  if (s.geometry.any()) return "embedded polygons (a scene file's geometry or geometry_layers)";
  for (int k = 0; k < 2; ++k)
    if (!s.depth.buffer[k].codes.empty()) return fmt::format("depth buffer D{}'s entries", k);
  if (!s.depth.colour_in.empty()) return "the front colour layer (colour_in)";
  if (!s.depth.colour_back.empty()) return "the back colour layer (colour_back)";
  return {};
}

// A render buffer's size against the image's (ImageSizeMismatch naming both).
template <typename T>
void check_size(const std::vector<T>& b, std::size_t per_pixel, const std::string& name,
                const vpsim::Camera& cam) {
  const std::size_t want = per_pixel * std::size_t(cam.width) * std::size_t(cam.height);
  if (b.size() != want)
    fail("ImageSizeMismatch",
         "{}: {} values; the image is {}x{} pixels (camera.image), {} value{} per pixel = {}", name,
         b.size(), cam.width, cam.height, per_pixel, per_pixel == 1 ? "" : "s", want);
}

// The render's input buffers in the checked scene: the conversions of the scene file's layer
// files (depth_codes_of, checked_colour_layer), from the buffers' floats.
void put_buffers(const RenderBuffers& in, Scene& s) {
  const vpsim::Camera& cam = s.camera;
  const std::vector<float>* depth[2] = {&in.depth0_in, &in.depth1_in};
  const char* depth_name[2] = {"depth0_in (the near bound, depth buffer D0)",
                               "depth1_in (the far bound, depth buffer D1)"};
  for (int k = 0; k < 2; ++k) {
    if (depth[k]->empty()) continue;
    check_size(*depth[k], 1, depth_name[k], cam);
    const std::vector<double> d(depth[k]->begin(), depth[k]->end());
    s.depth.buffer[k].codes = depth_codes_of(d, cam.width, depth_name[k]);
  }
  const std::vector<float>* colour[2] = {&in.colour0_in, &in.colour1_in};
  const char* colour_name[2] = {"colour0_in (the front layer, colour_in)",
                                "colour1_in (the back layer, colour_back)"};
  std::vector<double>* layer[2] = {&s.depth.colour_in, &s.depth.colour_back};
  for (int k = 0; k < 2; ++k) {
    if (colour[k]->empty()) continue;
    check_size(*colour[k], 4, colour_name[k], cam);
    const std::vector<double> c(colour[k]->begin(), colour[k]->end());
    *layer[k] = checked_colour_layer(c, cam.width, colour_name[k]);
  }
}

}  // namespace

Result to_yaml(const Volume& volume, const Context& context, std::string& yaml, bool with_volume) {
  if (!volume.valid()) return fail_result("NoVolume", "to_yaml needs a volume");
  if (const std::string m = in_memory_layer(context.scene()); !m.empty())
    return Result::not_supported(
        m +
        " held in memory (from a scene file's layer file): scene text names files, and "
        "these have none; pass them to render as buffers");
  if (with_volume && volume.description().empty())
    return Result::not_supported(
        "writing the volume section of a volume made from memory (it has no file; save it, "
        "e.g. as .npy, and load that)");
  return guarded([&] { yaml = scene_text(volume, context, with_volume); });
}

Result context_from_yaml(const std::string& yaml, Volume& volume, Context& context,
                         const std::string& source) {
  if (!volume.valid()) return fail_result("NoVolume", "context_from_yaml needs a volume");
  return guarded([&] {
    Scene s = parse_scene_over(yaml, source, std::filesystem::current_path(), volume.shared());
    volume.fields_ = s.fields;
    volume.correction_ = s.correction;
    volume.active_ = s.active;
    s.fields = {};
    s.volume.reset();
    context.scene_ = std::move(s);
  });
}

Result load_scene(const std::filesystem::path& file, Volume& volume, Context& context,
                  const std::vector<std::string>& overrides) {
  return guarded([&] {
    Scene s = vpsim::load_scene(file, overrides);
    // The scene's volume section names files relative to its folder: it is not kept, so
    // to_yaml(with_volume) is NotSupported for this volume.
    Volume v;
    v.data_ = s.volume;
    v.fields_ = s.fields;
    v.correction_ = s.correction;
    v.active_ = s.active;
    s.fields = {};
    s.volume.reset();
    volume = std::move(v);
    context.scene_ = std::move(s);
  });
}

Result check_scene(const Volume& volume, const Context& context, Scene* checked) {
  return check_scene(volume, context, RenderBuffers{}, checked);
}

Result check_scene(const Volume& volume, const Context& context, const RenderBuffers& buffers,
                   Scene* checked) {
  if (!volume.valid()) return fail_result("NoVolume", "check_scene needs a volume");
  // The multi-pass driver of embedded polygons is the CLI's (docs/geometry.md), not the API's.
  if (context.scene().geometry.any())
    return Result::not_supported(
        "embedded polygons (a scene file's geometry or geometry_layers) through the host API: "
        "render that scene with vpsim render");
  return guarded([&] {
    const std::string text = scene_text(volume, context, false);
    Scene s = parse_scene_over(text, "<context>", std::filesystem::current_path(), volume.shared());
    // The entries the text cannot hold, as the context has them (a scene file's layer files,
    // already checked when it was read), then the render's buffers over them.
    const Scene& c = context.scene();
    for (int k = 0; k < 2; ++k) {
      s.depth.buffer[k].codes = c.depth.buffer[k].codes;
      if (!s.depth.buffer[k].codes.empty())
        check_size(s.depth.buffer[k].codes, 1,
                   fmt::format("depth buffer D{}'s entries (from a scene file)", k), s.camera);
    }
    s.depth.colour_in = c.depth.colour_in;
    s.depth.colour_back = c.depth.colour_back;
    if (!s.depth.colour_in.empty())
      check_size(s.depth.colour_in, 4, "the front colour layer (colour_in, from a scene file)",
                 s.camera);
    if (!s.depth.colour_back.empty())
      check_size(s.depth.colour_back, 4, "the back colour layer (colour_back, from a scene file)",
                 s.camera);
    put_buffers(buffers, s);
    check_depth_needs(s, "<context>");
    if (checked) *checked = std::move(s);
  });
}

}  // namespace vpsim::vli
