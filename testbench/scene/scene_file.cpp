#include "testbench/scene/scene_file.h"

#include <fmt/ranges.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include <unistd.h>

#include "sim/error.h"
#include "sim/printable.h"
#include "testbench/image_io/image_io.h"
#include "testbench/scene/camera.h"
#include "testbench/scene/phantom.h"
#include "testbench/scene/transfer_function.h"
#include "testbench/scene/yaml_reader.h"
#include "testbench/volume_io/volume_io.h"

namespace vpsim {
namespace fs = std::filesystem;
namespace {

// ---- limits (docs/scene.md, Ranges) -------------------------------------------------------

constexpr double kMaxMatrixEntry = 1e6;  // any matrix entry
constexpr double kMinScale = 1e-4;       // voxel step length after a matrix, 1e-4..1e4
constexpr long long kMaxDim = 1 << 16;   // voxels per axis
constexpr long long kMaxImage = 16384;   // pixels per axis
constexpr double kMaxCoordinate = 1e6;   // look_at points, voxel units
constexpr const char* kIntensityWhy =
    "light intensity is a non-negative power; the reflectance map holds sums of intensity x "
    "cosine in a 4-bit integer part, so 15 is full scale";
constexpr const char* kCoefficientWhy =
    "material coefficients are non-negative fractions of reflected light; their registers "
    "are 4-bit integer part fixed point (the host clamps to 15)";
constexpr const char* kColourWhy = "a colour; its register is a colour fraction (0..1)";
constexpr const char* kExponentWhy =
    "Phong exponent; below 1 the highlight is wider than a cosine, above 4096 it is narrower "
    "than half a texel of the 32x32 reflectance map";

// ---- paths ------------------------------------------------------------------------------

fs::path resolve(const std::string& name, const fs::path& base_dir) {
  fs::path p(name);
  if (p.is_absolute() || fs::exists(p)) return p;
  // A scene named without a folder ("s.yaml") has an empty base: the working directory
  // (fs::absolute("") throws).
  for (fs::path dir = fs::absolute(base_dir.empty() ? fs::path(".") : base_dir); !dir.empty();
       dir = dir.parent_path()) {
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
      if (rv.size() != 4) fail("BadValue", "{} rows need 4 numbers", r.at(key, row));
      v.insert(v.end(), rv.begin(), rv.end());
    }
  } else {
    v = r.convert<std::vector<double>>(key, n);
  }
  if (v.size() != 16) fail("BadValue", "{} needs 4 rows of 4 numbers", r.at(key, n));
  for (double x : v)
    if (!(std::fabs(x) <= kMaxMatrixEntry))
      fail("BadValue", "{} has an entry {} outside [-{:g}, {:g}] (docs/scene.md, Ranges)",
           r.at(key, n), x, kMaxMatrixEntry, kMaxMatrixEntry);
  std::array<double, 16> a{};
  std::copy(v.begin(), v.end(), a.begin());
  return mat4_from_rows(a);
}

// The linear part of a model, view or correction matrix must keep a voxel step at least
// kMinScale long and at most 1/kMinScale (its singular values, bounded from the Frobenius norm
// of the 3x3 and its inverse): beyond that the double view setup loses more than half its
// digits (docs/scene.md, Ranges).
void check_scale(const dmat4& m, const std::string& where) {
  const dmat3 l(m);
  const double det = glm::determinant(l);
  double norm = 0.0, inv_norm = 0.0;
  if (std::isfinite(det) && det != 0.0) {
    const dmat3 inv = glm::inverse(l);
    for (int c = 0; c < 3; ++c) {
      norm = std::max(norm, glm::length(l[c]));
      inv_norm = std::max(inv_norm, glm::length(inv[c]));
    }
  }
  // The largest column is at most the largest singular value, so a column above 1/kMinScale
  // proves a step stretched beyond it; the inverse's largest column likewise proves the
  // smallest singular value below kMinScale.
  if (det == 0.0 || !std::isfinite(det) || norm > 1.0 / kMinScale || inv_norm > 1.0 / kMinScale)
    fail("SingularTransform",
         "{} scales a voxel step outside [{:g}, {:g}] (largest column {:.3g}, largest column of "
         "the inverse {:.3g}); the view setup needs a transform within that range "
         "(docs/scene.md, Ranges)",
         where, kMinScale, 1.0 / kMinScale, norm, inv_norm);
}

dvec3 to_vec3(const std::array<double, 3>& a) {
  return dvec3(a[0], a[1], a[2]);
}

// ---- memory estimate ------------------------------------------------------------------------

// Host memory a render of this scene needs at least: the volume's 16-bit words and two images
// of 5 doubles per pixel (the render and its copy written out). Refused when above the host's
// physical memory: such buffers cannot be allocated.
void check_memory(double voxels, double pixels, const std::string& what) {
  const double estimate = scene_memory_estimate(voxels, pixels);
  const double limit = scene_memory_limit();
  if (estimate > limit)
    fail("TooLarge",
         "{} needs at least {:.0f} bytes ({:.3g} GB: 2 bytes per voxel and 2 x 40 bytes per "
         "pixel), more than the host's memory limit of {:.0f} bytes (docs/scene.md, Ranges)",
         what, estimate, estimate * 1e-9, limit);
}

// ---- sections ---------------------------------------------------------------------------

// volume.code_offset: the native value coded as 0 (code = value - code_offset), instead of the
// reader's choice (docs/volumes.md, "Value coding"). Integer codings only (scale 1); every code
// must fit the voxel word.
void recode(Volume& v, MapReader& r) {
  const long long off = r.integer("code_offset", 0, -65536, 65535);
  if (v.mapping.scale != 1.0 || v.mapping.offset != std::floor(v.mapping.offset))
    fail("BadValue",
         "{}: a code offset applies to integer data coded one value per code; '{}' is coded as {}",
         r.at("code_offset"), v.source, v.mapping.description);
  const double lo = v.native_min - double(off), hi = v.native_max - double(off);
  const double top = double((1u << v.word_bits) - 1u);
  if (lo < 0 || hi > top)
    fail("ValueOutOfRange",
         "{} = {} codes the values {:g}..{:g} as {:g}..{:g}, outside the {}-bit voxel word "
         "(0..{:g})",
         r.at("code_offset"), off, v.native_min, v.native_max, lo, hi, v.word_bits, top);
  const long long shift = static_cast<long long>(v.mapping.offset) - off;  // code' - code
  for (auto& w : v.words) w = static_cast<uint16_t>(static_cast<long long>(w) + shift);
  v.mapping.offset = double(off);
  v.mapping.description = fmt::format("code = value {} {} ({}, volume.code_offset)",
                                      off > 0 ? '-' : '+', std::llabs(off), v.native_type);
  v.value_bits = v.word_bits == 8
                     ? 8
                     : std::max(1, static_cast<int>(std::bit_width(static_cast<uint32_t>(hi))));
}

std::shared_ptr<Volume> read_volume(MapReader r, const fs::path& base) {
  LoadOptions opt;
  opt.float_bits = static_cast<int>(r.integer("float_bits", 16, 8, 16));
  const int sources = r.has("file") + r.has("raw") + r.has("phantom");
  if (sources != 1) {
    // Named at the source key an override created, if one did, else at the first one given.
    std::string key = "file";  // none given: the section's own line
    for (const char* k : {"phantom", "raw", "file"})
      if (r.has(k)) key = k;
    for (const char* k : {"file", "raw", "phantom"})
      if (r.has(k) && r.overridden(k)) key = k;
    fail("BadValue", "{} needs exactly one of file, raw, phantom{}", r.here(key),
         sources == 0 ? " (it has none)" : "");
  }
  auto vol = std::make_shared<Volume>();
  if (r.has("file")) {
    *vol = load_volume(resolve(r.require<std::string>("file"), base), opt);
  } else if (r.has("raw")) {
    MapReader q = r.section("raw");
    RawSpec spec;
    if (!q.has("dims")) q.require<std::string>("dims");  // MissingKey
    const auto d = q.integers<3>("dims", {0, 0, 0}, 1, kMaxDim);
    for (int a = 0; a < 3; ++a) spec.dims[a] = static_cast<int>(d[a]);
    check_memory(double(d[0]) * double(d[1]) * double(d[2]), 0.0,
                 fmt::format("{}: volume.raw.dims [{}, {}, {}]", r.file(), d[0], d[1], d[2]));
    spec.type = q.require<std::string>("type");
    spec.big_endian = q.choice("endian", {"little", "big"}, "little") == "big";
    spec.header_bytes = static_cast<std::size_t>(q.integer("header_bytes", 0, 0, 1LL << 40));
    spec.spacing = to_vec3(q.numbers<3>("spacing", {1, 1, 1}, {1e-6, 1e6, "a voxel step in mm"}));
    spec.value_bits = static_cast<int>(q.integer("value_bits", 0, 0, 16));
    spec.mask = static_cast<uint32_t>(q.integer("mask", 0, 0, 0xffffffffLL));
    if (q.has("files")) {
      for (const auto& f : q.convert<std::vector<std::string>>("files", q.raw("files")))
        spec.files.push_back(resolve(f, base).string());
    } else {
      // pattern with {} replaced by first..last, e.g. "dir/quarter.{}" with first 1, last 93.
      const std::string pattern = q.require<std::string>("pattern");
      if (!q.has("first")) q.require<int>("first");
      if (!q.has("last")) q.require<int>("last");
      const long long first = q.integer("first", 0, 0, std::numeric_limits<int>::max());
      const long long last = q.integer("last", 0, 0, std::numeric_limits<int>::max());
      if (pattern.find("{}") == std::string::npos || last < first)
        fail("BadValue", "{}: volume.raw.pattern needs '{{}}' and first <= last", r.file());
      // One file holds the volume, or one file per z-slice: check the count before listing.
      const long long count = last - first + 1;
      if (count != 1 && count != spec.dims[2])
        fail("BadValue",
             "{}: volume.raw first {} .. last {} names {} files for {} z-slices (give one file, "
             "or one per slice)",
             r.file(), first, last, count, spec.dims[2]);
      for (long long i = first; i <= last; ++i) {
        std::string f = pattern;
        f.replace(f.find("{}"), 2, std::to_string(i));
        const fs::path found = resolve(f, base);
        if (!fs::exists(found))
          fail("FileNotFound",
               "{}: volume.raw.pattern file {} ('{}', number {} of {}) does not exist", r.file(),
               printable(f), printable(found.string()), i - first + 1, count);
        spec.files.push_back(found.string());
      }
    }
    q.finish();
    *vol = load_raw(spec, opt);
  } else {
    MapReader q = r.section("phantom");
    PhantomSpec spec;
    spec.kind =
        q.choice("kind", {"shepp-logan", "marschner-lobb", "sphere", "gaussians"}, "shepp-logan");
    const auto d = q.integers<3>("size", {128, 128, 128}, 2, kMaxDim);
    for (int a = 0; a < 3; ++a) spec.dims[a] = static_cast<int>(d[a]);
    check_memory(double(d[0]) * double(d[1]) * double(d[2]), 0.0,
                 fmt::format("{}: volume.phantom.size [{}, {}, {}]", r.file(), d[0], d[1], d[2]));
    spec.bits = static_cast<int>(q.integer("bits", 8, 8, 16));
    if (spec.bits != 8 && spec.bits != 16)
      fail("BadValue", "{} = {} is not a voxel word size (8 or 16)", q.at("bits"), spec.bits);
    spec.spacing = to_vec3(q.numbers<3>("spacing", {1, 1, 1}, {1e-6, 1e6, "a voxel step in mm"}));
    spec.radius = q.number("radius", spec.radius,
                           {0.0, 1.0, "a fraction of the half-extent (1 touches the faces)"});
    q.finish();
    *vol = make_phantom(spec);
  }
  if (r.has("code_offset")) recode(*vol, r);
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
    fail("BadValue", "{} must list 1 to 4 fields", top.at("fields"));
  std::vector<Field> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    MapReader f = top.child(list[i], fmt::format("fields[{}]", i));
    Field fd;
    fd.position = static_cast<int>(f.integer("position", 0, 0, 15));
    if (!f.has("bits")) f.require<int>("bits");
    fd.bits = static_cast<int>(f.integer("bits", 0, 1, 16));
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

// One field over a volume whose codes have bits above it: the field would keep the low bits
// of each code and alias values 2^(position+bits) apart onto the same table entries. Refused
// (several fields are a packing of the word, where the high bits are another field's).
void check_field_covers_codes(MapReader& top, const Volume& vol, const std::vector<Field>& fields) {
  if (fields.size() != 1) return;
  const Field& f = fields[0];
  const uint32_t top_code = vol.code_range()[1];
  if (f.position + f.bits >= 16 || (top_code >> (f.position + f.bits)) == 0) return;
  fail("FieldAliases",
       "{}: fields[0] (bits {}..{}) cannot hold the volume's codes up to {} ({}); values {} "
       "apart would share table entries. Widen the field (bits: {}) or recode the volume "
       "(volume.code_offset, docs/volumes.md)",
       top.at("fields"), f.position, f.position + f.bits - 1, top_code, vol.mapping.description,
       1u << (f.position + f.bits), static_cast<int>(std::bit_width(top_code)) - f.position);
}

Camera read_camera(MapReader r, const Volume& vol, const dmat4& correction) {
  Camera cam;
  const auto img = r.integers<2>("image", {512, 512}, 1, kMaxImage);
  cam.width = static_cast<int>(img[0]);
  cam.height = static_cast<int>(img[1]);
  check_memory(double(vol.voxel_count()), double(img[0]) * double(img[1]),
               fmt::format("{} = [{}, {}] with the {}x{}x{} volume", r.at("image"), img[0], img[1],
                           vol.dims[0], vol.dims[1], vol.dims[2]));
  auto depth = r.numbers<2>("depth_range", {0.0, 1.0}, {0.0, 1.0, "a viewport depth range"});
  if (!(depth[0] < depth[1]))
    fail("BadValue", "{} = [{}, {}] is empty (near must be below far)", r.at("depth_range"),
         depth[0], depth[1]);
  const Bounds b = volume_bounds(vol.dims, correction);
  const double zoom = r.number("zoom", 1.0, {1e-4, 1e4, "a magnification"});
  const double extent = r.number("extent", b.radius / zoom,
                                 {b.radius * 1e-4, b.radius * 1e4,
                                  "half the image side in world units, "
                                  "1e-4..1e4 times the volume's bounding radius"});

  const bool orbit = r.has("azimuth") || r.has("elevation") || r.has("roll");
  const bool look = r.has("look_at");
  // A conflict is named at the key an override set, if one did (else at the later helper).
  auto conflict_at = [&](std::initializer_list<const char*> keys, const char* fallback) {
    for (const char* k : keys)
      if (r.has(k) && r.overridden(k)) return r.at(k);
    return r.at(fallback);
  };
  if (orbit && look)
    fail("ConflictingKeys", "{}: use either azimuth/elevation/roll or look_at, not both",
         conflict_at({"look_at", "azimuth", "elevation", "roll"}, "look_at"));
  if ((orbit || look) && (r.has("model") || r.has("view")))
    fail("ConflictingKeys", "{}: model/view matrices conflict with the orbit or look_at helpers",
         conflict_at({"model", "view", "look_at", "azimuth", "elevation", "roll"},
                     r.has("model") ? "model" : "view"));

  double distance = 0.0;
  if (look) {
    MapReader la = r.section("look_at");
    LookAt l;
    const NumRange coord{-kMaxCoordinate, kMaxCoordinate, "a point in world units"};
    l.eye = to_vec3(la.numbers<3>("eye", {0, 0, 1}, coord));
    l.center = to_vec3(la.numbers<3>("center", {b.center.x, b.center.y, b.center.z}, coord));
    l.up = to_vec3(la.numbers<3>("up", {0, 1, 0}, coord));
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
    const NumRange turn{-360.0, 360.0, "degrees, one turn either way"};
    o.azimuth_deg = r.number("azimuth", 0.0, turn);
    o.elevation_deg = r.number("elevation", 0.0, turn);
    o.roll_deg = r.number("roll", 0.0, turn);
    cam.model = orbit_model(o, b);
    cam.projection = ortho_projection(extent, cam.width, cam.height, b.radius, 0.0);
  }
  if (r.has("model")) {
    cam.model = read_matrix(r, "model");
    check_scale(cam.model, r.at("model"));
  }
  if (r.has("view")) {
    cam.view = read_matrix(r, "view");
    check_scale(cam.view, r.at("view"));
  }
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
  for (int i = 0; i <= static_cast<int>(CombineOp::MulLast); ++i)
    if (name == combine_op_name(static_cast<CombineOp>(i))) return static_cast<CombineOp>(i);
  fail("BadValue", "{}: unknown combining opcode '{}' (docs/scene.md lists the 64)", file, name);
}

Classification read_classification(MapReader r, const Volume& vol, const std::vector<Field>& fields,
                                   const fs::path& base) {
  Classification c;
  c.order = r.choice("order", {"interpolate_first", "classify_first"}, "interpolate_first") ==
                    "classify_first"
                ? ClassifyOrder::ClassifyFirst
                : ClassifyOrder::InterpolateFirst;
  c.field = static_cast<int>(r.integer("field", 0, 0, 3));
  if (c.field < 0 || c.field >= static_cast<int>(fields.size()))
    fail("BadValue", "{}: classification.field = {} but {} field(s) are defined", r.file(), c.field,
         fields.size());
  c.opacity_weighted = r.get<bool>("opacity_weighted", false);
  c.table = read_table(r.section("table"), vol, fields[c.field], base);
  if (r.has("tables")) {
    YAML::Node list = r.raw("tables");
    if (!list.IsSequence() || list.size() > 3)
      fail("BadValue", "{} must list 1 to 3 more tables", r.at("tables"));
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader l = r.child(list[i], fmt::format("classification.tables[{}]", i));
      ClassLeaf leaf;
      leaf.field = static_cast<int>(l.integer("field", 0, 0, 3));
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
  c.gradient_field = static_cast<int>(r.integer("gradient_field", -1, -1, 3));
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
    const int size = static_cast<int>(t.integer("size", 4096, 2, 4096));
    const std::string domain = t.choice("domain", {"fraction", "native"}, "fraction");
    if (domain == "native" && (f.position != 0 || f.bits != vol.value_bits))
      fail("BadValue",
           "{}: classification.table.domain native needs a field covering the whole "
           "value (position 0, {} bits)",
           t.file(), vol.value_bits);
    YAML::Node pts = t.raw("points");
    if (!pts.IsSequence() || pts.size() == 0)
      fail("BadValue", "{} must be a list of [x, r, g, b, a]", t.at("points"));
    std::vector<ControlPoint> cps;
    const double maxcode = std::ldexp(1.0, f.bits) - 1.0;
    for (const auto& p : pts) {
      auto v = t.convert<std::vector<double>>("points", p);
      if (v.size() != 5) fail("BadValue", "{}: need [x, r, g, b, a]", t.at("points", p));
      // x is checked below (fraction) or against the field's native range; colour and
      // opacity are fractions.
      for (std::size_t k = domain == "native" ? 1 : 0; k < 5; ++k)
        t.ranged("points", p[k], {0.0, 1.0, "x (fraction domain), colour and opacity are 0..1"});
      double x = v[0];
      if (domain == "native") {
        x = (x - vol.mapping.offset) / vol.mapping.scale / maxcode;
        if (x < 0.0 || x > 1.0)
          fail("BadValue", "{}: native value {} is outside the field's range [{}, {}]",
               t.at("points", p), v[0], vol.mapping.to_native(0), vol.mapping.to_native(maxcode));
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
  g.full_scale = r.number("full_scale", 1.0,
                          {1e-9, 1e9, "a gradient magnitude in world units per voxel step"});
  if (r.has("table")) g.table = r.convert<std::vector<double>>("table", r.raw("table"));
  r.finish();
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
    const auto v = r.numbers<2>(key, {0, 1},
                                {0.0, std::string_view(key) == "gradient_magnitude" ? 1e9 : 1.0,
                                 "alphas are 0..1; a gradient magnitude is >= 0"});
    out = {true, v[0], v[1]};
    if (!(v[0] <= v[1]))
      fail("BadValue", "{}: filters.{} = [{}, {}] is empty", r.file(), key, v[0], v[1]);
  };
  range("gradient_magnitude", f.gradient_magnitude);
  range("sample_alpha", f.sample_alpha);
  range("accumulated_alpha", f.accumulated_alpha);
  const std::string face = r.choice("face", {"off", "front", "back"}, "off");
  f.face = face == "front"  ? FaceFilter::Front
           : face == "back" ? FaceFilter::Back
                            : FaceFilter::Off;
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
      MapReader l = r.child(list[i], fmt::format("shading.lights[{}]", i));
      Light light;
      light.direction = to_vec3(
          l.numbers<3>("direction", {0, 0, 1}, {-1e6, 1e6, "a direction, normalised on load"}));
      light.intensity = l.number("intensity", 1.0, {0.0, 15.0, kIntensityWhy});
      l.finish();
      if (glm::length(light.direction) == 0.0)
        fail("BadValue", "{}: shading.lights[{}].direction is zero", r.file(), i);
      light.direction = unit_direction(light.direction);
      s.lights.push_back(light);
    }
  } else {
    s.lights.push_back({glm::normalize(dvec3(-0.4, 0.5, 1.0)), 1.0});
  }
  if (r.has("material")) {
    MapReader m = r.section("material");
    const NumRange coef{0.0, 15.0, kCoefficientWhy};
    s.material.emissive = m.number("emissive", s.material.emissive, coef);
    s.material.diffuse = m.number("diffuse", s.material.diffuse, coef);
    s.material.specular = m.number("specular", s.material.specular, coef);
    s.material.exponent = m.number("exponent", s.material.exponent, {1.0, 4096.0, kExponentWhy});
    s.material.specular_color =
        to_vec3(m.numbers<3>("specular_color", {1, 1, 1}, {0.0, 1.0, kColourWhy}));
    m.finish();
  }
  r.finish();
  return s;
}

}  // namespace

dvec3 unit_direction(const dvec3& d) {
  const double n2 = glm::dot(d, d);
  return std::fabs(n2 - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon() ? d
                                                                             : glm::normalize(d);
}

std::string combine_op_name(CombineOp op) {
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
  const int i = static_cast<int>(op);
  if (i < 32) return fixed[i];
  // mul{k}_{a|1a}_{b|1b} and one_minus_mul{k}_..., k = 1, 2, 4, 8
  const int m = i - 32;
  return fmt::format("{}mul{}_{}_{}", (m & 4) ? "one_minus_" : "", 1 << (m >> 3),
                     (m & 2) ? "1a" : "a", (m & 1) ? "1b" : "b");
}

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
    case BlendMode::None:
      return "none";
    case BlendMode::Replace:
      return "replace";
  }
  return "?";
}

