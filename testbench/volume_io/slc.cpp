// VolVis SLC reader (.slc): ASCII header (magic 11111, sizes, bits per voxel, spacing, unit,
// data origin, data modification, compression), an RGB icon, then one 8-bit slice per z,
// raw or run-length encoded ("<size> X" before each compressed slice).
#include <cmath>
#include <cstring>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

struct Text {
  const std::vector<uint8_t>& buf;
  const std::string& source;
  std::size_t pos = 0;
  std::string token(const char* what) {
    while (pos < buf.size() && std::isspace(buf[pos])) ++pos;
    std::size_t e = pos;
    while (e < buf.size() && !std::isspace(buf[e])) ++e;
    if (e == pos) fail("TruncatedFile", "{}: file ends before {}", source, what);
    std::string s(reinterpret_cast<const char*>(buf.data()) + pos, e - pos);
    pos = e;
    return s;
  }
  long long integer(const char* what) {
    const std::string t = token(what);
    long long v;
    if (!parse_ll(t, v)) fail("MalformedFile", "{}: {}: '{}' is not an integer", source, what, t);
    return v;
  }
  double number(const char* what) {
    const std::string t = token(what);
    double v;
    if (!parse_double(t, v))
      fail("MalformedFile", "{}: {}: '{}' is not a number", source, what, excerpt(t));
    return v;
  }
  // Expects the single character 'X' that ends a size field, then binary bytes follow.
  void expect_x(const char* what) {
    while (pos < buf.size() && (buf[pos] == ' ' || buf[pos] == '\t')) ++pos;
    if (pos >= buf.size() || buf[pos] != 'X')
      fail("MalformedFile", "{}: expected 'X' after {}", source, what);
    ++pos;
  }
};

// SLC run-length code: a byte c; n = c & 0x7f (0 ends the slice); c & 0x80: n literal bytes
// follow, else one byte repeated n times. Returns the voxels decoded: out_size, or out_size - 1
// when the slice ends one voxel short (a writer's off-by-one that VTK's reader accepts; the
// caller sets the missing last voxel to 0 and notes it). Fewer is MalformedFile.
std::size_t decode_rle(const uint8_t* in, std::size_t in_size, uint8_t* out, std::size_t out_size,
                       const std::string& source, long long slice) {
  std::size_t i = 0, o = 0;
  while (true) {
    if (i >= in_size) {
      // Some writers omit the terminating 0: the slice's bytes end at a run boundary.
      if (o == out_size || (o + 1 == out_size && out_size > 1)) return o;
      fail("TruncatedFile", "{}: slice {} run-length data ends after {} of {} voxels", source,
           slice, o, out_size);
    }
    const uint8_t c = in[i++];
    const std::size_t count = c & 0x7f;
    if (count == 0) break;
    if (o + count > out_size)
      fail("MalformedFile", "{}: slice {} decodes to more than {} voxels", source, slice, out_size);
    if (c & 0x80) {
      if (i + count > in_size)
        fail("TruncatedFile", "{}: slice {} literal run is cut short", source, slice);
      std::memcpy(out + o, in + i, count);
      i += count;
    } else {
      if (i >= in_size) fail("TruncatedFile", "{}: slice {} run is cut short", source, slice);
      std::memset(out + o, in[i++], count);
    }
    o += count;
  }
  if (o != out_size && !(o + 1 == out_size && out_size > 1))
    fail("MalformedFile", "{}: slice {} decodes to {} of {} voxels", source, slice, o, out_size);
  return o;
}

// "0, 2..5, 9" for sorted slice indices.
std::string index_ranges(const std::vector<long long>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size();) {
    std::size_t j = i;
    while (j + 1 < v.size() && v[j + 1] == v[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += j == i ? std::to_string(v[i]) : fmt::format("{}..{}", v[i], v[j]);
    i = j + 1;
  }
  return out;
}

const char* unit_name(long long u) {
  switch (u) {
    case 0:
      return "metre";
    case 1:
      return "millimetre";
    case 2:
      return "micron";
    case 3:
      return "foot";
    case 4:
      return "inch";
    default:
      return nullptr;
  }
}

double unit_mm(long long u) {
  switch (u) {
    case 0:
      return 1000.0;
    case 2:
      return 0.001;
    case 3:
      return 304.8;
    case 4:
      return 25.4;
    default:
      return 1.0;
  }
}

const char* origin_name(long long o) {
  static const char* names[] = {
      "BioRad confocal",  "magnetic resonance", "computed tomography", "simulation",
      "binary voxelized", "fuzzy voxelized",    "function voxelized",  "other"};
  return o >= 0 && o < 8 ? names[o] : "unknown";
}

}  // namespace

