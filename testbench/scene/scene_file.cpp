#include "testbench/scene/scene_file.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "sim/error.h"
#include "testbench/scene/camera.h"
#include "testbench/scene/phantom.h"
#include "testbench/scene/transfer_function.h"
#include "testbench/scene/yaml_reader.h"
#include "testbench/volume_io/volume_io.h"

namespace vpsim {
namespace fs = std::filesystem;
namespace {

// ---- paths ------------------------------------------------------------------------------

fs::path resolve(const std::string& name, const fs::path& base_dir) {
  fs::path p(name);
  if (p.is_absolute() || fs::exists(p)) return p;
  for (fs::path dir = fs::absolute(base_dir); !dir.empty(); dir = dir.parent_path()) {
    if (fs::exists(dir / p)) return dir / p;
    if (dir == dir.parent_path()) break;
  }
  // "../shared/data/<rest>" also resolves under $VPSIM_DATA_DIR (the data folder elsewhere).
  static const std::string kShared = "../shared/data/";
  if (const char* env = std::getenv("VPSIM_DATA_DIR"); env && name.rfind(kShared, 0) == 0) {
    const fs::path q = fs::path(env) / name.substr(kShared.size());
    if (fs::exists(q)) return q;
  }
  return p;  // not found: the reader reports it by name
}

std::string fnv1a_hex(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

// ---- matrices ---------------------------------------------------------------------------

// A matrix is 4 rows of 4 numbers, or 16 numbers row by row.
dmat4 read_matrix(MapReader& r, const std::string& key) {
  YAML::Node n = r.raw(key);
  std::vector<double> v;
  if (n.IsSequence() && n.size() == 4 && n[0].IsSequence()) {
    for (const auto& row : n) {
      auto rv = r.convert<std::vector<double>>(key, row);
      if (rv.size() != 4)
        fail("BadValue", "{}: '{}' (line {}) rows need 4 numbers", r.file(), r.path(key),
             r.line_of(key));
      v.insert(v.end(), rv.begin(), rv.end());
    }
  } else {
    v = r.convert<std::vector<double>>(key, n);
  }
  if (v.size() != 16)
    fail("BadValue", "{}: '{}' (line {}) needs 4 rows of 4 numbers", r.file(), r.path(key),
         r.line_of(key));
  std::array<double, 16> a{};
  std::copy(v.begin(), v.end(), a.begin());
  return mat4_from_rows(a);
}

dvec3 to_vec3(const std::array<double, 3>& a) {
  return dvec3(a[0], a[1], a[2]);
}

// ---- sections ---------------------------------------------------------------------------

std::shared_ptr<Volume> read_volume(MapReader r, const fs::path& base) {
  LoadOptions opt;
  opt.float_bits = r.get<int>("float_bits", 16);
  if (opt.float_bits < 8 || opt.float_bits > 16)
    fail("BadValue", "{}: volume.float_bits = {} (8..16)", r.file(), opt.float_bits);
  const int sources = r.has("file") + r.has("raw") + r.has("phantom");
  if (sources != 1)
    fail("BadValue", "{}: 'volume' (line {}) needs exactly one of file, raw, phantom", r.file(),
         r.line_of(r.has("file") ? "file" : "raw"));
  auto vol = std::make_shared<Volume>();
  if (r.has("file")) {
    *vol = load_volume(resolve(r.require<std::string>("file"), base), opt);
  } else if (r.has("raw")) {
    MapReader q = r.section("raw");
    RawSpec spec;
    auto d = get_array<3>(q, "dims", {0, 0, 0});
    for (int a = 0; a < 3; ++a) spec.dims[a] = static_cast<int>(d[a]);
    spec.type = q.require<std::string>("type");
    spec.big_endian = q.choice("endian", {"little", "big"}, "little") == "big";
    spec.header_bytes = static_cast<std::size_t>(q.get<int>("header_bytes", 0));
    spec.spacing = to_vec3(get_array<3>(q, "spacing", {1, 1, 1}));
    spec.value_bits = q.get<int>("value_bits", 0);
    spec.mask = static_cast<uint32_t>(q.get<int>("mask", 0));
    if (q.has("files")) {
      for (const auto& f : q.convert<std::vector<std::string>>("files", q.raw("files")))
        spec.files.push_back(resolve(f, base).string());
    } else {
      // pattern with {} replaced by first..last, e.g. "dir/quarter.{}" with first 1, last 93.
      const std::string pattern = q.require<std::string>("pattern");
      const int first = q.require<int>("first"), last = q.require<int>("last");
      if (pattern.find("{}") == std::string::npos || last < first)
        fail("BadValue", "{}: volume.raw.pattern needs '{{}}' and first <= last", r.file());
      for (int i = first; i <= last; ++i) {
        std::string f = pattern;
        f.replace(f.find("{}"), 2, std::to_string(i));
        spec.files.push_back(resolve(f, base).string());
      }
    }
    q.finish();
    *vol = load_raw(spec, opt);
  } else {
    MapReader q = r.section("phantom");
    PhantomSpec spec;
    spec.kind =
        q.choice("kind", {"shepp-logan", "marschner-lobb", "sphere", "gaussians"}, "shepp-logan");
    auto d = get_array<3>(q, "size", {128, 128, 128});
    for (int a = 0; a < 3; ++a) spec.dims[a] = static_cast<int>(d[a]);
    spec.bits = q.get<int>("bits", 8);
    spec.spacing = to_vec3(get_array<3>(q, "spacing", {1, 1, 1}));
    spec.radius = q.get<double>("radius", spec.radius);
    q.finish();
    *vol = make_phantom(spec);
  }
  const bool accept_irregular = r.get<bool>("accept_irregular_spacing", false);
  if (vol->irregular_spacing && !accept_irregular) {
    std::string steps;
    if (!vol->slice_steps.empty()) {
      auto [lo, hi] = std::minmax_element(vol->slice_steps.begin(), vol->slice_steps.end());
      steps = fmt::format(" (slice steps {:.3g}..{:.3g} mm)", *lo, *hi);
    }
    fail("IrregularSliceSpacing",
         "{}: volume '{}' has irregular slice spacing{}; the chip samples a regular grid. Set "
         "volume.accept_irregular_spacing: true to render it with the mean step",
         r.file(), vol->source, steps);
  }
  r.finish();
  return vol;
}

std::vector<Field> read_fields(MapReader& top, const Volume& vol) {
  if (!top.has("fields")) return {Field{0, vol.value_bits, FieldFormat::UnsignedFraction}};
  YAML::Node list = top.raw("fields");
  if (!list.IsSequence() || list.size() < 1 || list.size() > 4)
    fail("BadValue", "{}: 'fields' (line {}) must list 1 to 4 fields", top.file(),
         top.line_of("fields"));
  std::vector<Field> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    MapReader f(list[i], top.file(), fmt::format("fields[{}]", i));
    Field fd;
    fd.position = f.get<int>("position", 0);
    fd.bits = f.require<int>("bits");
    fd.format = f.choice("format", {"unsigned_fraction", "unsigned_integer"},
                         "unsigned_fraction") == "unsigned_integer"
                    ? FieldFormat::UnsignedInteger
                    : FieldFormat::UnsignedFraction;
    f.finish();
    if (fd.bits < 4 || fd.bits > 16)
      fail("BadValue", "{}: fields[{}].bits = {} (VLI fields are 4..16 bits)", top.file(), i,
           fd.bits);
    if (fd.position < 0 || fd.position + fd.bits > vol.word_bits)
      fail("BadValue", "{}: fields[{}] (bits {}..{}) does not fit the {}-bit voxel", top.file(), i,
           fd.position, fd.position + fd.bits - 1, vol.word_bits);
    out.push_back(fd);
  }
  return out;
}

Camera read_camera(MapReader r, const Volume& vol, const dmat4& correction) {
  Camera cam;
  auto img = get_array<2>(r, "image", {512, 512});
  cam.width = static_cast<int>(img[0]);
  cam.height = static_cast<int>(img[1]);
  if (img[0] != cam.width || img[1] != cam.height || cam.width <= 0 || cam.height <= 0 ||
      cam.width > 16384 || cam.height > 16384)
    fail("EmptyViewport", "{}: camera.image = [{}, {}] (1..16384 pixels each way)", r.file(),
         img[0], img[1]);
  auto depth = get_array<2>(r, "depth_range", {0.0, 1.0});
  const Bounds b = volume_bounds(vol.dims, correction);
  const double zoom = r.get<double>("zoom", 1.0);
  if (!(zoom > 0.0)) fail("BadValue", "{}: camera.zoom = {} (must be > 0)", r.file(), zoom);
  double extent = r.get<double>("extent", b.radius / zoom);
  if (!(extent > 0.0)) fail("BadValue", "{}: camera.extent must be > 0", r.file());

  const bool orbit = r.has("azimuth") || r.has("elevation") || r.has("roll");
  const bool look = r.has("look_at");
  if (orbit && look)
    fail("ConflictingKeys", "{}: camera: use either azimuth/elevation/roll or look_at (line {})",
         r.file(), r.line_of("look_at"));
  if ((orbit || look) && (r.has("model") || r.has("view")))
    fail("ConflictingKeys",
         "{}: camera: model/view matrices conflict with the orbit or look_at "
         "helpers",
         r.file());

  double distance = 0.0;
  if (look) {
    MapReader la = r.section("look_at");
    LookAt l;
    l.eye = to_vec3(get_array<3>(la, "eye", {0, 0, 1}));
    l.center = to_vec3(get_array<3>(la, "center", {b.center.x, b.center.y, b.center.z}));
    l.up = to_vec3(get_array<3>(la, "up", {0, 1, 0}));
    la.finish();
    const dvec3 f = l.center - l.eye;
    if (glm::length(f) == 0.0 || glm::length(glm::cross(f, l.up)) == 0.0)
      fail("SingularTransform",
           "{}: camera.look_at: eye equals center or up is parallel to the "
           "viewing direction",
           r.file());
    cam.view = glm::lookAt(l.eye, l.center, l.up);
    distance = glm::length(f);
    // the sphere to frame is the volume's, seen from the eye
    const double reach = glm::length(b.center - l.center) + b.radius;
    cam.projection = ortho_projection(extent, cam.width, cam.height, reach, distance);
  } else {
    OrbitView o;
    o.azimuth_deg = r.get<double>("azimuth", 0.0);
    o.elevation_deg = r.get<double>("elevation", 0.0);
    o.roll_deg = r.get<double>("roll", 0.0);
    cam.model = orbit_model(o, b);
    cam.projection = ortho_projection(extent, cam.width, cam.height, b.radius, 0.0);
  }
  if (r.has("model")) cam.model = read_matrix(r, "model");
  if (r.has("view")) cam.view = read_matrix(r, "view");
  if (r.has("projection")) cam.projection = read_matrix(r, "projection");
  cam.viewport = r.has("viewport") ? read_matrix(r, "viewport")
                                   : viewport_matrix(cam.width, cam.height, depth[0], depth[1]);
  r.finish();
  for (auto [m, name] : {std::pair{&cam.model, "model"},
                         {&cam.view, "view"},
                         {&cam.projection, "projection"},
                         {&cam.viewport, "viewport"}})
    if (!all_finite(*m))
      fail("NonFiniteMatrix", "{}: camera.{} has a non-finite entry", r.file(), name);
  return cam;
}

ClassTable read_table(MapReader t, const Volume& vol, const Field& f, const fs::path& base);

// Combining-unit opcode by name (docs/scene.md lists them; sim/scene.h defines them).
CombineOp combine_op(const std::string& name, const std::string& file) {
  static const char* fixed[32] = {"zero",
                                  "and",
                                  "a_and_not_b",
                                  "a",
                                  "not_a_and_b",
                                  "b",
                                  "xor",
                                  "or",
                                  "nor",
                                  "xnor",
                                  "not_b",
                                  "a_or_not_b",
                                  "not_a",
                                  "not_a_or_b",
                                  "nand",
                                  "one",
                                  "a_plus_b",
                                  "a_plus_1_minus_b",
                                  "1_minus_a_plus_b",
                                  "2_minus_a_minus_b",
                                  "1_minus_a_minus_b",
                                  "b_minus_a",
                                  "a_minus_b",
                                  "a_plus_b_minus_1",
                                  "min_a_b",
                                  "min_1a_b",
                                  "min_a_1b",
                                  "min_1a_1b",
                                  "max_a_b",
                                  "max_1a_b",
                                  "max_a_1b",
                                  "max_1a_1b"};
  for (int i = 0; i < 32; ++i)
    if (name == fixed[i]) return static_cast<CombineOp>(i);
  // mul{k}_{a|1a}_{b|1b} and one_minus_mul{k}_..., k = 1, 2, 4, 8
  for (int i = 0; i < 32; ++i) {
    const int k = 1 << (i >> 3);
    const std::string n = fmt::format("{}mul{}_{}_{}", (i & 4) ? "one_minus_" : "", k,
                                      (i & 2) ? "1a" : "a", (i & 1) ? "1b" : "b");
    if (name == n) return static_cast<CombineOp>(32 + i);
  }
  fail("BadValue", "{}: unknown combining opcode '{}' (docs/scene.md lists the 64)", file, name);
}

Classification read_classification(MapReader r, const Volume& vol, const std::vector<Field>& fields,
                                   const fs::path& base) {
  Classification c;
  c.order = r.choice("order", {"interpolate_first", "classify_first"}, "interpolate_first") ==
                    "classify_first"
                ? ClassifyOrder::ClassifyFirst
                : ClassifyOrder::InterpolateFirst;
  c.field = r.get<int>("field", 0);
  if (c.field < 0 || c.field >= static_cast<int>(fields.size()))
    fail("BadValue", "{}: classification.field = {} but {} field(s) are defined", r.file(), c.field,
         fields.size());
  c.opacity_weighted = r.get<bool>("opacity_weighted", false);
  c.table = read_table(r.section("table"), vol, fields[c.field], base);
  if (r.has("tables")) {
    YAML::Node list = r.raw("tables");
    if (!list.IsSequence() || list.size() > 3)
      fail("BadValue", "{}: classification.tables (line {}) must list 1 to 3 more tables", r.file(),
           r.line_of("tables"));
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader l(list[i], r.file(), fmt::format("classification.tables[{}]", i));
      ClassLeaf leaf;
      leaf.field = l.get<int>("field", 0);
      if (leaf.field < 0 || leaf.field >= static_cast<int>(fields.size()))
        fail("BadValue", "{}: classification.tables[{}].field = {} but {} field(s) are defined",
             r.file(), i, leaf.field, fields.size());
      leaf.table = read_table(l.section("table"), vol, fields[leaf.field], base);
      l.finish();
      c.more.push_back(std::move(leaf));
    }
  }
  if (r.has("combine")) {
    MapReader m = r.section("combine");
    const char* units[3] = {"unit0", "unit1", "final"};
    for (int u = 0; u < 3; ++u) {
      if (!m.has(units[u])) continue;
      YAML::Node n = m.raw(units[u]);
      std::vector<std::string> names;
      if (n.IsScalar()) {
        names.assign(4, n.Scalar());
      } else {
        names = m.convert<std::vector<std::string>>(units[u], n);
        if (names.size() != 4)
          fail("BadValue", "{}: classification.combine.{}: one opcode or four (r, g, b, a)",
               r.file(), units[u]);
      }
      for (int ch = 0; ch < 4; ++ch) {
        c.ops[u][ch] = combine_op(names[ch], r.file());
        if (u < 2 && is_multiply(c.ops[u][ch]))
          fail("BadValue",
               "{}: classification.combine.{}: multiply opcode {} is for the final "
               "unit only",
               r.file(), units[u], names[ch]);
      }
    }
    m.finish();
  }
  c.gradient_field = r.get<int>("gradient_field", -1);
  if (c.gradient_field < -1 || c.gradient_field >= static_cast<int>(fields.size()))
    fail("BadValue", "{}: classification.gradient_field = {} but {} field(s) are defined", r.file(),
         c.gradient_field, fields.size());
  {
    int big = 0;
    for (const ClassTable* t : {&c.table}) big += t->size() == 4096;
    for (const ClassLeaf& l : c.more) big += l.table.size() == 4096;
    if (big > 1)
      fail("BadValue", "{}: classification: only one table may have 4096 entries (VLI)", r.file());
  }
  r.finish();
  return c;
}

ClassTable read_table(MapReader t, const Volume& vol, const Field& f, const fs::path& base) {
  ClassTable table;
  if (t.has("file")) {
    table = read_table_file(resolve(t.require<std::string>("file"), base));
  } else {
    const int size = t.get<int>("size", 4096);
    const std::string domain = t.choice("domain", {"fraction", "native"}, "fraction");
    if (domain == "native" && (f.position != 0 || f.bits != vol.value_bits))
      fail("BadValue",
           "{}: classification.table.domain native needs a field covering the whole "
           "value (position 0, {} bits)",
           t.file(), vol.value_bits);
    YAML::Node pts = t.raw("points");
    if (!pts.IsSequence() || pts.size() == 0)
      fail("BadValue",
           "{}: classification.table.points (line {}) must be a list of "
           "[x, r, g, b, a]",
           t.file(), t.line_of("points"));
    std::vector<ControlPoint> cps;
    const double maxcode = std::ldexp(1.0, f.bits) - 1.0;
    for (const auto& p : pts) {
      auto v = t.convert<std::vector<double>>("points", p);
      if (v.size() != 5)
        fail("BadValue", "{}: classification.table.points line {}: need [x, r, g, b, a]", t.file(),
             p.Mark().line + 1);
      double x = v[0];
      if (domain == "native") {
        x = (x - vol.mapping.offset) / vol.mapping.scale / maxcode;
        if (x < 0.0 || x > 1.0)
          fail("BadValue",
               "{}: classification.table.points line {}: native value {} is outside "
               "the field's range [{}, {}]",
               t.file(), p.Mark().line + 1, v[0], vol.mapping.to_native(0),
               vol.mapping.to_native(maxcode));
      }
      cps.push_back({x, v[1], v[2], v[3], v[4]});
    }
    table = build_table(cps, size, t.file() + ": classification.table");
  }
  t.finish();
  return table;
}

GradientModulation read_gradient_modulation(MapReader r) {
  GradientModulation g;
  g.opacity = r.get<bool>("opacity", false);
  g.emissive = r.get<bool>("emissive", false);
  g.diffuse = r.get<bool>("diffuse", false);
  g.specular = r.get<bool>("specular", false);
  g.full_scale = r.get<double>("full_scale", 1.0);
  if (r.has("table")) g.table = r.convert<std::vector<double>>("table", r.raw("table"));
  r.finish();
  if (!(g.full_scale > 0.0) || !std::isfinite(g.full_scale))
    fail("BadValue", "{}: gradient_modulation.full_scale = {} (must be > 0)", r.file(),
         g.full_scale);
  if (g.table.size() < 2 || g.table.size() > 4096)
    fail("BadValue", "{}: gradient_modulation.table has {} entries (2..4096)", r.file(),
         g.table.size());
  for (double v : g.table)
    if (!(v >= 0.0 && v <= 1.0))
      fail("BadValue", "{}: gradient_modulation.table entry {} outside [0, 1]", r.file(), v);
  return g;
}

SampleFilters read_filters(MapReader r) {
  SampleFilters f;
  auto range = [&](const char* key, FilterRange& out) {
    if (!r.has(key)) return;
    const auto v = get_array<2>(r, key, {0, 1});
    out = {true, v[0], v[1]};
    if (!(v[0] <= v[1]))
      fail("BadValue", "{}: filters.{} = [{}, {}] is empty", r.file(), key, v[0], v[1]);
  };
  range("gradient_magnitude", f.gradient_magnitude);
  range("sample_alpha", f.sample_alpha);
  range("accumulated_alpha", f.accumulated_alpha);
  r.finish();
  return f;
}

Shading read_shading(MapReader r) {
  Shading s;
  s.enabled = r.get<bool>("enabled", true);
  s.bidirectional = r.get<bool>("bidirectional", true);
  if (r.has("lights")) {
    YAML::Node list = r.raw("lights");
    if (!list.IsSequence()) fail("BadValue", "{}: shading.lights must be a list", r.file());
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader l(list[i], r.file(), fmt::format("shading.lights[{}]", i));
      Light light;
      light.direction = to_vec3(get_array<3>(l, "direction", {0, 0, 1}));
      light.intensity = l.get<double>("intensity", 1.0);
      l.finish();
      if (glm::length(light.direction) == 0.0)
        fail("BadValue", "{}: shading.lights[{}].direction is zero", r.file(), i);
      light.direction = glm::normalize(light.direction);
      s.lights.push_back(light);
    }
  } else {
    s.lights.push_back({glm::normalize(dvec3(-0.4, 0.5, 1.0)), 1.0});
  }
  if (r.has("material")) {
    MapReader m = r.section("material");
    s.material.emissive = m.get<double>("emissive", s.material.emissive);
    s.material.diffuse = m.get<double>("diffuse", s.material.diffuse);
    s.material.specular = m.get<double>("specular", s.material.specular);
    s.material.exponent = m.get<double>("exponent", s.material.exponent);
    auto sc = get_array<3>(m, "specular_color", {1, 1, 1});
    s.material.specular_color = to_vec3(sc);
    m.finish();
    for (double v : {s.material.emissive, s.material.diffuse, s.material.specular})
      if (v < 0.0) fail("BadValue", "{}: shading.material coefficients must be >= 0", r.file());
    if (s.material.exponent < 1.0)
      fail("BadValue", "{}: shading.material.exponent must be >= 1", r.file());
  }
  r.finish();
  return s;
}

}  // namespace