std::vector<uint32_t> depth_codes_of(const std::vector<double>& depth, int width,
                                     const std::string& what) {
  std::vector<uint32_t> codes(depth.size());
  const std::size_t w = static_cast<std::size_t>(std::max(width, 1));
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const double v = depth[i];
    if (!(v >= 0.0 && v <= 1.0))
      fail("ValueOutOfRange",
           "{}: depth {} at pixel ({}, {}) is outside [0, 1] (the viewport depth range)", what, v,
           i % w, i / w);
    codes[i] = static_cast<uint32_t>(std::nearbyint(v * kMaxDepthCode));
  }
  return codes;
}

const std::vector<double>& checked_colour_layer(const std::vector<double>& rgba, int width,
                                                const std::string& what) {
  const std::size_t w = static_cast<std::size_t>(std::max(width, 1));
  for (std::size_t i = 0; i < rgba.size(); ++i)
    if (!(rgba[i] >= 0.0 && rgba[i] <= 1.0))
      fail("ValueOutOfRange", "{}: channel {} of pixel ({}, {}) is {}, outside [0, 1]", what,
           "RGBA"[i % 4], (i / 4) % w, (i / 4) / w, rgba[i]);
  return rgba;
}

void check_depth_needs(const Scene& s, const std::string& where) {
  const bool termination = s.depth.buffer[0].write == DepthWrite::Termination ||
                           s.depth.buffer[1].write == DepthWrite::Termination;
  if ((termination || !s.depth.colour_in.empty() || !s.depth.colour_back.empty()) &&
      s.blend.mode != BlendMode::FrontToBack)
    fail("DepthNeedsFrontToBack",
         "{}: colour layers (colour_in, colour_back) and depth writes 'termination' need blend "
         "mode front_to_back",
         where);
}

