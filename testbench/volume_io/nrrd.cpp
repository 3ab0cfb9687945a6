// NRRD reader (.nrrd attached header, .nhdr detached header): encodings raw, gzip and ascii;
// sizes, type, endian, spacings, space directions, space origin, byte skip, line skip.
#include <cmath>
#include <cstring>
#include <map>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

bool nrrd_type(const std::string& t, Scalar& out) {
  static const std::map<std::string, Scalar> table = {{"signed char", Scalar::i8},
                                                      {"int8", Scalar::i8},
                                                      {"int8_t", Scalar::i8},
                                                      {"uchar", Scalar::u8},
                                                      {"unsigned char", Scalar::u8},
                                                      {"uint8", Scalar::u8},
                                                      {"uint8_t", Scalar::u8},
                                                      {"short", Scalar::i16},
                                                      {"short int", Scalar::i16},
                                                      {"signed short", Scalar::i16},
                                                      {"signed short int", Scalar::i16},
                                                      {"int16", Scalar::i16},
                                                      {"int16_t", Scalar::i16},
                                                      {"ushort", Scalar::u16},
                                                      {"unsigned short", Scalar::u16},
                                                      {"unsigned short int", Scalar::u16},
                                                      {"uint16", Scalar::u16},
                                                      {"uint16_t", Scalar::u16},
                                                      {"int", Scalar::i32},
                                                      {"signed int", Scalar::i32},
                                                      {"int32", Scalar::i32},
                                                      {"int32_t", Scalar::i32},
                                                      {"uint", Scalar::u32},
                                                      {"unsigned int", Scalar::u32},
                                                      {"uint32", Scalar::u32},
                                                      {"uint32_t", Scalar::u32},
                                                      {"float", Scalar::f32},
                                                      {"double", Scalar::f64}};
  auto it = table.find(t);
  if (it == table.end()) return false;
  out = it->second;
  return true;
}

// Parses "(a,b,c)" vectors separated by spaces; "none" entries become NaN vectors.
std::vector<dvec3> parse_vectors(const std::string& text, const std::string& source,
                                 const std::string& field) {
  std::vector<dvec3> out;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= text.size()) break;
    if (text.compare(i, 4, "none") == 0) {
      out.push_back(dvec3(std::nan("")));
      i += 4;
      continue;
    }
    if (text[i] != '(') fail("MalformedFile", "{}: field '{}': expected '('", source, field);
    const std::size_t j = text.find(')', i);
    if (j == std::string::npos) fail("MalformedFile", "{}: field '{}': missing ')'", source, field);
    std::string inner = text.substr(i + 1, j - i - 1);
    for (char& c : inner)
      if (c == ',') c = ' ';
    const auto parts = split_ws(inner);
    if (parts.size() != 3)
      fail("UnsupportedFormat", "{}: field '{}': only 3-D space vectors are supported", source,
           field);
    dvec3 v;
    for (int k = 0; k < 3; ++k)
      if (!parse_double(parts[k], v[k]))
        fail("MalformedFile", "{}: field '{}': '{}' is not a number", source, field,
             excerpt(parts[k]));
    out.push_back(v);
    i = j + 1;
  }
  return out;
}

}  // namespace