std::string to_string(BlendMode m) {
  switch (m) {
    case BlendMode::FrontToBack:
      return "front_to_back";
    case BlendMode::BackToFront:
      return "back_to_front";
    case BlendMode::Mip:
      return "mip";
    case BlendMode::MinIp:
      return "minip";
    case BlendMode::SumAndCount:
      return "sum_and_count";
  }
  return "?";
}

Scene parse_scene(const std::string& text, const std::string& source, const fs::path& base,
                  const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail("MalformedFile", "{}: line {}: {}", source, e.mark.line + 1, e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) fail("MalformedFile", "{}: empty scene file", source);
  if (!root.IsMap()) fail("MalformedFile", "{}: a scene file is a mapping of sections", source);
  for (const auto& o : overrides) apply_override(root, o);

  MapReader top(root, source, "");
  Scene s;
  s.source = source;
  s.name = top.get<std::string>("name", fs::path(source).parent_path().filename().string());
  top.get<std::string>("description", "");
  s.hash = fnv1a_hex(YAML::Dump(root));

  s.volume = read_volume(top.section("volume"), base);
  const Volume& vol = *s.volume;
  s.fields = read_fields(top, vol);

  s.correction = vol.correction;
  if (top.has("correction")) {
    YAML::Node n = top.raw("correction");
    if (!(n.IsScalar() && n.Scalar() == "file")) {
      MapReader tmp(root, source, "");
      s.correction = read_matrix(tmp, "correction");
    }
  }
  if (!all_finite(s.correction))
    fail("NonFiniteMatrix", "{}: correction matrix has a non-finite entry", source);

  s.camera = read_camera(top.section("camera"), vol, s.correction);
  s.classification = read_classification(top.section("classification"), vol, s.fields, base);
  if (top.has("shading")) s.shading = read_shading(top.section("shading"));
  if (top.has("gradient_modulation"))
    s.gradient_modulation = read_gradient_modulation(top.section("gradient_modulation"));
  if (top.has("filters")) s.filters = read_filters(top.section("filters"));

  if (top.has("blend")) {
    MapReader b = top.section("blend");
    const std::string mode =
        b.choice("mode", {"front_to_back", "back_to_front", "mip", "minip", "sum_and_count"},
                 "front_to_back");
    s.blend.mode = mode == "back_to_front"   ? BlendMode::BackToFront
                   : mode == "mip"           ? BlendMode::Mip
                   : mode == "minip"         ? BlendMode::MinIp
                   : mode == "sum_and_count" ? BlendMode::SumAndCount
                                             : BlendMode::FrontToBack;
    s.blend.opacity_weighted = b.get<bool>("opacity_weighted", true);
    const std::string ch = b.choice("channel", {"r", "g", "b", "a"}, "a");
    s.blend.extremum_channel = ch == "r" ? 0 : ch == "g" ? 1 : ch == "b" ? 2 : 3;
    b.finish();
  }
  if (top.has("early_ray_termination")) {
    MapReader e = top.section("early_ray_termination");
    s.ert.enabled = e.get<bool>("enabled", true);
    s.ert.threshold = e.get<double>("threshold", 0.95);
    e.finish();
    if (s.ert.threshold < 0.0 || s.ert.threshold > 1.0)
      fail("BadValue", "{}: early_ray_termination.threshold = {} (0..1)", source, s.ert.threshold);
    if (s.ert.enabled && s.blend.mode != BlendMode::FrontToBack)
      fail("ErtNeedsFrontToBack", "{}: early ray termination needs blend mode front_to_back",
           source);
  }
  if (top.has("opacity_correction")) {
    MapReader o = top.section("opacity_correction");
    s.opacity_correction.enabled = o.get<bool>("enabled", true);
    s.opacity_correction.reference_spacing = o.get<double>("reference_spacing", 0.0);
    o.finish();
    if (s.opacity_correction.reference_spacing < 0.0)
      fail("BadValue", "{}: opacity_correction.reference_spacing must be >= 0", source);
  }
  s.z_sampling = top.get<double>("z_sampling", 1.0);
  if (s.z_sampling < 0.5 || s.z_sampling > 8.0)
    fail("BadSamplingFactor", "{}: z_sampling = {} (the chip samples 0.5 to 8 per voxel step)",
         source, s.z_sampling);
  if (top.has("crop")) {
    MapReader c = top.section("crop");
    s.crop.enabled = c.get<bool>("enabled", true);
    s.crop.lo = to_vec3(get_array<3>(c, "lo", {0, 0, 0}));
    s.crop.hi =
        to_vec3(get_array<3>(c, "hi", {vol.dims[0] - 1.0, vol.dims[1] - 1.0, vol.dims[2] - 1.0}));
    c.finish();
    for (int a = 0; a < 3; ++a)
      if (s.crop.lo[a] > s.crop.hi[a])
        fail("BadValue", "{}: crop.lo[{}] > crop.hi[{}] (empty crop box)", source, a, a);
  }
  s.depth_output =
      top.choice("depth_output", {"first_nonzero", "termination"}, "first_nonzero") == "termination"
          ? DepthOutput::Termination
          : DepthOutput::FirstNonZero;
  s.gradient_filter = top.choice("gradient_filter", {"central", "forward"}, "central") == "forward"
                          ? GradientFilter::ForwardDifference
                          : GradientFilter::CentralDifference;
  top.finish();
  return s;
}