const std::vector<std::string>& last_blend_names() {
  static const std::vector<std::string> names = {"front_to_back", "front_to_back_unweighted",
                                                 "back_to_front", "back_to_front_unweighted",
                                                 "replace",       "none"};
  return names;
}

std::string to_string(LastBlend m) {
  const auto i = static_cast<std::size_t>(m);
  return i < last_blend_names().size() ? last_blend_names()[i] : "?";
}

namespace {

// The scene document with the overrides applied.
YAML::Node scene_root(const std::string& text, const std::string& source,
                      const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail("MalformedFile", "{}: line {}: {}", source, e.mark.line + 1, printable(e.msg));
  }
  if (!root.IsDefined() || root.IsNull()) fail("MalformedFile", "{}: empty scene file", source);
  if (!root.IsMap()) fail("MalformedFile", "{}: a scene file is a mapping of sections", source);
  for (const auto& o : overrides) apply_override(root, o);
  return root;
}

std::shared_ptr<Volume> read_scene_volume(MapReader& top, const fs::path& base) {
  if (!top.has("volume"))
    fail("MissingKey",
         "{}: the scene has no 'volume' section (it needs one of volume.file, volume.raw, "
         "volume.phantom; docs/scene.md)",
         top.file());
  return read_volume(top.section("volume"), base);
}

