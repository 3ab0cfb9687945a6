// NumPy .npy reader (format versions 1.0, 2.0 and 3.0): the magic "\x93NUMPY", the version, the
// header length (2 bytes in 1.0, 4 in 2.0/3.0), a Python dict literal
// {'descr': '<u2', 'fortran_order': False, 'shape': (Z, Y, X), } and the array's bytes. The
// volume is the array as numpy.load returns it, indexed a[z, y, x]: a C-order array of shape
// (Z, Y, X) is x fastest as stored; a Fortran-order one (z fastest as stored) is transposed.
#include <cmath>
#include <cstring>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

// A Python literal in the header: a string, True/False, or a tuple of integers.
struct Literal {
  enum Kind { string, boolean, tuple } kind = string;
  std::string text;
  bool flag = false;
  std::vector<long long> items;
};

// Parses the header dict. Bounds-checked character by character; every failure is
// MalformedFile naming what was expected and the byte offset in the header.
class HeaderParser {
 public:
  HeaderParser(const std::string& h, const std::string& source) : h_(h), source_(source) {}

  void skip_ws() {
    while (pos_ < h_.size() &&
           (h_[pos_] == ' ' || h_[pos_] == '\t' || h_[pos_] == '\n' || h_[pos_] == '\r'))
      ++pos_;
  }
  bool at_end() const { return pos_ >= h_.size(); }
  char peek() const { return pos_ < h_.size() ? h_[pos_] : '\0'; }
  [[noreturn]] void bad(const std::string& expected) const {
    fail("MalformedFile", "{}: .npy header: expected {} at byte {} of the header ('{}')", source_,
         expected, pos_, excerpt(h_.substr(std::min(pos_, h_.size())), 30));
  }
  void expect(char c, const char* what) {
    skip_ws();
    if (peek() != c) bad(what);
    ++pos_;
  }
  bool accept(char c) {
    skip_ws();
    if (peek() != c) return false;
    ++pos_;
    return true;
  }

  std::string string_literal() {
    skip_ws();
    const char q = peek();
    if (q != '\'' && q != '"') bad("a quoted string");
    ++pos_;
    std::string s;
    while (true) {
      if (at_end()) bad("the end of the string");
      const char c = h_[pos_++];
      if (c == q) break;
      if (c == '\\') {  // numpy never writes escapes in these keys or values
        bad("no escape sequence");
      }
      if (c == '\n') bad("the end of the string before a newline");
      s += c;
      if (s.size() > 256) bad("a string shorter than 256 characters");
    }
    return s;
  }

  long long integer() {
    skip_ws();
    const std::size_t start = pos_;
    while (pos_ < h_.size() && std::isdigit(static_cast<unsigned char>(h_[pos_]))) ++pos_;
    if (pos_ == start) bad("a non-negative integer");
    if (pos_ - start > 18) {
      pos_ = start;
      bad("an integer below 10^18");
    }
    long long v = 0;
    if (!parse_ll(h_.substr(start, pos_ - start), v)) bad("an integer");
    if (peek() == 'L' || peek() == 'l') ++pos_;  // Python 2 long
    return v;
  }

  Literal value() {
    skip_ws();
    Literal lit;
    const char c = peek();
    if (c == '\'' || c == '"') {
      lit.kind = Literal::string;
      lit.text = string_literal();
    } else if (h_.compare(pos_, 4, "True") == 0) {
      lit.kind = Literal::boolean;
      lit.flag = true;
      pos_ += 4;
    } else if (h_.compare(pos_, 5, "False") == 0) {
      lit.kind = Literal::boolean;
      pos_ += 5;
    } else if (c == '(') {
      ++pos_;
      lit.kind = Literal::tuple;
      while (!accept(')')) {
        if (lit.items.size() >= 32) bad("at most 32 dimensions");
        lit.items.push_back(integer());
        if (accept(')')) break;
        expect(',', "',' or ')' in the shape");
      }
    } else if (c == '[') {
      fail("UnsupportedType", "{}: .npy dtype is a list of fields (structured arrays are not read)",
           source_);
    } else {
      bad("a string, True, False or a tuple");
    }
    return lit;
  }

  std::size_t pos() const { return pos_; }

