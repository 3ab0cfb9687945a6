// Volumes, lookup tables, cameras and the context's setters of the host API.
#include <fmt/format.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <bit>
#include <cmath>

#include "sim/error.h"
#include "testbench/scene/camera.h"
#include "testbench/scene/phantom.h"
#include "testbench/scene/scene_file.h"
#include "testbench/scene/transfer_function.h"
#include "testbench/vli/vli.h"
#include "testbench/vli/vli_internal.h"
#include "testbench/volume_io/volume_io.h"

namespace vpsim::vli {
namespace {

Result bad(const std::string& message) {
  return fail_result("BadArgument", message);
}

// A volume's default field: one unsigned-fraction field over the value bits (as a scene file).
std::vector<Field> default_fields(const vpsim::Volume& v) {
  return {Field{0, v.value_bits, FieldFormat::UnsignedFraction}};
}

}  // namespace

// ---- Volume -------------------------------------------------------------------------------

Result Volume::load(const std::filesystem::path& file, Volume& out, int float_bits) {
  return guarded([&] {
    if (float_bits < 8 || float_bits > 16)
      fail("BadValue", "float_bits = {} (float volumes are quantised to 8..16 bits)", float_bits);
    LoadOptions opt;
    opt.float_bits = float_bits;
    auto v = std::make_shared<vpsim::Volume>(load_volume(file, opt));
    Volume r;
    r.fields_ = default_fields(*v);
    r.correction_ = v->correction;
    r.description_ = fmt::format("{{file: {}, float_bits: {}}}", quoted(file.string()), float_bits);
    r.data_ = std::move(v);
    out = std::move(r);
  });
}

Result Volume::phantom(const std::string& kind, std::array<int, 3> dims, int bits, Volume& out) {
  return guarded([&] {
    // The scene reader's checks (kind, sizes 2..4096, bits 8 or 16) through its own text.
    const std::string text =
        fmt::format("volume: {{phantom: {{kind: {}, size: [{}, {}, {}], bits: {}}}}}\n",
                    quoted(kind), dims[0], dims[1], dims[2], bits);
    SceneVolume sv = parse_scene_volume(text, "<phantom>", ".");
    Volume r;
    r.fields_ = sv.fields;
    r.correction_ = sv.volume->correction;
    r.description_ = fmt::format("{{phantom: {{kind: {}, size: [{}, {}, {}], bits: {}}}}}",
                                 quoted(kind), dims[0], dims[1], dims[2], bits);
    r.data_ = std::move(sv.volume);
    out = std::move(r);
  });
}

Result Volume::from_words(std::array<int, 3> dims, int word_bits, std::vector<uint16_t> words,
                          dvec3 spacing, int value_bits, Volume& out) {
  return guarded([&] {
    for (int a = 0; a < 3; ++a)
      if (dims[a] < 1 || dims[a] > 65536)
        fail("ImpossibleSize", "volume dims[{}] = {} (1..65536 voxels per axis)", a, dims[a]);
    const double n = double(dims[0]) * dims[1] * dims[2];
    if (n != double(words.size()))
      fail("SizeMismatch", "volume of {}x{}x{} voxels needs {:.0f} words, {} given", dims[0],
           dims[1], dims[2], n, words.size());
    if (word_bits != 8 && word_bits != 16)
      fail("BadValue", "word_bits = {} (voxel words are 8 or 16 bits)", word_bits);
    for (int a = 0; a < 3; ++a)
      if (!(spacing[a] >= 1e-6 && spacing[a] <= 1e6))
        fail("BadValue", "spacing[{}] = {} (a voxel step in mm, 1e-6..1e6)", a, spacing[a]);
    auto v = std::make_shared<vpsim::Volume>();
    v->dims = dims;
    v->word_bits = word_bits;
    uint16_t top = 0;
    for (uint16_t w : words) top = std::max(top, w);
    if (value_bits == 0) value_bits = std::max(1, static_cast<int>(std::bit_width(top)));
    if (value_bits < 1 || value_bits > word_bits)
      fail("BadValue", "value_bits = {} (1..{} for {}-bit words)", value_bits, word_bits,
           word_bits);
    v->value_bits = value_bits;
    v->words = std::move(words);
    v->native_type = word_bits == 8 ? "uint8" : "uint16";
    v->native_min = v->words.empty() ? 0.0 : *std::min_element(v->words.begin(), v->words.end());
    v->native_max = top;
    v->spacing = spacing;
    v->correction = glm::scale(dmat4(1.0), spacing);
    v->source = "<memory>";
    v->format = "memory";
    v->validate();  // codes that do not fit value_bits are InvalidVolume
    Volume r;
    r.fields_ = default_fields(*v);
    r.correction_ = v->correction;
    r.data_ = std::move(v);
    out = std::move(r);
  });
}

Result Volume::set_fields(const std::vector<Field>& fields) {
  if (fields.empty() || fields.size() > 4)
    return bad(fmt::format("{} fields (a voxel has 1 to 4)", fields.size()));
  fields_ = fields;
  return {};
}

Result Volume::set_correction(const dmat4& voxel_to_object) {
  if (!all_finite(voxel_to_object))
    return fail_result("NonFiniteMatrix", "the correction matrix has a non-finite entry");
  correction_ = voxel_to_object;
  return {};
}

Result Volume::set_active_sub_volume(std::array<int, 3> size, std::array<int, 3> origin) {
  if (!valid()) return fail_result("NoVolume", "set_active_sub_volume needs a volume");
  const auto& d = data_->dims;
  for (int a = 0; a < 3; ++a) {
    if (origin[a] < 0 || origin[a] >= d[a])
      return bad(fmt::format("active sub-volume origin[{}] = {} (0..{}, the volume's size - 1)", a,
                             origin[a], d[a] - 1));
    if (size[a] < 1 || size[a] > d[a] - origin[a])
      return bad(
          fmt::format("active sub-volume size[{}] = {} (1..{}: inside the volume from "
                      "origin {})",
                      a, size[a], d[a] - origin[a], origin[a]));
  }
  active_.enabled = true;
  for (int a = 0; a < 3; ++a) {
    active_.lo[a] = origin[a];
    active_.hi[a] = origin[a] + size[a] - 1;
  }
  return {};
}

// ---- LookupTable, Camera --------------------------------------------------------------------

Result LookupTable::from_entries(const std::vector<ClassTable::Entry>& entries, LookupTable& out) {
  if (entries.size() != 256 && entries.size() != 4096)
    return fail_result("BadValue",
                       fmt::format("{} entries (a lookup table has 256 or 4096)", entries.size()));
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (entries[i].a > 4095)
      return fail_result("BadValue",
                         fmt::format("entry {}: alpha {} (12 bits, 0..4095)", i, entries[i].a));
  out.table_.entries = entries;
  return {};
}

Result LookupTable::from_points(const std::vector<std::array<double, 5>>& points, int size,
                                LookupTable& out) {
  return guarded([&] {
    std::vector<ControlPoint> cps;
    for (const auto& p : points) cps.push_back({p[0], p[1], p[2], p[3], p[4]});
    out.table_ = build_table(cps, size, "lookup table");
  });
}

Result Camera::orbit(const Volume& volume, int width, int height, double azimuth_deg,
                     double elevation_deg, double roll_deg, double zoom, Camera& out) {
  if (!volume.valid()) return fail_result("NoVolume", "Camera::orbit needs a volume");
  if (width < 1 || height < 1 || width > 16384 || height > 16384)
    return bad(fmt::format("image {}x{} (1..16384 pixels per axis)", width, height));
  if (!(zoom >= 1e-4 && zoom <= 1e4)) return bad(fmt::format("zoom {} (1e-4..1e4)", zoom));
  for (double a : {azimuth_deg, elevation_deg, roll_deg})
    if (!(a >= -360.0 && a <= 360.0)) return bad(fmt::format("angle {} (-360..360 degrees)", a));
  const Bounds b = volume_bounds(volume.data().dims, volume.correction());
  Camera c;
  c.width = width;
  c.height = height;
  c.model = orbit_model({azimuth_deg, elevation_deg, roll_deg}, b);
  c.projection = ortho_projection(b.radius / zoom, width, height, b.radius, 0.0);
  c.viewport = viewport_matrix(width, height, 0.0, 1.0);
  out = c;
  return {};
}

// ---- Context ------------------------------------------------------------------------------

Context::Context() {
  // A scene file's defaults, with the fields a scene file requires given neutral values: an
  // unshaded front-to-back render of a 256-entry linear ramp table.
  scene_.name = "context";
  scene_.source = "<context>";
  std::vector<ClassTable::Entry> ramp(256);
  for (int i = 0; i < 256; ++i)
    ramp[i] = {uint8_t(i), uint8_t(i), uint8_t(i), uint16_t((i * 4095 + 127) / 255)};
  scene_.classification.table.entries = ramp;
  scene_.shading.lights.push_back({unit_direction(dvec3(-0.4, 0.5, 1.0)), 1.0});
}

Result Context::set_camera(const Camera& camera) {
  if (camera.width < 1 || camera.height < 1)
    return bad(fmt::format("camera image {}x{} is empty", camera.width, camera.height));
  scene_.camera = {camera.model,    camera.view,  camera.projection,
                   camera.viewport, camera.width, camera.height};
  return {};
}

Result Context::set_lookup_table(int index, const LookupTable& table, int field) {
  if (index < 0 || index > 3) return bad(fmt::format("lookup table index {} (0..3)", index));
  if (table.table().entries.empty()) return fail_result("EmptyTable", "the lookup table is empty");
  Classification& c = scene_.classification;
  if (index == 0) {
    c.table = table.table();
    c.field = field;
    return {};
  }
  if (index - 1 > static_cast<int>(c.more.size()))
    return bad(fmt::format("lookup table {} set before table {}", index, c.more.size() + 1));
  ClassLeaf leaf{field, table.table()};
  if (index - 1 == static_cast<int>(c.more.size()))
    c.more.push_back(std::move(leaf));
  else
    c.more[index - 1] = std::move(leaf);
  return {};
}

Result Context::clear_tables() {
  scene_.classification.more.clear();
  return {};
}

Result Context::set_combine(int unit, const std::array<CombineOp, 4>& ops) {
  if (unit < 0 || unit > 2) return bad(fmt::format("combining unit {} (0, 1, 2 = final)", unit));
  for (CombineOp op : ops)
    if (static_cast<int>(op) > static_cast<int>(CombineOp::MulLast))
      return bad(fmt::format("combining opcode {} (0..63)", static_cast<int>(op)));
  scene_.classification.ops[unit] = ops;
  return {};
}

Result Context::set_classify_order(ClassifyOrder order, bool opacity_weighted_colour) {
  scene_.classification.order = order;
  scene_.classification.opacity_weighted = opacity_weighted_colour;
  return {};
}

Result Context::set_gradient_field(int field) {
  scene_.classification.gradient_field = field;
  return {};
}

Result Context::set_lights(const std::vector<DirectionalLight>& lights) {
  std::vector<Light> out;
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const dvec3 d = lights[i].direction;
    if (!(std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z)) || glm::length(d) == 0.0)
      return bad(fmt::format("light {}: direction must be finite and not zero", i));
    // Normalised, as a scene file's directions are on load.
    out.push_back({unit_direction(d), lights[i].intensity});
  }
  scene_.shading.lights = std::move(out);
  return {};
}