// ---- depth buffers and colour layers (docs/scene.md, "Depth buffers") --------------------

// An EXR layer of the image's size (ImageSizeMismatch otherwise); `key` names it in messages.
Image read_layer(MapReader& m, const std::string& key, const fs::path& base, const Camera& cam,
                 bool need_depth) {
  const std::string file = m.require<std::string>(key);
  Image img = read_exr(resolve(file, base), need_depth);
  if (img.width != cam.width || img.height != cam.height)
    fail("ImageSizeMismatch", "{}: {} is {}x{} pixels; the image is {}x{} (camera.image)",
         m.at(key), file, img.width, img.height, cam.width, cam.height);
  return img;
}

// One depth buffer: test, its content (clear code, or file: the Z channel of an EXR, depth
// D in [0, 1] → code round(D·(2^24 − 1))), write filter.
DepthBuffer read_depth_buffer(MapReader b, const fs::path& base, const Camera& cam) {
  DepthBuffer d;
  const std::string t = b.choice(
      "test",
      {"never", "less", "less_equal", "equal", "greater_equal", "greater", "not_equal", "always"},
      "always");
  d.test = t == "never"           ? DepthTest::Never
           : t == "less"          ? DepthTest::Less
           : t == "less_equal"    ? DepthTest::LessEqual
           : t == "equal"         ? DepthTest::Equal
           : t == "greater_equal" ? DepthTest::GreaterEqual
           : t == "greater"       ? DepthTest::Greater
           : t == "not_equal"     ? DepthTest::NotEqual
                                  : DepthTest::Always;
  if (b.has("file") && b.has("clear"))
    fail("ConflictingKeys", "{}: a depth buffer takes 'file' or 'clear', not both", b.at("file"));
  d.clear = static_cast<uint32_t>(b.integer("clear", kMaxDepthCode, 0, kMaxDepthCode));
  if (b.has("file")) {
    const Image img = read_layer(b, "file", base, cam, true);
    d.codes = depth_codes_of(img.depth, img.width, b.at("file"));
  }
  const std::string w = b.choice("write", {"none", "first_hit", "termination"}, "none");
  d.write = w == "first_hit"     ? DepthWrite::FirstHit
            : w == "termination" ? DepthWrite::Termination
                                 : DepthWrite::None;
  b.finish();
  return d;
}