 private:
  const std::string& h_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

struct Dtype {
  Scalar type = Scalar::u8;
  bool big_endian = false;
};

Dtype parse_descr(const std::string& d, const std::string& source) {
  if (d.empty()) fail("UnsupportedType", "{}: .npy dtype '' is empty", source);
  const char order = d[0];
  const std::string code = d.substr(1);
  static const std::pair<const char*, Scalar> table[] = {
      {"u1", Scalar::u8},  {"i1", Scalar::i8},  {"u2", Scalar::u16}, {"i2", Scalar::i16},
      {"u4", Scalar::u32}, {"i4", Scalar::i32}, {"f4", Scalar::f32}, {"f8", Scalar::f64}};
  Dtype out;
  bool found = false;
  for (const auto& [name, t] : table)
    if (code == name) {
      out.type = t;
      found = true;
    }
  if (!found) {
    const char kind = code.empty() ? '?' : code[0];
    const char* what = kind == 'O'   ? "object arrays hold Python objects, not numbers"
                       : kind == 'b' ? "booleans"
                       : kind == 'c' ? "complex numbers"
                       : kind == 'U' || kind == 'S' || kind == 'a' ? "strings"
                       : kind == 'V'                               ? "raw void records"
                       : kind == 'M' || kind == 'm'                ? "dates and times"
                       : kind == 'f'                               ? "this float width"
                       : kind == 'u' || kind == 'i' ? "this integer width (64-bit is not read)"
                                                    : "not a dtype read here";
    fail("UnsupportedType", "{}: .npy dtype '{}' ({}) is not read (u1 i1 u2 i2 u4 i4 f4 f8)",
         source, excerpt(d), what);
  }
  if (order == '<') {
    out.big_endian = false;
  } else if (order == '>') {
    out.big_endian = true;
  } else if (order == '|' && scalar_size(out.type) == 1) {
    out.big_endian = false;
  } else {
    fail("MalformedFile", "{}: .npy dtype '{}': byte order '{}' (expected < or >{})", source,
         excerpt(d), std::string(1, order), scalar_size(out.type) == 1 ? " or |" : "");
  }
  return out;
}

uint32_t le_u32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

}  // namespace