Volume load_nrrd(const fs::path& file, const LoadOptions& options) {
  const std::string source = file.string();
  const std::vector<uint8_t> buf = read_file(file);
  const char* text = reinterpret_cast<const char*>(buf.data());
  if (buf.size() < 8 || std::memcmp(text, "NRRD000", 7) != 0)
    fail("MalformedFile", "{}: missing NRRD magic (NRRD000x)", source);

  // Header lines up to the first empty line (or the end of a detached header).
  // A header line longer than kMaxLine is refused: no real field needs it, and a binary file
  // without newlines would otherwise be read as one header line.
  constexpr std::size_t kMaxLine = 65536;
  std::map<std::string, std::string> fields;
  std::size_t pos = 0, line_no = 0;
  bool first = true, blank = false;
  while (pos < buf.size()) {
    std::size_t eol = pos;
    while (eol < buf.size() && text[eol] != '\n') ++eol;
    ++line_no;
    if (eol - pos > kMaxLine)
      fail("MalformedFile", "{}: header line {} is {} bytes long (at most {})", source, line_no,
           eol - pos, kMaxLine);
    std::string line(text + pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = eol < buf.size() ? eol + 1 : eol;
    if (first) {
      first = false;
      continue;
    }
    if (line.empty()) {
      blank = true;
      break;
    }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs: not needed
    const std::size_t colon = line.find(": ");
    if (colon == std::string::npos)
      fail("MalformedFile", "{}: header line {} '{}' is not 'field: value'", source, line_no,
           excerpt(line));
    fields[lower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 2));
  }
  auto need = [&](const char* key) -> const std::string& {
    auto it = fields.find(key);
    if (it == fields.end()) fail("MalformedFile", "{}: required field '{}' missing", source, key);
    return it->second;
  };

  Scalar type;
  const std::string type_text = lower(need("type"));
  if (!nrrd_type(type_text, type))
    fail("UnsupportedType", "{}: NRRD type '{}' not supported", source, excerpt(type_text));
  long long dimension = 0;
  if (!parse_ll(need("dimension"), dimension))
    fail("MalformedFile", "{}: dimension '{}' is not an integer", source,
         excerpt(fields["dimension"]));
  const auto size_tokens = split_ws(need("sizes"));
  if (static_cast<long long>(size_tokens.size()) != dimension)
    fail("MalformedFile", "{}: {} sizes for dimension {}", source, size_tokens.size(), dimension);
  std::vector<long long> sizes(size_tokens.size());
  for (std::size_t i = 0; i < sizes.size(); ++i)
    if (!parse_ll(size_tokens[i], sizes[i]))
      fail("MalformedFile", "{}: size '{}' is not an integer", source, excerpt(size_tokens[i]));
  // A leading axis of size 1 (a scalar "component" axis) is accepted and dropped.
  std::size_t axis0 = 0;
  if (dimension == 4 && sizes[0] == 1) axis0 = 1;
  if (dimension - static_cast<long long>(axis0) != 3)
    fail("UnsupportedFormat", "{}: dimension {} (only 3-D scalar volumes are supported)", source,
         dimension);
  const std::array<long long, 3> d{sizes[axis0], sizes[axis0 + 1], sizes[axis0 + 2]};
  const std::size_t n = checked_voxel_count(d, source);

  Volume v;
  v.source = source;
  v.dims = {int(d[0]), int(d[1]), int(d[2])};

  // Geometry.
  dvec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  dvec3 origin(0.0);
  bool have_directions = false;
  if (auto it = fields.find("space directions"); it != fields.end()) {
    auto vecs = parse_vectors(it->second, source, "space directions");
    if (vecs.size() != static_cast<std::size_t>(dimension))
      fail("MalformedFile", "{}: {} space directions for dimension {}", source, vecs.size(),
           dimension);
    for (int a = 0; a < 3; ++a) {
      axes[a] = vecs[axis0 + a];
      if (std::isnan(axes[a].x))
        fail("MalformedFile", "{}: space direction of spatial axis {} is 'none'", source, a);
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(axes[a][k]))
          fail("MalformedFile", "{}: space direction of axis {} has the non-finite entry {}",
               source, a, axes[a][k]);
    }
    have_directions = true;
  } else if (auto sp = fields.find("spacings"); sp != fields.end()) {
    const auto toks = split_ws(sp->second);
    if (toks.size() != static_cast<std::size_t>(dimension))
      fail("MalformedFile", "{}: {} spacings for dimension {}", source, toks.size(), dimension);
    for (int a = 0; a < 3; ++a) {
      double s = 1.0;
      if (!parse_double(toks[axis0 + a], s))
        fail("MalformedFile", "{}: spacing '{}' is not a number", source, excerpt(toks[axis0 + a]));
      if (std::isnan(s)) {  // NRRD's "unknown"
        v.notes.push_back(fmt::format("spacing {} is NaN (unknown): 1 assumed", "xyz"[a]));
        s = 1.0;
      }
      if (!(s > 0) || !std::isfinite(s))
        fail("MalformedFile", "{}: spacing {} is {} (must be positive and finite)", source,
             "xyz"[a], s);
      axes[a] = dvec3(0.0);
      axes[a][a] = s;
    }
  } else {
    v.notes.push_back("no spacings or space directions: unit spacing assumed");
  }
  if (auto it = fields.find("space origin"); it != fields.end()) {
    auto o = parse_vectors(it->second, source, "space origin");
    if (o.size() != 1) fail("MalformedFile", "{}: space origin needs one vector", source);
    origin = o[0];
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(origin[k]))
        fail("MalformedFile", "{}: space origin has the non-finite entry {}", source, origin[k]);
  }
  if (auto it = fields.find("space"); it != fields.end())
    v.notes.push_back(fmt::format("object space: {}", it->second));
  for (int a = 0; a < 3; ++a) {
    v.spacing[a] = glm::length(axes[a]);
    if (!(v.spacing[a] > 0))
      fail("MalformedFile", "{}: axis {} has zero length in space directions", source, a);
  }
  v.correction = make_correction(axes[0], axes[1], axes[2], origin);
  (void)have_directions;

  // Data location.
  const std::string encoding = lower(need("encoding"));
  bool big_endian = false;
  if (auto it = fields.find("endian"); it != fields.end()) {
    const std::string e = lower(it->second);
    if (e == "big")
      big_endian = true;
    else if (e != "little")
      fail("MalformedFile", "{}: endian '{}' (little or big)", source, excerpt(it->second));
  } else if (scalar_size(type) > 1 && encoding != "ascii" && encoding != "text" &&
             encoding != "txt") {
    fail("MalformedFile", "{}: field 'endian' missing for a multi-byte type", source);
  }
  long long byte_skip = 0, line_skip = 0;
  if (auto it = fields.find("byte skip"); it != fields.end() && !parse_ll(it->second, byte_skip))
    fail("MalformedFile", "{}: byte skip '{}' is not an integer", source, excerpt(it->second));
  if (auto it = fields.find("line skip"); it != fields.end() && !parse_ll(it->second, line_skip))
    fail("MalformedFile", "{}: line skip '{}' is not an integer", source, excerpt(it->second));
  if (line_skip < 0 || byte_skip < -1)
    fail("MalformedFile", "{}: negative line skip / byte skip", source);

  std::vector<uint8_t> detached;
  const uint8_t* data = buf.data() + pos;
  std::size_t data_size = buf.size() - pos;
  std::string data_name = source;
  auto df = fields.find("data file");
  if (df == fields.end()) df = fields.find("datafile");
  if (df != fields.end()) {
    std::string name = df->second;
    if (name.rfind("LIST", 0) == 0 || split_ws(name).size() > 1)
      fail("UnsupportedFormat", "{}: multi-file 'data file' forms are not supported", source);
    fs::path p = name;
    if (p.is_relative()) p = file.parent_path() / p;
    detached = read_file(p);
    data = detached.data();
    data_size = detached.size();
    data_name = p.string();
  } else if (!blank) {
    fail("TruncatedFile", "{}: header has no blank line and no 'data file': no data", source);
  }
  for (long long l = 0; l < line_skip; ++l) {
    const void* nl = std::memchr(data, '\n', data_size);
    if (!nl) fail("TruncatedFile", "{}: ends inside the {} skipped lines", data_name, line_skip);
    const std::size_t k = static_cast<const uint8_t*>(nl) - data + 1;
    data += k;
    data_size -= k;
  }

  const std::size_t bytes = n * scalar_size(type);
  std::vector<uint8_t> decoded;
  Samples s;
  s.type = type;
  s.big_endian = big_endian;
  s.count = n;
  if (encoding == "raw") {
    if (byte_skip == -1) {
      if (data_size < bytes)
        fail("TruncatedFile", "{}: {} data bytes, need {}", data_name, data_size, bytes);
      data += data_size - bytes;
      data_size = bytes;
    } else {
      if (static_cast<std::size_t>(byte_skip) > data_size)
        fail("TruncatedFile", "{}: byte skip {} beyond the data", data_name, byte_skip);
      data += byte_skip;
      data_size -= byte_skip;
    }
    if (data_size < bytes)
      fail("TruncatedFile", "{}: {} data bytes, need {} for {}x{}x{} {}", data_name, data_size,
           bytes, d[0], d[1], d[2], type_text);
    s.data = data;
    v.format = "NRRD raw";
  } else if (encoding == "gzip" || encoding == "gz") {
    if (byte_skip < 0) fail("MalformedFile", "{}: byte skip -1 is only valid for raw", source);
    if (static_cast<std::size_t>(byte_skip) > data_size)
      fail("TruncatedFile", "{}: byte skip {} beyond the data", data_name, byte_skip);
    decoded = inflate_exact(data + byte_skip, data_size - byte_skip, bytes, data_name, "gzip data");
    s.data = decoded.data();
    v.format = "NRRD gzip";
  } else if (encoding == "ascii" || encoding == "text" || encoding == "txt") {
    decoded =
        parse_ascii_samples(reinterpret_cast<const char*>(data),
                            reinterpret_cast<const char*>(data) + data_size, n, type, data_name);
    s.data = decoded.data();
    s.big_endian = false;
    v.format = "NRRD ascii";
  } else {
    fail("UnsupportedFormat", "{}: NRRD encoding '{}' not supported (raw, gzip, ascii)", source,
         excerpt(encoding));
  }
  v.format += df != fields.end() ? ", detached header" : ", attached header";
  encode_samples(v, s, options);
  v.validate();
  return v;
}

}  // namespace vpsim