Volume load_slc(const fs::path& file, const LoadOptions& options) {
  const std::string source = file.string();
  const std::vector<uint8_t> buf = read_file(file);
  Text t{buf, source};
  long long magic = 0;
  {
    const std::string m = t.token("the magic number");
    if (!parse_ll(m, magic) || magic != 11111)
      fail("MalformedFile", "{}: bad SLC magic '{}' (expected 11111)", source, m.substr(0, 16));
  }
  std::array<long long, 3> d;
  for (int a = 0; a < 3; ++a) d[a] = t.integer("the dimensions");
  const long long bits = t.integer("bits per voxel");
  dvec3 spacing;
  for (int a = 0; a < 3; ++a) spacing[a] = t.number("the spacing");
  const long long unit = t.integer("the unit type");
  const long long data_origin = t.integer("the data origin");
  const long long modification = t.integer("the data modification");
  const long long compression = t.integer("the compression");
  const std::size_t n = checked_voxel_count(d, source);
  if (bits != 8)
    fail("UnsupportedFormat", "{}: {} bits per voxel (only 8-bit SLC is supported)", source, bits);
  if (compression != 0 && compression != 1)
    fail("UnsupportedFormat", "{}: compression {} (0 none, 1 run-length)", source, compression);
  for (int a = 0; a < 3; ++a)
    if (!(spacing[a] > 0) || !std::isfinite(spacing[a]))
      fail("MalformedFile", "{}: spacing {} is {} (must be positive)", source, "xyz"[a],
           spacing[a]);

  // Icon: width, height, 'X', then red, green and blue planes.
  const long long iw = t.integer("the icon width"), ih = t.integer("the icon height");
  if (iw < 0 || ih < 0 || iw > 65536 || ih > 65536)
    fail("MalformedFile", "{}: icon size {}x{} is impossible", source, iw, ih);
  t.expect_x("the icon size");
  const std::size_t icon = static_cast<std::size_t>(iw * ih) * 3;
  if (buf.size() - t.pos < icon) fail("TruncatedFile", "{}: file ends inside the icon", source);
  t.pos += icon;

  // Nothing is allocated for more voxels than the rest of the file can hold: one byte each
  // raw; run-length coded, a 2-byte run gives at most 127 voxels.
  const std::size_t rest = buf.size() - t.pos;
  const std::size_t max_voxels = compression == 0 ? rest : rest / 2 * 127 + 127;
  if (n > max_voxels)
    fail(compression == 0 ? "TruncatedFile" : "TooLarge",
         "{}: the header claims {}x{}x{} voxels ({} bytes), but the {} bytes after the header "
         "hold at most {}{}",
         source, d[0], d[1], d[2], n, rest, max_voxels,
         compression == 0 ? "" : " run-length coded (127 voxels per 2 bytes)");
  const std::size_t plane = static_cast<std::size_t>(d[0] * d[1]);
  std::vector<uint8_t> data(n);  // zero-filled: a slice one voxel short keeps 0 in its last one
  std::vector<long long> short_slices;
  for (long long z = 0; z < d[2]; ++z) {
    uint8_t* out = data.data() + z * plane;
    if (compression == 0) {
      if (buf.size() - t.pos < plane)
        fail("TruncatedFile", "{}: file ends inside slice {} of {}", source, z, d[2]);
      std::memcpy(out, buf.data() + t.pos, plane);
      t.pos += plane;
    } else {
      const long long size = t.integer("a compressed slice size");
      if (size < 0) fail("MalformedFile", "{}: slice {} size {} is negative", source, z, size);
      t.expect_x("a compressed slice size");
      if (buf.size() - t.pos < static_cast<std::size_t>(size))
        fail("TruncatedFile", "{}: file ends inside slice {} of {}", source, z, d[2]);
      if (decode_rle(buf.data() + t.pos, static_cast<std::size_t>(size), out, plane, source, z) !=
          plane)
        short_slices.push_back(z);
      t.pos += static_cast<std::size_t>(size);
    }
  }

  Volume v;
  v.source = source;
  v.format = fmt::format("VolVis SLC ({})", compression ? "run-length encoded" : "uncompressed");
  v.dims = {int(d[0]), int(d[1]), int(d[2])};
  Samples s;
  s.type = Scalar::u8;
  s.data = data.data();
  s.count = n;
  encode_samples(v, s, options);
  const char* un = unit_name(unit);
  const double k = unit_mm(unit);
  v.notes.push_back(fmt::format("unit {}; data origin: {}; modification {}; icon {}x{}",
                                un ? un : "unknown (taken as mm)", origin_name(data_origin),
                                modification, iw, ih));
  if (!short_slices.empty())
    v.notes.push_back(fmt::format(
        "warning: {} of {} slices run-length decode to 1 voxel short ({}x{}-1 = {} of {} "
        "voxels): slice{} {}; the missing voxel, the last of the slice (x {}, y {}), is set to 0",
        short_slices.size(), d[2], d[0], d[1], plane - 1, plane,
        short_slices.size() == 1 ? "" : "s", index_ranges(short_slices), d[0] - 1, d[1] - 1));
  v.spacing = spacing * k;
  v.correction =
      make_correction({v.spacing.x, 0, 0}, {0, v.spacing.y, 0}, {0, 0, v.spacing.z}, {0, 0, 0});
  v.validate();
  return v;
}

}  // namespace vpsim