Volume load_npy(const fs::path& file, const LoadOptions& options) {
  const std::string source = file.string();
  const std::vector<uint8_t> buf = read_file(file);
  static const uint8_t magic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (buf.size() < 6 || std::memcmp(buf.data(), magic, 6) != 0) {
    // (an empty vector's data() may be null: no memcmp on it)
    if (buf.size() < 6 && (buf.empty() || std::memcmp(buf.data(), magic, buf.size()) == 0))
      fail("TruncatedFile", "{}: {} bytes, shorter than the .npy magic", source, buf.size());
    fail("MalformedFile", "{}: not a .npy file (no \\x93NUMPY magic)", source);
  }
  if (buf.size() < 8) fail("TruncatedFile", "{}: file ends inside the .npy version", source);
  const unsigned major = buf[6], minor = buf[7];
  if ((major != 1 && major != 2 && major != 3) || minor != 0)
    fail("UnsupportedFormat", "{}: .npy format version {}.{} (1.0, 2.0 and 3.0 are read)", source,
         major, minor);
  const std::size_t len_bytes = major == 1 ? 2 : 4;
  if (buf.size() < 8 + len_bytes)
    fail("TruncatedFile", "{}: file ends inside the .npy header length", source);
  const std::size_t header_len =
      major == 1 ? std::size_t(buf[8]) | std::size_t(buf[9]) << 8 : le_u32(buf.data() + 8);
  const std::size_t data_start = 8 + len_bytes + header_len;
  if (header_len > buf.size() - 8 - len_bytes)
    fail("TruncatedFile", "{}: .npy header of {} bytes, the file has {} after the length", source,
         header_len, buf.size() - 8 - len_bytes);
  std::string header(reinterpret_cast<const char*>(buf.data()) + 8 + len_bytes, header_len);
  if (major < 3)  // 1.0 and 2.0 headers are latin-1; numpy writes ASCII. 3.0 allows UTF-8.
    for (std::size_t i = 0; i < header.size(); ++i)
      if (static_cast<unsigned char>(header[i]) >= 0x80 || header[i] == '\0')
        fail("MalformedFile", "{}: .npy header byte {} is not ASCII", source, i);

  HeaderParser p(header, source);
  p.expect('{', "'{' opening the header dict");
  bool have_descr = false, have_order = false, have_shape = false;
  Literal descr, order, shape;
  while (!p.accept('}')) {
    const std::string key = p.string_literal();
    if (key != "descr" && key != "fortran_order" && key != "shape")
      fail("MalformedFile",
           "{}: .npy header has the unknown key '{}' (descr, fortran_order, "
           "shape expected)",
           source, excerpt(key));
    p.expect(':', "':' after a key");
    Literal v = p.value();
    auto take = [&](bool& have, Literal& slot, Literal::Kind kind, const char* kind_name) {
      if (have) fail("MalformedFile", "{}: .npy header has '{}' twice", source, key);
      if (v.kind != kind)
        fail("MalformedFile", "{}: .npy header '{}' must be {}", source, key, kind_name);
      have = true;
      slot = std::move(v);
    };
    if (key == "descr")
      take(have_descr, descr, Literal::string, "a dtype string");
    else if (key == "fortran_order")
      take(have_order, order, Literal::boolean, "True or False");
    else
      take(have_shape, shape, Literal::tuple, "a tuple of integers");
    if (p.accept('}')) break;
    p.expect(',', "',' or '}' after a value");
  }
  p.skip_ws();
  if (!p.at_end()) p.bad("only padding after the header dict");
  if (!have_descr || !have_order || !have_shape)
    fail("MalformedFile", "{}: .npy header lacks '{}'", source,
         !have_descr   ? "descr"
         : !have_order ? "fortran_order"
                       : "shape");

  const Dtype dt = parse_descr(descr.text, source);
  if (shape.items.size() != 3)
    fail("UnsupportedFormat", "{}: .npy array has {} dimensions (a 3-D array (Z, Y, X) is read)",
         source, shape.items.size());
  const long long nz = shape.items[0], ny = shape.items[1], nx = shape.items[2];
  const std::size_t n = checked_voxel_count({nx, ny, nz}, source);
  const std::size_t sz = scalar_size(dt.type);
  const std::size_t need = n * sz;
  const std::size_t have = buf.size() - data_start;
  if (have < need)
    fail("TruncatedFile",
         "{}: .npy array ({}, {}, {}) of {} needs {} bytes, the file has {} after "
         "the header",
         source, nz, ny, nx, descr.text, need, have);

  Volume v;
  v.source = source;
  v.dims = {int(nx), int(ny), int(nz)};
  v.format = fmt::format(".npy {}.0, dtype '{}', {} order", major, printable(descr.text, 16),
                         order.flag ? "Fortran" : "C");
  const uint8_t* data = buf.data() + data_start;
  std::vector<uint8_t> transposed;
  if (order.flag) {
    // Fortran order: element [z, y, x] is stored at z + Z * (y + Y * x).
    transposed.resize(need);
    const std::size_t X = std::size_t(nx), Y = std::size_t(ny), Z = std::size_t(nz);
    for (std::size_t x = 0; x < X; ++x)
      for (std::size_t y = 0; y < Y; ++y) {
        const uint8_t* src = data + (Z * (y + Y * x)) * sz;
        for (std::size_t z = 0; z < Z; ++z)
          std::memcpy(transposed.data() + ((z * Y + y) * X + x) * sz, src + z * sz, sz);
      }
    data = transposed.data();
  }
  Samples s;
  s.type = dt.type;
  s.big_endian = dt.big_endian;
  s.data = data;
  s.count = n;
  encode_samples(v, s, options);
  v.notes.push_back(
      fmt::format("array shape ({}, {}, {}) read as (z, y, x){}; no spacing in .npy: "
                  "1 x 1 x 1",
                  nz, ny, nx, order.flag ? ", Fortran order transposed" : ""));
  if (have > need) v.notes.push_back(fmt::format("{} trailing bytes ignored", have - need));
  v.spacing = dvec3(1.0);
  v.correction = make_correction({1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0});
  v.validate();
  return v;
}

}  // namespace vpsim
