// Legacy VTK reader (.vtk): DATASET STRUCTURED_POINTS, BINARY (big-endian) or ASCII; reads
// DIMENSIONS, SPACING / ASPECT_RATIO, ORIGIN, POINT_DATA and the first SCALARS array (arrays
// after it, e.g. VECTORS, are ignored; VECTORS/NORMALS before it are skipped).
#include <cmath>
#include <cstring>
#include <map>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

struct Cursor {
  const std::vector<uint8_t>& buf;
  const std::string& source;
  std::size_t pos = 0;
  bool at_end() const { return pos >= buf.size(); }
  // Lines are at most 256 characters in the format; longer than 64 KiB is refused (a binary
  // file without newlines would otherwise be copied whole as one line).
  std::string line() {
    constexpr std::size_t kMaxLine = 65536;
    std::size_t e = pos;
    while (e < buf.size() && buf[e] != '\n') ++e;
    if (e - pos > kMaxLine)
      fail("MalformedFile", "{}: header line at byte {} is {} bytes long (at most {})", source, pos,
           e - pos, kMaxLine);
    std::string s(reinterpret_cast<const char*>(buf.data()) + pos, e - pos);
    pos = e < buf.size() ? e + 1 : e;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return s;
  }
  std::string token() {
    while (pos < buf.size() && std::isspace(buf[pos])) ++pos;
    std::size_t e = pos;
    while (e < buf.size() && !std::isspace(buf[e])) ++e;
    std::string s(reinterpret_cast<const char*>(buf.data()) + pos, e - pos);
    pos = e;
    return s;
  }
  std::string need_token(const char* what) {
    std::string t = token();
    if (t.empty()) fail("TruncatedFile", "{}: header ends before {}", source, what);
    return t;
  }
  double number(const char* what) {
    const std::string t = need_token(what);
    double v;
    if (!parse_double(t, v))
      fail("MalformedFile", "{}: {}: '{}' is not a number", source, what, excerpt(t));
    return v;
  }
  long long integer(const char* what) {
    const std::string t = need_token(what);
    long long v;
    if (!parse_ll(t, v))
      fail("MalformedFile", "{}: {}: '{}' is not an integer", source, what, excerpt(t));
    return v;
  }
  void skip_line_end() {  // binary data starts after the newline ending the keyword line
    while (pos < buf.size() && buf[pos] != '\n') ++pos;
    if (pos < buf.size()) ++pos;
  }
};

bool legacy_type(const std::string& t, Scalar& out) {
  static const std::map<std::string, Scalar> table = {
      {"unsigned_char", Scalar::u8}, {"char", Scalar::i8},
      {"signed_char", Scalar::i8},   {"unsigned_short", Scalar::u16},
      {"short", Scalar::i16},        {"unsigned_int", Scalar::u32},
      {"int", Scalar::i32},          {"float", Scalar::f32},
      {"double", Scalar::f64}};
  auto it = table.find(lower(t));
  if (it == table.end()) return false;
  out = it->second;
  return true;
}

}  // namespace