Result Context::set_material(const Material& material) {
  scene_.shading.material = material;
  return {};
}

Result Context::set_shading(bool enabled, bool bidirectional) {
  scene_.shading.enabled = enabled;
  scene_.shading.bidirectional = bidirectional;
  return {};
}

Result Context::set_gradient_modulation(const GradientModulation& modulation) {
  scene_.gradient_modulation = modulation;
  return {};
}

Result Context::set_gradient_filter(GradientFilter filter) {
  scene_.gradient_filter = filter;
  return {};
}

Result Context::set_blend(BlendMode mode, bool opacity_weighted, int extremum_channel) {
  if (extremum_channel < 0 || extremum_channel > 3)
    return bad(fmt::format("extremum channel {} (0 = R .. 3 = A)", extremum_channel));
  scene_.blend = {mode, opacity_weighted, extremum_channel};
  return {};
}

Result Context::set_last_blend(LastBlend mode) {
  if (static_cast<unsigned>(mode) > static_cast<unsigned>(LastBlend::None))
    return bad(fmt::format("last blend mode {} (0 = front_to_back .. 5 = none)",
                           static_cast<unsigned>(mode)));
  scene_.depth.last_blend = mode;
  return {};
}

Result Context::set_early_ray_termination(bool enabled, double threshold) {
  scene_.ert = {enabled, threshold};
  return {};
}