// A colour layer: the R, G, B, A channels of an EXR (premultiplied, each in [0, 1]).
std::vector<double> read_colour_layer(MapReader& top, const std::string& key, const fs::path& base,
                                      const Camera& cam) {
  const Image img = read_layer(top, key, base, cam, false);
  return checked_colour_layer(img.rgba, img.width, top.at(key));
}

void read_depth(MapReader& top, const fs::path& base, Scene& s) {
  if (top.has("depth_buffers")) {
    MapReader d = top.section("depth_buffers");
    for (int k = 0; k < 2; ++k) {
      const std::string key = k == 0 ? "d0" : "d1";
      if (d.has(key)) s.depth.buffer[k] = read_depth_buffer(d.section(key), base, s.camera);
    }
    const std::string c = d.choice("combine", {"all", "and", "or", "xor"}, "and");
    s.depth.combine = c == "all"   ? DepthCombine::All
                      : c == "or"  ? DepthCombine::Or
                      : c == "xor" ? DepthCombine::Xor
                                   : DepthCombine::And;
    d.finish();
  }
  if (top.has("colour_in")) s.depth.colour_in = read_colour_layer(top, "colour_in", base, s.camera);
  if (top.has("colour_back"))
    s.depth.colour_back = read_colour_layer(top, "colour_back", base, s.camera);
  // The last blend (docs/scene.md "Last blend"); without colour_back it has nothing to combine.
  const std::vector<std::string>& lb = last_blend_names();
  const std::string m = top.choice("last_blend", lb, lb[0]);
  s.depth.last_blend = static_cast<LastBlend>(std::find(lb.begin(), lb.end(), m) - lb.begin());
  check_depth_needs(s, top.file());
}