Volume load_vtk_legacy(const fs::path& file, const LoadOptions& options) {
  const std::string source = file.string();
  const std::vector<uint8_t> buf = read_file(file);
  Cursor c{buf, source};
  const std::string magic = c.line();
  if (magic.rfind("# vtk DataFile Version", 0) != 0)
    fail("MalformedFile", "{}: missing '# vtk DataFile Version' line", source);
  const std::string title = c.line();
  const std::string mode = lower(c.need_token("ASCII or BINARY"));  // blank lines may precede it
  if (mode != "binary" && mode != "ascii")
    fail("MalformedFile", "{}: third line '{}' (ASCII or BINARY)", source, excerpt(mode));
  const bool binary = mode == "binary";
  if (lower(c.need_token("DATASET")) != "dataset")
    fail("MalformedFile", "{}: expected DATASET", source);
  const std::string kind = c.need_token("dataset type");
  if (lower(kind) != "structured_points")
    fail("UnsupportedFormat", "{}: DATASET {} (only STRUCTURED_POINTS)", source, excerpt(kind));

  std::array<long long, 3> d{0, 0, 0};
  bool have_dims = false;
  dvec3 spacing(1.0), origin(0.0);
  long long npoints = -1;
  while (npoints < 0) {
    const std::string key = lower(c.token());
    if (key.empty()) fail("TruncatedFile", "{}: no POINT_DATA section", source);
    if (key == "dimensions") {
      for (int a = 0; a < 3; ++a) d[a] = c.integer("DIMENSIONS");
      have_dims = true;
    } else if (key == "spacing" || key == "aspect_ratio") {
      for (int a = 0; a < 3; ++a) spacing[a] = c.number("SPACING");
    } else if (key == "origin") {
      for (int a = 0; a < 3; ++a) origin[a] = c.number("ORIGIN");
    } else if (key == "point_data") {
      npoints = c.integer("POINT_DATA");
      if (npoints < 0) fail("MalformedFile", "{}: POINT_DATA {} is negative", source, npoints);
    } else {
      fail("UnsupportedFormat", "{}: keyword '{}' before POINT_DATA not supported", source,
           excerpt(key));
    }
  }
  if (!have_dims) fail("MalformedFile", "{}: no DIMENSIONS", source);
  const std::size_t n = checked_voxel_count(d, source);
  if (static_cast<std::size_t>(npoints) != n)
    fail("MalformedFile", "{}: POINT_DATA {} but DIMENSIONS give {} points", source, npoints, n);
  for (int a = 0; a < 3; ++a)
    if (!(spacing[a] > 0) || !std::isfinite(spacing[a]))
      fail("MalformedFile", "{}: spacing {} is {} (must be positive)", source, "xyz"[a],
           spacing[a]);
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(origin[a]))
      fail("MalformedFile", "{}: origin {} is {} (must be finite)", source, "xyz"[a], origin[a]);

  std::string name;
  Scalar type = Scalar::u8;
  while (true) {
    const std::string key = lower(c.token());
    if (key.empty()) fail("MalformedFile", "{}: POINT_DATA holds no SCALARS", source);
    if (key == "scalars") {
      name = c.need_token("SCALARS name");
      const std::string t = c.need_token("SCALARS type");
      if (!legacy_type(t, type))
        fail("UnsupportedType", "{}: SCALARS type '{}' not supported", source, excerpt(t));
      // Optional component count on the same line, then an optional LOOKUP_TABLE line.
      const auto rest = split_ws(c.line());
      long long ncomp = 1;
      if (!rest.empty() && (!parse_ll(rest[0], ncomp) || rest.size() > 1))
        fail("MalformedFile", "{}: SCALARS {}: unexpected '{}'", source, excerpt(name),
             excerpt(rest.back()));
      if (ncomp != 1)
        fail("UnsupportedFormat", "{}: SCALARS {} has {} components (only 1)", source, name, ncomp);
      const std::size_t save = c.pos;
      const auto lut = split_ws(c.line());
      if (lut.empty() || lower(lut[0]) != "lookup_table") c.pos = save;
      break;
    }
    if (key == "vectors" || key == "normals") {
      c.need_token("array name");
      Scalar vt;
      const std::string t = c.need_token("array type");
      if (!legacy_type(t, vt))
        fail("UnsupportedType", "{}: {} type '{}' not supported", source, key, t);
      if (!binary)
        fail("UnsupportedFormat", "{}: ASCII {} before SCALARS not supported", source, key);
      c.skip_line_end();
      c.pos += 3 * n * scalar_size(vt);
      if (c.pos > buf.size()) fail("TruncatedFile", "{}: file ends inside {}", source, key);
      continue;
    }
    fail("UnsupportedFormat", "{}: attribute '{}' in POINT_DATA not supported", source,
         excerpt(key));
  }

  const std::size_t bytes = n * scalar_size(type);
  std::vector<uint8_t> ascii;
  Samples s;
  s.type = type;
  s.count = n;
  if (binary) {
    if (buf.size() - c.pos < bytes)
      fail("TruncatedFile", "{}: SCALARS {} has {} of {} bytes", source, name, buf.size() - c.pos,
           bytes);
    s.data = buf.data() + c.pos;
    s.big_endian = true;
  } else {
    ascii = parse_ascii_samples(reinterpret_cast<const char*>(buf.data()) + c.pos,
                                reinterpret_cast<const char*>(buf.data()) + buf.size(), n, type,
                                source);
    s.data = ascii.data();
  }
  Volume v;
  v.source = source;
  v.format =
      fmt::format("legacy VTK STRUCTURED_POINTS ({})", binary ? "binary, big-endian" : "ASCII");
  v.dims = {int(d[0]), int(d[1]), int(d[2])};
  encode_samples(v, s, options);
  v.notes.push_back(fmt::format("SCALARS '{}' (title: {})", name, trim(title)));
  v.spacing = spacing;
  v.correction = make_correction({spacing.x, 0, 0}, {0, spacing.y, 0}, {0, 0, spacing.z}, origin);
  v.validate();
  return v;
}

}  // namespace vpsim