Result Context::set_opacity_correction(bool enabled, double reference_spacing) {
  scene_.opacity_correction = {enabled, reference_spacing};
  return {};
}

Result Context::set_z_sampling(double samples_per_voxel) {
  scene_.z_sampling = samples_per_voxel;
  return {};
}

Result Context::set_filters(const SampleFilters& filters) {
  scene_.filters = filters;
  return {};
}

Result Context::set_border(const Border& border) {
  scene_.border = border;
  return {};
}

Result Context::set_depth_output(DepthOutput output) {
  scene_.depth_output = output;
  return {};
}

Result Context::set_crop(const Crop& crop) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(crop.lo[a]) || !std::isfinite(crop.hi[a]) || crop.lo[a] > crop.hi[a])
      return fail_result("BadCropBox",
                         fmt::format("crop slab {}: lo {} .. hi {} (finite, lo <= hi)", "xyz"[a],
                                     crop.lo[a], crop.hi[a]));
  CropBox b;
  b.enabled = true;
  b.lo = crop.lo;
  b.hi = crop.hi;
  using P = Crop::Preset;
  if (crop.preset == P::Custom) {
    for (int a = 0; a < 3; ++a) b.invert[a] = crop.invert[std::size_t(a)];
    b.pair = crop.pair;
    b.combine = crop.combine;
    b.invert_output = crop.invert_output;
  } else {
    const bool fence = crop.preset == P::Fence || crop.preset == P::InvertedFence;
    const bool sub = crop.preset == P::SubVolume || crop.preset == P::InvertedSubVolume;
    b.pair = fence ? CropOp::Or : CropOp::And;
    b.combine = sub ? CropOp::And : CropOp::Or;
    b.invert_output = crop.preset == P::InvertedSubVolume || crop.preset == P::InvertedCross ||
                      crop.preset == P::InvertedFence;
  }
  scene_.crop = b;
  return {};
}

