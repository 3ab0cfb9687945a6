// VTK XML ImageData (.vti) reader: one piece, the active (or first) point-data array, formats
// ascii, binary (base64) and appended (raw or base64), uncompressed or vtkZLibDataCompressor,
// header type UInt32 or UInt64, either byte order; WholeExtent, Origin, Spacing, Direction.
// The XML is parsed by hand: only the handful of tags above are read.
#include <cmath>
#include <cstring>
#include <map>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

struct Tag {
  std::map<std::string, std::string> attrs;
  std::size_t begin = std::string::npos;  // position of '<'
  std::size_t end = std::string::npos;    // just after '>'
  bool self_closing = false;
  bool found() const { return begin != std::string::npos; }
  std::string get(const std::string& k, const std::string& def = "") const {
    auto it = attrs.find(k);
    return it == attrs.end() ? def : it->second;
  }
};

// Finds the next <name ...> in text[from, to).
Tag find_tag(const std::string& text, const std::string& name, std::size_t from, std::size_t to,
             const std::string& source) {
  Tag t;
  std::size_t p = from;
  while (true) {
    p = text.find("<" + name, p);
    if (p == std::string::npos || p >= to) return t;
    const char c = p + 1 + name.size() < text.size() ? text[p + 1 + name.size()] : '\0';
    if (std::isspace(static_cast<unsigned char>(c)) || c == '>' || c == '/') break;
    p += 1;
  }
  t.begin = p;
  std::size_t i = p + 1 + name.size();
  while (true) {
    while (i < to && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= to) fail("MalformedFile", "{}: <{}> tag is not closed", source, name);
    if (text[i] == '>') {
      t.end = i + 1;
      return t;
    }
    if (text[i] == '/' && i + 1 < to && text[i + 1] == '>') {
      t.end = i + 2;
      t.self_closing = true;
      return t;
    }
    std::size_t k = i;
    while (k < to && text[k] != '=' && !std::isspace(static_cast<unsigned char>(text[k]))) ++k;
    const std::string key = text.substr(i, k - i);
    while (k < to && std::isspace(static_cast<unsigned char>(text[k]))) ++k;
    if (k >= to || text[k] != '=')
      fail("MalformedFile", "{}: attribute '{}' of <{}> has no value", source, key, name);
    ++k;
    while (k < to && std::isspace(static_cast<unsigned char>(text[k]))) ++k;
    if (k >= to || (text[k] != '"' && text[k] != '\''))
      fail("MalformedFile", "{}: attribute '{}' of <{}> is not quoted", source, key, name);
    const char q = text[k];
    const std::size_t e = text.find(q, k + 1);
    if (e == std::string::npos || e >= to)
      fail("MalformedFile", "{}: attribute '{}' of <{}> is not terminated", source, key, name);
    t.attrs[key] = text.substr(k + 1, e - k - 1);
    i = e + 1;
  }
}

std::vector<double> numbers(const std::string& s, std::size_t count, const std::string& source,
                            const std::string& what) {
  const auto toks = split_ws(s);
  if (toks.size() != count)
    fail("MalformedFile", "{}: {} needs {} numbers, has {}", source, what, count, toks.size());
  std::vector<double> out(count);
  for (std::size_t i = 0; i < count; ++i)
    if (!parse_double(toks[i], out[i]))
      fail("MalformedFile", "{}: {}: '{}' is not a number", source, what, excerpt(toks[i]));
  return out;
}

int b64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// Decodes base64 group by group, so that separately padded streams (VTK encodes the block
// header and the blocks apart) decode as one concatenated byte sequence.
std::vector<uint8_t> base64_decode(const char* b, const char* e, const std::string& source) {
  std::vector<uint8_t> out;
  out.reserve(static_cast<std::size_t>(e - b) / 4 * 3);
  int group[4];
  int n = 0, pad = 0;
  for (const char* p = b; p < e; ++p) {
    const char c = *p;
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    int val;
    if (c == '=') {
      val = 0;
      ++pad;
    } else {
      val = b64_value(c);
      if (val < 0 || pad)
        fail("MalformedFile", "{}: invalid base64 data (character '{}')", source, c);
    }
    group[n++] = val;
    if (n == 4) {
      const uint32_t w = (uint32_t(group[0]) << 18) | (uint32_t(group[1]) << 12) |
                         (uint32_t(group[2]) << 6) | uint32_t(group[3]);
      out.push_back(uint8_t(w >> 16));
      if (pad < 2) out.push_back(uint8_t(w >> 8));
      if (pad < 1) out.push_back(uint8_t(w));
      if (pad > 2) fail("MalformedFile", "{}: invalid base64 padding", source);
      n = 0;
      pad = 0;
    }
  }
  if (n != 0) fail("TruncatedFile", "{}: base64 data ends inside a group", source);
  return out;
}