std::string text_of(const fs::path& file) {
  std::ifstream in(file);
  if (!in) fail("MissingFile", "cannot open scene file '{}'", file.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

namespace {

// ---- embedded polygons (docs/geometry.md, docs/scene.md "Geometry") --------------------------

// A mesh or layer file, relative to the scene file's folder (or absolute); refused by name
// when it is not there or not of one of the `extensions`.
std::string geometry_file(MapReader& r, const std::string& key, const fs::path& base,
                          const std::vector<std::string>& extensions) {
  const fs::path name(r.require<std::string>(key));
  const fs::path p = name.is_absolute() ? name : (base.empty() ? fs::path(".") : base) / name;
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end())
    fail("UnsupportedFormat", "{} = '{}': the file must end in {}", r.at(key), name.string(),
         fmt::join(extensions, " or "));
  std::error_code ec;
  if (!fs::is_regular_file(p, ec))
    fail("FileNotFound", "{} = '{}': no such file (looked for {}; relative to the scene file)",
         r.at(key), name.string(), p.string());
  return p.string();
}

// active_subvolume: {lo: [x, y, z], hi: [x, y, z]}, inclusive voxel indices of the volume,
// each lo[a] <= hi[a] <= size[a] - 1 (the chip's SUBVOL_BASE and SUBVOL_SIZE registers hold
// any such box: docs/command-stream.md).
void read_active_subvolume(MapReader a, const Volume& vol, Scene& s) {
  s.active.enabled = true;
  for (const char* key : {"lo", "hi"}) {
    if (!a.has(key))
      fail("BadValue", "{}: active_subvolume.{} is missing ([x, y, z] voxel indices, 0..size-1)",
           a.here(key), key);
    const YAML::Node n = a.raw(key);
    if (!n.IsSequence() || n.size() != 3)
      fail("BadValue", "{}: active_subvolume.{} must be a list of 3 voxel indices [x, y, z]",
           a.at(key), key);
    const bool is_lo = key[0] == 'l';
    for (std::size_t i = 0; i < 3; ++i) {
      const long long lo = is_lo ? 0 : s.active.lo[i];
      const long long v = a.ranged_integer(
          key, n[i], lo, vol.dims[i] - 1);  // hi: lo..size-1 (an empty or reversed box fails)
      (is_lo ? s.active.lo : s.active.hi)[i] = static_cast<int>(v);
    }
  }
  a.finish();
}

void read_geometry(MapReader& top, const fs::path& base, Scene& s) {
  Geometry& g = s.geometry;
  if (top.has("geometry") && top.has("geometry_layers"))
    fail("ConflictingKeys", "{}: give meshes (geometry) or layer files (geometry_layers), not both",
         top.at("geometry_layers"));
  // The multi-pass driver sets the depth buffers and colour layers of every pass itself.
  for (const char* key : {"depth_buffers", "colour_in", "colour_back", "last_blend"})
    if ((top.has("geometry") || top.has("geometry_layers")) && top.has(key))
      fail("ConflictingKeys",
           "{}: embedded geometry sets the depth buffers and colour layers of each pass "
           "(docs/geometry.md); a scene with geometry may not give '{}'",
           top.at(key), key);
  if (top.has("geometry")) {
    const YAML::Node list = top.raw("geometry");
    if (!list.IsSequence() || list.size() == 0 || list.size() > 256)
      fail("BadValue", "{} must list 1 to 256 meshes", top.at("geometry"));
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader q = top.child(list[i], fmt::format("geometry[{}]", i));
      GeometryMesh m;
      m.file = geometry_file(q, "mesh", base, {".obj", ".ply"});
      if (q.has("model")) {
        m.model = read_matrix(q, "model");
        if (!all_finite(m.model))
          fail("NonFiniteMatrix", "{} has a non-finite entry", q.at("model"));
        check_scale(m.model, q.at("model"));
      }
      if (q.choice("frame", {"object", "voxel"}, "object") == "voxel")
        m.model = s.correction * m.model;
      if (q.has("material")) {
        MapReader mat = q.section("material");
        m.colour = to_vec3(mat.numbers<3>("colour", {1.0, 1.0, 1.0}, {0.0, 1.0, kColourWhy}));
        m.opacity = mat.number("opacity", 1.0, {0.0, 1.0, "an opacity (1 = opaque)"});
        mat.finish();
      }
      q.finish();
      g.meshes.push_back(m);
    }
  }
  if (top.has("geometry_layers")) {
    const YAML::Node list = top.raw("geometry_layers");
    if (!list.IsSequence() || list.size() == 0 || list.size() > 64)
      fail("BadValue", "{} must list 1 to 64 layers", top.at("geometry_layers"));
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader q = top.child(list[i], fmt::format("geometry_layers[{}]", i));
      g.layer_files.push_back(geometry_file(q, "exr", base, {".exr"}));
      q.finish();
    }
  }
  g.max_layers = static_cast<int>(top.integer("max_layers", 8, 1, 64));
}

}  // namespace