Scene load_scene(const fs::path& file, const std::vector<std::string>& overrides) {
  std::ifstream in(file);
  if (!in) fail("MissingFile", "cannot open scene file '{}'", file.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), file.string(), file.parent_path(), overrides);
}

const std::string& default_scene_text() {
  static const std::string text = R"(# The embedded default scene of `vpsim` with no arguments.
name: default-shepp-logan
description: 3-D Shepp-Logan head phantom, 128^3 8-bit, classify-first, shaded, oblique view
volume:
  phantom: {kind: shepp-logan, size: [128, 128, 128], bits: 8}
camera:
  image: [256, 256]
  azimuth: 35
  elevation: -25
  roll: 0
  zoom: 1.1
classification:
  # classify-first interpolates colours, so the skull-to-brain edge (1.0 -> 0.2) does not
  # pass through the orange band of the small ellipsoids (0.3) as interpolate-first would.
  order: classify_first
  opacity_weighted: true
  table:
    size: 4096
    points:   # [field value 0..1, r, g, b, alpha]
      - [0.00, 0.0, 0.0, 0.0, 0.0]
      - [0.23, 0.0, 0.0, 0.0, 0.0]
      - [0.28, 1.00, 0.55, 0.20, 0.60]
      - [0.34, 1.00, 0.55, 0.20, 0.60]
      - [0.39, 0.0, 0.0, 0.0, 0.0]
      - [0.80, 0.0, 0.0, 0.0, 0.0]
      - [1.00, 0.85, 0.90, 1.00, 0.12]
shading:
  enabled: true
  lights:
    - {direction: [-0.4, 0.5, 1.0], intensity: 1.0}
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.35, exponent: 24}
blend: {mode: front_to_back}
opacity_correction: {enabled: true}
z_sampling: 2.0
)";
  return text;
}

Scene default_scene(const std::vector<std::string>& overrides) {
  return parse_scene(default_scene_text(), "<embedded default scene>", fs::current_path(),
                     overrides);
}

std::string describe_scene(const Scene& s) {
  const Volume& v = *s.volume;
  const std::string values =
      v.mapping.description == "identity" ? "" : "\nvalues: " + v.mapping.description;
  return fmt::format(
      "scene '{}' ({}): volume {}x{}x{} {} from {}, image {}x{}, blend {}, {}, {} table, "
      "z sampling {}{}",
      s.name, s.source, v.dims[0], v.dims[1], v.dims[2], v.native_type, v.source, s.camera.width,
      s.camera.height, to_string(s.blend.mode), s.shading.enabled ? "shaded" : "unshaded",
      s.classification.table.size(), s.z_sampling, values);
}

}  // namespace vpsim