struct Reader {
  const uint8_t* p;
  std::size_t size;
  std::size_t pos = 0;
  int header_bytes;
  bool swap;
  const std::string& source;
  uint64_t header_int() {
    if (pos + header_bytes > size)
      fail("TruncatedFile", "{}: data ends inside a block header", source);
    uint64_t v = 0;
    if (header_bytes == 4) {
      uint32_t w;
      std::memcpy(&w, p + pos, 4);
      v = swap ? __builtin_bswap32(w) : w;
    } else {
      std::memcpy(&v, p + pos, 8);
      if (swap) v = __builtin_bswap64(v);
    }
    pos += header_bytes;
    return v;
  }
};

// Decodes one binary array (header + data) into exactly `expected` bytes.
std::vector<uint8_t> decode_binary(const uint8_t* p, std::size_t size, std::size_t expected,
                                   bool compressed, int header_bytes, bool swap,
                                   const std::string& source) {
  Reader r{p, size, 0, header_bytes, swap, source};
  if (!compressed) {
    const uint64_t nbytes = r.header_int();
    if (nbytes != expected)
      fail("MalformedFile", "{}: array holds {} bytes, the extent needs {}", source, nbytes,
           expected);
    if (r.pos + expected > size)
      fail("TruncatedFile", "{}: array data has {} of {} bytes", source, size - r.pos, expected);
    return std::vector<uint8_t>(p + r.pos, p + r.pos + expected);
  }
  const uint64_t nblocks = r.header_int();
  const uint64_t block = r.header_int();
  const uint64_t last = r.header_int();
  if (nblocks > size / header_bytes)
    fail("MalformedFile", "{}: {} compressed blocks cannot fit in the data", source, nblocks);
  // (nblocks - 1) * block + last, without wrapping: the header's numbers are arbitrary.
  uint64_t total = 0;
  if (nblocks > 0 && (__builtin_mul_overflow(nblocks - 1, block, &total) ||
                      __builtin_add_overflow(total, last != 0 ? last : block, &total)))
    fail("MalformedFile",
         "{}: compressed block header ({} blocks of {} bytes, last {}) overflows 64 bits", source,
         nblocks, block, last);
  if (total != expected)
    fail("MalformedFile", "{}: compressed array holds {} bytes, the extent needs {}", source, total,
         expected);
  if (last > block)
    fail("MalformedFile", "{}: last compressed block of {} bytes is larger than the block size {}",
         source, last, block);
  std::vector<uint64_t> csize(nblocks);
  uint64_t csum = 0;
  for (auto& c : csize) {
    c = r.header_int();
    if (c > size || (csum += c) > size)  // csum stays <= 2 * size: no wrap
      fail("TruncatedFile", "{}: compressed blocks need more than the {} bytes of data", source,
           size);
  }
  if (csum > size - r.pos)
    fail("TruncatedFile", "{}: compressed blocks need {} bytes, the data holds {}", source, csum,
         size - r.pos);
  if (expected > max_inflated_size(static_cast<std::size_t>(csum)))
    fail("TooLarge",
         "{}: the extent needs {} bytes, but the {} compressed bytes can inflate to at most {} "
         "(zlib's maximum ratio is 1032:1)",
         source, expected, csum, max_inflated_size(static_cast<std::size_t>(csum)));
  std::vector<uint8_t> out;
  out.reserve(expected);
  std::size_t at = r.pos;
  for (uint64_t b = 0; b < nblocks; ++b) {
    const std::size_t want = b + 1 == nblocks && last != 0 ? last : block;
    if (csize[b] > size - at)
      fail("TruncatedFile", "{}: compressed block {} of {} is cut short", source, b + 1, nblocks);
    auto chunk = inflate_exact(p + at, csize[b], want, source, fmt::format("block {}", b + 1));
    out.insert(out.end(), chunk.begin(), chunk.end());
    at += csize[b];
  }
  return out;
}

bool vti_type(const std::string& t, Scalar& out) {
  static const std::map<std::string, Scalar> table = {
      {"Int8", Scalar::i8},     {"UInt8", Scalar::u8},   {"Int16", Scalar::i16},
      {"UInt16", Scalar::u16},  {"Int32", Scalar::i32},  {"UInt32", Scalar::u32},
      {"Float32", Scalar::f32}, {"Float64", Scalar::f64}};
  auto it = table.find(t);
  if (it == table.end()) return false;
  out = it->second;
  return true;
}

}  // namespace