Result Context::clear_crop() {
  scene_.crop = CropBox{};
  return {};
}

Result Context::add_cut_plane(const CutPlane& plane) {
  if (scene_.cut_planes.size() >= std::size_t(kMaxCutPlanes))
    return fail_result("TooManyCutPlanes",
                       fmt::format("a cut plane beyond the chip's {}", kMaxCutPlanes));
  const dvec3 n(plane.plane[0], plane.plane[1], plane.plane[2]);
  const double len = glm::length(n);
  if (!(len > 0.0) || !std::isfinite(len) || !std::isfinite(plane.plane[3]))
    return fail_result("BadCutPlane", "cut plane: (a, b, c) must be finite and not zero, d finite");
  if (!(plane.thickness >= 0.0) || !std::isfinite(plane.thickness) || !(plane.falloff >= 0.0) ||
      !(plane.falloff <= 255.0) || (plane.falloff > 0.0 && plane.falloff < 1.0 / 256.0))
    return fail_result("BadCutPlane",
                       fmt::format("cut plane: thickness {} (finite, >= 0), falloff {} (0, or "
                                   "1/256..255 voxels)",
                                   plane.thickness, plane.falloff));
  vpsim::CutPlane c;
  c.plane = dvec4(plane.plane[0], plane.plane[1], plane.plane[2], plane.plane[3]);
  c.thickness = plane.thickness;
  c.falloff = plane.falloff;
  c.keep_inside = plane.keep_inside;
  scene_.cut_planes.push_back(c);
  return {};
}