namespace {

// parse_scene, over the volume section (`given` empty) or over a volume given by the caller.
Scene parse_scene_text(const std::string& text, const std::string& source, const fs::path& base,
                       const std::vector<std::string>& overrides,
                       std::shared_ptr<const Volume> given) {
  YAML::Node root = scene_root(text, source, overrides);
  const auto ov = std::make_shared<const std::vector<std::string>>(overrides);

  MapReader top(root, source, "", ov);
  Scene s;
  s.source = source;
  s.name = top.get<std::string>("name", fs::path(source).parent_path().filename().string());
  top.get<std::string>("description", "");
  s.hash = fnv1a_hex(YAML::Dump(root));

  if (given) {
    if (top.has("volume"))
      fail("ConflictingKeys",
           "{}: the volume is given by the caller, so the text may not have a 'volume' section",
           top.at("volume"));
    s.volume = std::move(given);
  } else {
    s.volume = read_scene_volume(top, base);
  }
  const Volume& vol = *s.volume;
  s.fields = read_fields(top, vol);
  check_field_covers_codes(top, vol, s.fields);

  s.correction = vol.correction;
  if (top.has("correction")) {
    YAML::Node n = top.raw("correction");
    if (!(n.IsScalar() && n.Scalar() == "file")) {
      MapReader tmp(root, source, "", ov);
      s.correction = read_matrix(tmp, "correction");
      check_scale(s.correction, tmp.at("correction"));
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
    const std::string mode = b.choice(
        "mode",
        {"front_to_back", "back_to_front", "mip", "minip", "sum_and_count", "none", "replace"},
        "front_to_back");
    s.blend.mode = mode == "back_to_front"   ? BlendMode::BackToFront
                   : mode == "mip"           ? BlendMode::Mip
                   : mode == "minip"         ? BlendMode::MinIp
                   : mode == "sum_and_count" ? BlendMode::SumAndCount
                   : mode == "none"          ? BlendMode::None
                   : mode == "replace"       ? BlendMode::Replace
                                             : BlendMode::FrontToBack;
    s.blend.opacity_weighted = b.get<bool>("opacity_weighted", true);
    const std::string ch = b.choice("channel", {"r", "g", "b", "a"}, "a");
    s.blend.extremum_channel = ch == "r" ? 0 : ch == "g" ? 1 : ch == "b" ? 2 : 3;
    b.finish();
  }
  if (top.has("early_ray_termination")) {
    MapReader e = top.section("early_ray_termination");
    s.ert.enabled = e.get<bool>("enabled", true);
    s.ert.threshold = e.number("threshold", 0.95, {0.0, 1.0, "an accumulated opacity"});
    e.finish();
    if (s.ert.enabled && s.blend.mode != BlendMode::FrontToBack)
      fail("ErtNeedsFrontToBack", "{}: early ray termination needs blend mode front_to_back",
           source);
  }
  if (top.has("opacity_correction")) {
    MapReader o = top.section("opacity_correction");
    s.opacity_correction.enabled = o.get<bool>("enabled", true);
    s.opacity_correction.reference_spacing = o.number(
        "reference_spacing", 0.0, {0.0, 1e6, "a sample spacing in world units (0 = automatic)"});
    o.finish();
  }
  s.z_sampling = top.get<double>("z_sampling", 1.0);
  if (!(s.z_sampling >= 0.5 && s.z_sampling <= 8.0))
    fail("BadSamplingFactor", "{}: z_sampling = {} (the chip samples 0.5 to 8 per voxel step)",
         source, s.z_sampling);
  if (top.has("crop")) {
    MapReader c = top.section("crop");
    s.crop.enabled = c.get<bool>("enabled", true);
    // Voxel positions; a bound up to one volume beyond either side is accepted (it crops
    // nothing more than the grid's edge would).
    const double span = double(*std::max_element(vol.dims.begin(), vol.dims.end()));
    const NumRange pos{-span, 2.0 * span, "voxel coordinates, within one volume size of the grid"};
    s.crop.lo = to_vec3(c.numbers<3>("lo", {0, 0, 0}, pos));
    s.crop.hi =
        to_vec3(c.numbers<3>("hi", {vol.dims[0] - 1.0, vol.dims[1] - 1.0, vol.dims[2] - 1.0}, pos));
    // The preset sets the logic; `custom` takes it from the keys below (docs/scene.md, "Crop").
    const std::string preset = c.choice("preset",
                                        {"sub_volume", "cross", "fence", "inverted_sub_volume",
                                         "inverted_cross", "inverted_fence", "custom"},
                                        "sub_volume");
    auto op = [&](const char* key, const char* fallback) {
      return c.choice(key, {"and", "or"}, fallback) == "and" ? CropOp::And : CropOp::Or;
    };
    if (preset == "custom") {
      s.crop.pair = op("pair", "and");
      s.crop.combine = op("combine", "and");
      for (int a = 0; a < 3; ++a)
        s.crop.invert[a] = c.get<bool>(std::string("invert_") + "xyz"[a], false);
      s.crop.invert_output = c.get<bool>("invert_output", false);
    } else {
      for (const char* k : {"pair", "combine", "invert_x", "invert_y", "invert_z", "invert_output"})
        if (c.has(k))
          fail("BadValue", "{}: crop.{} is read only with crop.preset custom (preset is {})",
               c.at(k), k, preset);
      const std::string base = preset.starts_with("inverted_") ? preset.substr(9) : preset;
      s.crop.pair = base == "fence" ? CropOp::Or : CropOp::And;
      s.crop.combine = base == "sub_volume" ? CropOp::And : CropOp::Or;
      s.crop.invert_output = preset != base;
    }
    c.finish();
    for (int a = 0; a < 3; ++a)
      if (s.crop.lo[a] > s.crop.hi[a])
        fail("BadValue", "{}: crop.lo[{}] > crop.hi[{}] (empty crop box)", source, a, a);
  }
  if (top.has("cut_planes")) {
    YAML::Node list = top.raw("cut_planes");
    if (!list.IsSequence()) fail("BadValue", "{}: cut_planes must be a list", top.at("cut_planes"));
    if (list.size() > std::size_t(kMaxCutPlanes))
      fail("TooManyCutPlanes", "{}: {} cut planes; the chip has {} (cut_planes: 0..{} entries)",
           top.at("cut_planes"), list.size(), kMaxCutPlanes, kMaxCutPlanes);
    const double span = double(*std::max_element(vol.dims.begin(), vol.dims.end()));
    for (std::size_t i = 0; i < list.size(); ++i) {
      MapReader q = top.child(list[i], fmt::format("cut_planes[{}]", i));
      const auto e =
          q.numbers<4>("plane", {0, 0, 1, 0}, {-1e6, 1e6, "plane coefficients a, b, c, d"});
      CutPlane cp;
      const dvec3 n(e[0], e[1], e[2]);
      const double len = glm::length(n);
      if (!(len > 0.0))
        fail("BadValue", "{}: cut_planes[{}].plane has a zero normal (a, b, c)", q.at("plane"), i);
      cp.plane = dvec4(e[0], e[1], e[2], e[3]);
      // |d| is the plane's distance from the origin: within 3 volume sizes of it, the plane
      // can meet the grid (distance registers, docs/datapath.md "Cut planes").
      if (!(std::abs(cp.d()) <= 3.0 * span))
        fail("BadValue",
             "{}: cut_planes[{}]: the plane's distance from the origin {} voxels is outside "
             "[-{}, {}] (3 volume sizes)",
             q.at("plane"), i, cp.d(), 3.0 * span, 3.0 * span);
      cp.thickness = q.number("thickness", 1.0, {0.0, 2.0 * span, "voxels, 0..2 volume sizes"});
      cp.falloff = q.number("falloff", 0.0, {0.0, 255.0, "voxels, 0..255 (the falloff register)"});
      if (cp.falloff > 0.0 && cp.falloff < 1.0 / 256.0)
        fail("BadValue", "{}: cut_planes[{}].falloff = {}: 0, or 1/256..255 voxels",
             q.at("falloff"), i, cp.falloff);
      cp.keep_inside = q.choice("keep", {"inside", "outside"}, "inside") == "inside";
      q.finish();
      s.cut_planes.push_back(cp);
    }
  }
  s.depth_output =
      top.choice("depth_output", {"first_nonzero", "termination"}, "first_nonzero") == "termination"
          ? DepthOutput::Termination
          : DepthOutput::FirstNonZero;
  read_depth(top, base, s);
  s.gradient_filter = top.choice("gradient_filter", {"central", "forward"}, "central") == "forward"
                          ? GradientFilter::ForwardDifference
                          : GradientFilter::CentralDifference;
  if (top.has("border")) {
    MapReader b = top.section("border");
    s.border.mode = b.choice("mode", {"value", "edge"}, "value") == "edge" ? BorderMode::Edge
                                                                           : BorderMode::Value;
    s.border.value = static_cast<uint32_t>(
        b.integer("value", 0, 0, (1ll << vol.word_bits) - 1));  // a voxel word of this volume
    b.finish();
  }
  if (top.has("active_subvolume")) read_active_subvolume(top.section("active_subvolume"), vol, s);
  read_geometry(top, base, s);
  top.finish();
  return s;
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& source, const fs::path& base,
                  const std::vector<std::string>& overrides) {
  return parse_scene_text(text, source, base, overrides, nullptr);
}

Scene parse_scene_over(const std::string& text, const std::string& source, const fs::path& base_dir,
                       std::shared_ptr<const Volume> volume) {
  if (!volume) fail("NoVolume", "{}: no volume given", source);
  volume->validate();
  return parse_scene_text(text, source, base_dir, {}, std::move(volume));
}

Scene load_scene(const fs::path& file, const std::vector<std::string>& overrides) {
  return parse_scene(text_of(file), file.string(), file.parent_path(), overrides);
}

SceneVolume parse_scene_volume(const std::string& text, const std::string& source,
                               const fs::path& base, const std::vector<std::string>& overrides) {
  YAML::Node root = scene_root(text, source, overrides);
  const auto ov = std::make_shared<const std::vector<std::string>>(overrides);
  MapReader top(root, source, "", ov);
  SceneVolume sv;
  sv.volume = read_scene_volume(top, base);
  const YAML::Node vol = root["volume"];  // a mapping with exactly one source (read above)
  for (const char* k : {"file", "raw", "phantom"})
    if (vol[k]) sv.source_key = k;
  sv.fields_given = top.has("fields");
  sv.fields = read_fields(top, *sv.volume);
  if (top.has("correction")) {
    YAML::Node n = top.raw("correction");
    if (!(n.IsScalar() && n.Scalar() == "file")) {
      sv.correction = read_matrix(top, "correction");
      check_scale(*sv.correction, top.at("correction"));
      if (!all_finite(*sv.correction))
        fail("NonFiniteMatrix", "{}: correction matrix has a non-finite entry", source);
    }
  }
  return sv;
}

SceneVolume load_scene_volume(const fs::path& file, const std::vector<std::string>& overrides) {
  return parse_scene_volume(text_of(file), file.string(), file.parent_path(), overrides);
}

std::string describe_fields(const std::vector<Field>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const Field& f = fields[i];
    out += fmt::format(
        "{}{}: bits {}..{} ({} bits), {}", i ? "; " : "", i, f.position, f.position + f.bits - 1,
        f.bits,
        f.format == FieldFormat::UnsignedInteger ? "unsigned_integer" : "unsigned_fraction");
  }
  return out;
}

namespace {
double memory_limit_override = 0;  // bytes; 0 = the default
}  // namespace

double scene_memory_estimate(double voxels, double pixels) {
  return 2.0 * voxels + 2.0 * 40.0 * pixels;
}

double scene_memory_limit() {
  if (memory_limit_override > 0) return memory_limit_override;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 8.0 * (1ull << 30);  // unknown: 16 GiB machine
  return 0.5 * double(pages) * double(page);
}

void set_scene_memory_limit(double bytes) {
  if (!(bytes >= 0) || !std::isfinite(bytes))
    fail("BadValue", "memory limit {} bytes must be a finite number >= 0", bytes);
  memory_limit_override = bytes;
}

double parse_memory_size(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  double unit = 1;
  if (used > 0 && used + 1 == text.size()) {
    switch (text.back()) {
      case 'K':
      case 'k':
        unit = 1024.0;
        break;
      case 'M':
      case 'm':
        unit = 1024.0 * 1024;
        break;
      case 'G':
      case 'g':
        unit = 1024.0 * 1024 * 1024;
        break;
      case 'T':
      case 't':
        unit = 1024.0 * 1024 * 1024 * 1024;
        break;
      default:
        used = 0;
    }
    if (used > 0) ++used;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v * unit) || v <= 0)
    fail("BadValue", "{} '{}' is not a positive size (bytes, or a number with K, M, G or T)", what,
         printable(text));
  return v * unit;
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
  std::string values =
      v.mapping.description == "identity" ? "" : "\nvalues: " + v.mapping.description;
  for (std::size_t i = 0; i < s.fields.size(); ++i) {
    const Field& f = s.fields[i];
    values += fmt::format("\nfield {}: bits {}..{} of the {}-bit word ({} bits{})", i, f.position,
                          f.position + f.bits - 1, v.word_bits, f.bits,
                          int(i) == s.classification.field ? ", classified" : "");
  }
  return fmt::format(
      "scene '{}' ({}): volume {}x{}x{} {} from {}, image {}x{}, blend {}, {}, {} table, "
      "z sampling {}{}",
      s.name, s.source, v.dims[0], v.dims[1], v.dims[2], v.native_type, v.source, s.camera.width,
      s.camera.height, to_string(s.blend.mode), s.shading.enabled ? "shaded" : "unshaded",
      s.classification.table.size(), s.z_sampling, values);
}

}  // namespace vpsim