Volume load_vti(const fs::path& file, const LoadOptions& options) {
  const std::string source = file.string();
  const std::vector<uint8_t> buf = read_file(file);
  const std::string text(buf.begin(), buf.end());
  const std::size_t appended_at = text.find("<AppendedData");
  const std::size_t xml_end = appended_at == std::string::npos ? text.size() : appended_at;

  const Tag vtk = find_tag(text, "VTKFile", 0, xml_end, source);
  if (!vtk.found()) fail("MalformedFile", "{}: no <VTKFile> element", source);
  if (vtk.get("type") != "ImageData")
    fail("UnsupportedFormat", "{}: VTKFile type '{}' (only ImageData is read)", source,
         vtk.get("type"));
  const bool swap = vtk.get("byte_order", "LittleEndian") == "BigEndian";
  const std::string header_type = vtk.get("header_type", "UInt32");
  if (header_type != "UInt32" && header_type != "UInt64")
    fail("UnsupportedFormat", "{}: header_type '{}' (UInt32 or UInt64)", source, header_type);
  const int header_bytes = header_type == "UInt64" ? 8 : 4;
  const std::string compressor = vtk.get("compressor");
  if (!compressor.empty() && compressor != "vtkZLibDataCompressor")
    fail("UnsupportedFormat", "{}: compressor '{}' (only vtkZLibDataCompressor)", source,
         compressor);
  const bool compressed = !compressor.empty();

  const Tag image = find_tag(text, "ImageData", vtk.end, xml_end, source);
  if (!image.found()) fail("MalformedFile", "{}: no <ImageData> element", source);
  const auto ext = numbers(image.get("WholeExtent"), 6, source, "WholeExtent");
  const auto origin = image.attrs.count("Origin")
                          ? numbers(image.get("Origin"), 3, source, "Origin")
                          : std::vector<double>{0, 0, 0};
  const auto spacing = image.attrs.count("Spacing")
                           ? numbers(image.get("Spacing"), 3, source, "Spacing")
                           : std::vector<double>{1, 1, 1};
  const auto dir = image.attrs.count("Direction")
                       ? numbers(image.get("Direction"), 9, source, "Direction")
                       : std::vector<double>{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<long long, 3> d;
  for (int a = 0; a < 3; ++a) {
    for (int k = 0; k < 2; ++k) {
      const double e = ext[2 * a + k];
      if (!std::isfinite(e) || e != std::floor(e) || std::abs(e) > 2147483647.0)
        fail("MalformedFile", "{}: WholeExtent entry {} is not an integer in the int range", source,
             e);
    }
    d[a] = static_cast<long long>(ext[2 * a + 1]) - static_cast<long long>(ext[2 * a]) + 1;
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(origin[a]))
      fail("MalformedFile", "{}: Origin {} is {} (must be finite)", source, "xyz"[a], origin[a]);
  for (double x : dir)
    if (!std::isfinite(x))
      fail("MalformedFile", "{}: Direction has the non-finite entry {}", source, x);
  const std::size_t n = checked_voxel_count(d, source);

  const Tag piece = find_tag(text, "Piece", image.end, xml_end, source);
  if (!piece.found()) fail("MalformedFile", "{}: no <Piece> element", source);
  if (find_tag(text, "Piece", piece.end, xml_end, source).found())
    fail("UnsupportedFormat", "{}: more than one <Piece> (only single-piece files)", source);
  if (piece.attrs.count("Extent")) {
    const auto pe = numbers(piece.get("Extent"), 6, source, "Piece Extent");
    if (pe != ext)
      fail("UnsupportedFormat", "{}: Piece Extent differs from WholeExtent (partial pieces)",
           source);
  }
  const Tag point_data = find_tag(text, "PointData", piece.end, xml_end, source);
  if (!point_data.found() || point_data.self_closing)
    fail("MalformedFile", "{}: no <PointData> arrays", source);
  std::size_t pd_end = text.find("</PointData>", point_data.end);
  if (pd_end == std::string::npos || pd_end > xml_end) pd_end = xml_end;
  const std::string wanted = point_data.get("Scalars");
  Tag array;
  for (std::size_t at = point_data.end;;) {
    Tag t = find_tag(text, "DataArray", at, pd_end, source);
    if (!t.found()) break;
    if (!array.found()) array = t;
    if (!wanted.empty() && t.get("Name") == wanted) {
      array = t;
      break;
    }
    at = t.end;
  }
  if (!array.found()) fail("MalformedFile", "{}: <PointData> holds no <DataArray>", source);
  const std::string name = array.get("Name");
  Scalar type = Scalar::u8;  // set by vti_type, or the file is refused
  if (!vti_type(array.get("type"), type))
    fail("UnsupportedType", "{}: array '{}' type '{}' not supported", source, name,
         array.get("type"));
  if (array.get("NumberOfComponents", "1") != "1")
    fail("UnsupportedFormat", "{}: array '{}' has {} components (scalars only)", source, name,
         array.get("NumberOfComponents"));
  const std::size_t bytes = n * scalar_size(type);
  const std::string format = array.get("format");

  std::vector<uint8_t> raw;
  bool big = swap;
  if (format == "ascii") {
    const std::size_t close = text.find("</DataArray>", array.end);
    if (close == std::string::npos)
      fail("TruncatedFile", "{}: file ends inside a DataArray", source);
    raw = parse_ascii_samples(text.data() + array.end, text.data() + close, n, type, source);
    big = false;
  } else if (format == "binary") {
    const std::size_t close = text.find("</DataArray>", array.end);
    if (close == std::string::npos)
      fail("TruncatedFile", "{}: file ends inside a DataArray", source);
    const auto decoded = base64_decode(text.data() + array.end, text.data() + close, source);
    raw = decode_binary(decoded.data(), decoded.size(), bytes, compressed, header_bytes, swap,
                        source);
  } else if (format == "appended") {
    if (appended_at == std::string::npos)
      fail("MalformedFile", "{}: array '{}' is appended but there is no <AppendedData>", source,
           name);
    const Tag app = find_tag(text, "AppendedData", appended_at, text.size(), source);
    const std::size_t underscore = text.find('_', app.end);
    if (underscore == std::string::npos)
      fail("MalformedFile", "{}: <AppendedData> has no '_' marker", source);
    long long offset = 0;
    if (!parse_ll(array.get("offset", "0"), offset) || offset < 0)
      fail("MalformedFile", "{}: array offset '{}'", source, array.get("offset"));
    const std::size_t start = underscore + 1 + static_cast<std::size_t>(offset);
    if (start > buf.size())
      fail("TruncatedFile", "{}: array offset {} is beyond the end of the file", source, offset);
    const std::string enc = app.get("encoding", "raw");
    // The appended block ends at the closing tag (the last one in the file).
    std::size_t stop_raw = text.rfind("</AppendedData>");
    if (stop_raw == std::string::npos || stop_raw < start) stop_raw = buf.size();
    if (enc == "raw") {
      raw = decode_binary(buf.data() + start, stop_raw - start, bytes, compressed, header_bytes,
                          swap, source);
    } else if (enc == "base64") {
      std::size_t stop = text.find_first_of("<", start);
      if (stop == std::string::npos) stop = text.size();
      const auto decoded = base64_decode(text.data() + start, text.data() + stop, source);
      raw = decode_binary(decoded.data(), decoded.size(), bytes, compressed, header_bytes, swap,
                          source);
    } else {
      fail("UnsupportedFormat", "{}: AppendedData encoding '{}'", source, enc);
    }
  } else {
    fail("UnsupportedFormat", "{}: DataArray format '{}'", source, format);
  }

  Volume v;
  v.source = source;
  v.format = fmt::format("VTK XML ImageData ({}{}{})", format, compressed ? ", zlib" : "",
                         format == "ascii" ? "" : ", " + header_type);
  v.dims = {int(d[0]), int(d[1]), int(d[2])};
  Samples s;
  s.type = type;
  s.big_endian = big;
  s.data = raw.data();
  s.count = n;
  encode_samples(v, s, options);
  v.notes.push_back(fmt::format("point-data array '{}'", name));
  dvec3 axes[3];
  for (int a = 0; a < 3; ++a) {
    if (!(spacing[a] > 0) || !std::isfinite(spacing[a]))
      fail("MalformedFile", "{}: Spacing {} is {} (must be positive)", source, "xyz"[a],
           spacing[a]);
    // Direction is row-major; column a is the direction of index axis a.
    axes[a] = dvec3(dir[a], dir[3 + a], dir[6 + a]) * spacing[a];
    v.spacing[a] = spacing[a];
  }
  const dvec3 o = dvec3(origin[0], origin[1], origin[2]) + axes[0] * ext[0] + axes[1] * ext[2] +
                  axes[2] * ext[4];
  v.correction = make_correction(axes[0], axes[1], axes[2], o);
  v.validate();
  return v;
}

}  // namespace vpsim