Result Context::clear_cut_planes() {
  scene_.cut_planes.clear();
  return {};
}

namespace {

Result check_buffer(int buffer) {
  if (buffer < 0 || buffer > 1)
    return bad(
        fmt::format("depth buffer {} (0 = depth0, the near bound; 1 = depth1, the far "
                    "bound)",
                    buffer));
  return {};
}

Result check_test(int buffer, DepthTest test) {
  if (static_cast<unsigned>(test) > static_cast<unsigned>(DepthTest::Pass))
    return bad(
        fmt::format("depth test {} for buffer {} (0 = fail, 1 = less, 2 = less_equal, "
                    "3 = equal, 4 = greater_equal, 5 = greater, 6 = not_equal, 7 = pass)",
                    static_cast<unsigned>(test), buffer));
  return {};
}

// VLI's numbering is the scene's (Fail = Never .. Pass = Always).
vpsim::DepthTest scene_test(DepthTest t) {
  return static_cast<vpsim::DepthTest>(static_cast<int>(t));
}

}  // namespace

Result Context::set_depth_tests(DepthTest test0, DepthTest test1) {
  for (Result r : {check_test(0, test0), check_test(1, test1)})
    if (!r.ok()) return r;
  scene_.depth.buffer[0].test = scene_test(test0);
  scene_.depth.buffer[1].test = scene_test(test1);
  return {};
}

Result Context::set_depth_test(int buffer, DepthTest test) {
  for (Result r : {check_buffer(buffer), check_test(buffer, test)})
    if (!r.ok()) return r;
  scene_.depth.buffer[buffer].test = scene_test(test);
  return {};
}

Result Context::set_depth_combine(DepthCombine combine) {
  if (static_cast<unsigned>(combine) > static_cast<unsigned>(DepthCombine::Xor))
    return bad(fmt::format("depth combine function {} (0 = all, 1 = and, 2 = or, 3 = xor)",
                           static_cast<unsigned>(combine)));
  scene_.depth.combine = combine;
  return {};
}

Result Context::set_depth_update_filter(int buffer, DepthWrite write) {
  if (Result r = check_buffer(buffer); !r.ok()) return r;
  if (static_cast<unsigned>(write) > static_cast<unsigned>(DepthWrite::Termination))
    return bad(
        fmt::format("depth update filter {} for buffer {} (0 = none, 1 = first_hit, "
                    "2 = termination)",
                    static_cast<unsigned>(write), buffer));
  scene_.depth.buffer[buffer].write = write;
  return {};
}

Result Context::set_depth_clear(int buffer, uint32_t code) {
  if (Result r = check_buffer(buffer); !r.ok()) return r;
  if (code > kMaxDepthCode)
    return bad(fmt::format("depth clear code {} for buffer {} (0 .. {}, the near .. far plane)",
                           code, buffer, kMaxDepthCode));
  scene_.depth.buffer[buffer].clear = code;
  scene_.depth.buffer[buffer].codes.clear();
  return {};
}

Scene combine(const Volume& volume, const Context& context) {
  Scene s = context.scene();
  s.volume = volume.shared();
  s.fields = volume.fields();
  s.correction = volume.correction();
  s.active = volume.active_sub_volume();
  return s;
}

}  // namespace vpsim::vli
