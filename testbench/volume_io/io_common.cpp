// Shared helpers of the volume readers and the sample -> code encoder.
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim::io {

bool parse_scalar(const std::string& name, Scalar& out) {
  static const std::pair<const char*, Scalar> table[] = {
      {"uint8", Scalar::u8},    {"int8", Scalar::i8},    {"uint16", Scalar::u16},
      {"int16", Scalar::i16},   {"uint32", Scalar::u32}, {"int32", Scalar::i32},
      {"float32", Scalar::f32}, {"float64", Scalar::f64}};
  for (const auto& [n, t] : table)
    if (name == n) {
      out = t;
      return true;
    }
  return false;
}

std::string scalar_name(Scalar t) {
  switch (t) {
    case Scalar::u8:
      return "uint8";
    case Scalar::i8:
      return "int8";
    case Scalar::u16:
      return "uint16";
    case Scalar::i16:
      return "int16";
    case Scalar::u32:
      return "uint32";
    case Scalar::i32:
      return "int32";
    case Scalar::f32:
      return "float32";
    case Scalar::f64:
      return "float64";
  }
  return "?";
}

std::size_t scalar_size(Scalar t) {
  switch (t) {
    case Scalar::u8:
    case Scalar::i8:
      return 1;
    case Scalar::u16:
    case Scalar::i16:
      return 2;
    case Scalar::u32:
    case Scalar::i32:
    case Scalar::f32:
      return 4;
    case Scalar::f64:
      return 8;
  }
  return 1;
}

bool scalar_is_float(Scalar t) {
  return t == Scalar::f32 || t == Scalar::f64;
}

namespace {

template <typename U>
U load_bits(const uint8_t* p, bool swap) {
  U v;
  std::memcpy(&v, p, sizeof v);
  if (swap) {
    if constexpr (sizeof(U) == 2) v = static_cast<U>((v >> 8) | (v << 8));
    if constexpr (sizeof(U) == 4) v = __builtin_bswap32(v);
    if constexpr (sizeof(U) == 8) v = __builtin_bswap64(v);
  }
  return v;
}

// Calls f(index, stored value as double) for every sample; applies the mask to integers.
template <typename F>
void for_each_stored(const Samples& s, F&& f) {
  const bool swap = s.big_endian;  // hosts are little-endian
  const uint8_t* p = s.data;
  const std::size_t n = s.count;
  const uint32_t m = s.mask;
  switch (s.type) {
    case Scalar::u8:
      for (std::size_t i = 0; i < n; ++i) f(i, double(m ? (p[i] & m) : p[i]));
      break;
    case Scalar::i8:
      for (std::size_t i = 0; i < n; ++i) {
        uint8_t b = m ? uint8_t(p[i] & m) : p[i];
        f(i, double(static_cast<int8_t>(b)));
      }
      break;
    case Scalar::u16:
      for (std::size_t i = 0; i < n; ++i) {
        uint16_t b = load_bits<uint16_t>(p + 2 * i, swap);
        f(i, double(m ? (b & m) : b));
      }
      break;
    case Scalar::i16:
      for (std::size_t i = 0; i < n; ++i) {
        uint16_t b = load_bits<uint16_t>(p + 2 * i, swap);
        if (m) b = uint16_t(b & m);
        f(i, double(static_cast<int16_t>(b)));
      }
      break;
    case Scalar::u32:
      for (std::size_t i = 0; i < n; ++i) {
        uint32_t b = load_bits<uint32_t>(p + 4 * i, swap);
        f(i, double(m ? (b & m) : b));
      }
      break;
    case Scalar::i32:
      for (std::size_t i = 0; i < n; ++i) {
        uint32_t b = load_bits<uint32_t>(p + 4 * i, swap);
        if (m) b &= m;
        f(i, double(static_cast<int32_t>(b)));
      }
      break;
    case Scalar::f32:
      for (std::size_t i = 0; i < n; ++i)
        f(i, double(std::bit_cast<float>(load_bits<uint32_t>(p + 4 * i, swap))));
      break;
    case Scalar::f64:
      for (std::size_t i = 0; i < n; ++i)
        f(i, std::bit_cast<double>(load_bits<uint64_t>(p + 8 * i, swap)));
      break;
  }
}

int bits_for(uint32_t max_code) {
  int b = 1;
  while (b < 32 && (max_code >> b) != 0) ++b;
  return b;
}

enum class Mode { direct, offset, quantise };

// The offset of signed integer data in 16-bit words: code = value - offset. Data with negative
// values is coded from its minimum (CT in HU, -1024..3071, becomes codes 0..4095: a 12-bit
// field, so a 4096-entry table covers one HU per entry, where value + 32768 would need 16
// bits and put 16 HU in each entry); data without negative values is coded as it is.
double signed_offset(double lo) {
  return lo < 0 ? lo : 0.0;
}

}  // namespace

void encode_samples(Volume& v, const Samples& s, const LoadOptions& options) {
  if (options.float_bits < 8 || options.float_bits > 16)
    fail("BadArgument", "{}: float_bits {} (must be 8..16)", v.source, options.float_bits);
  if (s.count != v.voxel_count())
    fail("MalformedFile", "{}: {} samples for {} voxels", v.source, s.count, v.voxel_count());
  if (s.mask && scalar_is_float(s.type))
    fail("BadArgument", "{}: a mask applies to integer data, not {}", v.source,
         scalar_name(s.type));
  const bool per_slice = !s.per_slice.empty();
  if (per_slice && (s.slice_voxels == 0 || s.per_slice.size() * s.slice_voxels != s.count))
    fail("MalformedFile", "{}: per-slice rescale does not match the slices", v.source);
  bool scaled = false;
  if (per_slice) {
    for (const auto& [a, b] : s.per_slice)
      if (a != 1.0 || b != 0.0) scaled = true;
  } else {
    scaled = s.slope != 1.0 || s.inter != 0.0;
  }
  auto value_of = [&](std::size_t i, double stored) {
    if (!scaled) return stored;
    if (per_slice) {
      const auto& [a, b] = s.per_slice[i / s.slice_voxels];
      return stored * a + b;
    }
    return stored * s.slope + s.inter;
  };

  // Pass 1: range, integrality, finiteness.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool integral = true, finite = true;
  std::size_t bad_index = 0;
  for_each_stored(s, [&](std::size_t i, double stored) {
    const double x = value_of(i, stored);
    if (!std::isfinite(x)) {
      if (finite) bad_index = i;
      finite = false;
      return;
    }
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    if (integral && x != std::nearbyint(x)) integral = false;
  });
  if (!finite)
    fail("NonFiniteValue", "{}: sample {} is not a finite number (NaN or infinity)", v.source,
         bad_index);
  v.native_type = scalar_name(s.type);
  v.native_min = lo;
  v.native_max = hi;

  const std::string type = scalar_name(s.type);
  const std::string scale_text =
      !scaled ? std::string()
      : per_slice
          ? fmt::format("; value = stored * slope + intercept per slice ({})", s.scale_source)
          : fmt::format("; value = stored * {:g} + {:g} ({})", s.slope, s.inter, s.scale_source);

  Mode mode = Mode::quantise;
  double offset = 0.0;  // for Mode::offset, code = value - offset (offset is negative)
  int word_bits = 16;
  std::string why;  // reason for quantising integer data
  if (scalar_is_float(s.type) || (scaled && !integral)) {
    mode = Mode::quantise;
  } else if (!scaled) {
    switch (s.type) {
      case Scalar::u8:
        mode = Mode::direct;
        word_bits = 8;
        break;
      case Scalar::u16:
        mode = Mode::direct;
        break;
      case Scalar::i8:
        mode = Mode::offset;
        offset = -128;
        word_bits = 8;
        break;
      case Scalar::i16:
        mode = Mode::offset;
        offset = signed_offset(lo);
        break;
      case Scalar::u32:
        if (hi <= 65535)
          mode = Mode::direct;
        else
          why = "uint32 values exceed 16 bits";
        break;
      case Scalar::i32:
        if (lo >= -32768 && hi <= 32767) {
          mode = Mode::offset;
          offset = signed_offset(lo);
        } else
          why = "int32 values exceed the int16 range";
        break;
      default:
        break;
    }
  } else {  // scaled, integral values
    if (lo >= 0 && hi <= 255 && scalar_size(s.type) == 1) {
      mode = Mode::direct;
      word_bits = 8;
    } else if (lo >= 0 && hi <= 65535)
      mode = Mode::direct;
    else if (lo >= -32768 && hi <= 32767) {
      mode = Mode::offset;
      offset = signed_offset(lo);
    } else
      why = "rescaled values exceed 16 bits";
  }

  int value_bits = 0;
  if (mode == Mode::quantise) {
    const int n = options.float_bits;
    word_bits = n <= 8 ? 8 : 16;
    value_bits = n;
    const double levels = double((1u << n) - 1u);
    const double range = hi - lo;
    // Both ends are finite, but their difference can overflow (e.g. -1e308..1e308): the scale
    // would be infinite and every code 0. Refused rather than coded wrongly.
    if (!std::isfinite(range))
      fail("ValueOutOfRange",
           "{}: {} value range {:g}..{:g} is wider than a double can represent; cannot quantise",
           v.source, type, lo, hi);
    v.mapping.scale = range > 0 ? range / levels : 1.0;
    v.mapping.offset = lo;
    v.mapping.description =
        range > 0 ? fmt::format(
                        "code = round((value - {:g}) / {:g} * {}), value = code * {:.9g} + {:g} "
                        "({} range {:g}..{:g} quantised to {} bits{}){}",
                        lo, range, (1u << n) - 1u, v.mapping.scale, lo, type, lo, hi, n,
                        why.empty() ? "" : "; " + why, scale_text)
                  : fmt::format("code = 0 for the constant value {:g} ({} quantised to {} bits){}",
                                lo, type, n, scale_text);
    v.words.resize(s.count);
    const double k = range > 0 ? levels / range : 0.0;
    if (std::isfinite(k)) {
      for_each_stored(s, [&](std::size_t i, double stored) {
        const double x = value_of(i, stored);
        v.words[i] = static_cast<uint16_t>(std::lround((x - lo) * k));
      });
    } else {  // a subnormal range: levels / range overflows, (x - lo) / range does not
      for_each_stored(s, [&](std::size_t i, double stored) {
        const double x = value_of(i, stored);
        v.words[i] = static_cast<uint16_t>(std::lround((x - lo) / range * levels));
      });
    }
  } else {
    v.mapping.scale = 1.0;
    v.mapping.offset = offset;
    if (mode == Mode::direct || offset == 0.0)
      v.mapping.description = fmt::format("code = value ({}){}", type, scale_text);
    else if (word_bits == 8)  // int8 in 8-bit words
      v.mapping.description = fmt::format("code = value + {:g} ({} as offset binary)", -offset, type);
    else
      v.mapping.description = fmt::format("code = value + {:g} ({}{}, from the smallest value){}",
                                          -offset, scaled ? "rescaled " : "", type, scale_text);
    v.words.resize(s.count);
    for_each_stored(s, [&](std::size_t i, double stored) {
      const double x = value_of(i, stored);
      v.words[i] = static_cast<uint16_t>(std::llround(x - offset));
    });
  }
  const uint32_t max_code = mode == Mode::quantise
                                ? (1u << value_bits) - 1u
                                : static_cast<uint32_t>(std::llround(hi - offset));
  if (mode != Mode::quantise) value_bits = word_bits == 8 ? 8 : bits_for(max_code);
  if (s.value_bits > 0) {
    if (s.value_bits > word_bits)
      fail("BadArgument", "{}: value_bits {} exceeds the {}-bit voxel word", v.source, s.value_bits,
           word_bits);
    const uint32_t top = mode == Mode::quantise ? max_code : uint32_t(std::llround(hi - offset));
    if (bits_for(top) > s.value_bits)
      fail("ValueOutOfRange", "{}: code {} does not fit the declared {} value bits", v.source, top,
           s.value_bits);
    value_bits = s.value_bits;
  }
  v.word_bits = word_bits;
  v.value_bits = value_bits;
}

std::vector<uint8_t> read_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) fail("FileNotFound", "{}: no such file", file.string());
  if (std::filesystem::is_directory(file, ec))
    fail("UnsupportedFormat", "{}: is a directory, expected a file", file.string());
  // A FIFO or device (/dev/zero, /dev/stdin) has no size and could block or never end.
  if (!std::filesystem::is_regular_file(file, ec))
    fail("UnsupportedFormat", "{}: is not a regular file", file.string());
  std::ifstream in(file, std::ios::binary);
  if (!in) fail("ReadError", "{}: cannot open", file.string());
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (end < 0) fail("ReadError", "{}: cannot determine the file size", file.string());
  const auto size = static_cast<std::size_t>(end);
  in.seekg(0);
  std::vector<uint8_t> buf(size);
  if (size && !in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(size)))
    fail("ReadError", "{}: read failed", file.string());
  return buf;
}

std::size_t checked_voxel_count(const std::array<long long, 3>& dims, const std::string& source) {
  for (int a = 0; a < 3; ++a)
    if (dims[a] <= 0)
      fail("ImpossibleSize", "{}: dimension {} is {} (must be positive)", source, "xyz"[a],
           dims[a]);
  const long long limit = 1ll << 31;
  long long n = 1;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] >= limit || n > limit / dims[a])  // each dimension must also fit an int
      fail("ImpossibleSize", "{}: dims {}x{}x{} exceed 2^31 voxels", source, dims[0], dims[1],
           dims[2]);
    n *= dims[a];
  }
  return static_cast<std::size_t>(n);
}

// Deflate's densest code is a run of length-258 matches, each a length code and a distance
// code of at least 1 bit apiece in a dynamic Huffman block: 2 bits -> 258 bytes, i.e. at most
// 258 * 8 / 2 = 1032 output bytes per input byte. Block, zlib and gzip headers only add input.
// The constant covers a first literal and the partial byte at the end.
std::size_t max_inflated_size(std::size_t compressed) {
  constexpr std::size_t kMaxRatio = 1032;
  if (compressed > std::numeric_limits<std::size_t>::max() / kMaxRatio - 1024)
    return std::numeric_limits<std::size_t>::max();
  return compressed * kMaxRatio + 1024;
}

std::vector<uint8_t> inflate_exact(const uint8_t* data, std::size_t size, std::size_t expected,
                                   const std::string& source, const std::string& what) {
  if (expected > max_inflated_size(size))
    fail("TooLarge",
         "{}: the header claims {} bytes of {}, but its {} compressed bytes can inflate to at "
         "most {} (zlib's maximum ratio is 1032:1)",
         source, expected, what, size, max_inflated_size(size));
  std::vector<uint8_t> out(expected);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) fail("ReadError", "{}: zlib init failed", source);
  zs.next_in = const_cast<Bytef*>(data);
  zs.next_out = out.data();
  std::size_t in_left = size, out_left = expected;
  constexpr std::size_t kChunk = std::size_t(1) << 30;
  int rc = Z_OK;
  for (;;) {
    if (zs.avail_in == 0 && in_left) {
      zs.avail_in = static_cast<uInt>(std::min(in_left, kChunk));
      in_left -= zs.avail_in;
    }
    if (zs.avail_out == 0 && out_left) {
      zs.avail_out = static_cast<uInt>(std::min(out_left, kChunk));
      out_left -= zs.avail_out;
    }
    rc = inflate(&zs, Z_NO_FLUSH);
    if (rc == Z_STREAM_END) break;
    if (rc == Z_OK) continue;
    const bool out_full = zs.avail_out == 0 && out_left == 0;
    const bool in_empty = zs.avail_in == 0 && in_left == 0;
    const std::string msg = zs.msg ? zs.msg : "error";
    const std::size_t produced = static_cast<std::size_t>(zs.total_out);
    inflateEnd(&zs);
    if (rc == Z_BUF_ERROR && out_full)
      fail("MalformedFile", "{}: {} inflates to more than the expected {} bytes", source, what,
           expected);
    if (rc == Z_BUF_ERROR && in_empty)
      fail("TruncatedFile", "{}: {} ends after {} of {} bytes", source, what, produced, expected);
    fail("MalformedFile", "{}: {} is not a valid zlib/gzip stream ({})", source, what, msg);
  }
  const std::size_t produced = static_cast<std::size_t>(zs.total_out);
  inflateEnd(&zs);
  if (produced != expected)
    fail("TruncatedFile", "{}: {} holds {} of {} bytes", source, what, produced, expected);
  return out;
}

dmat4 make_correction(const dvec3& ax, const dvec3& ay, const dvec3& az, const dvec3& origin) {
  dmat4 m(1.0);
  m[0] = dvec4(ax, 0.0);
  m[1] = dvec4(ay, 0.0);
  m[2] = dvec4(az, 0.0);
  m[3] = dvec4(origin, 1.0);
  return m;
}

std::string excerpt(const std::string& s, std::size_t max) {
  if (s.size() <= max) return s;
  return s.substr(0, max) + "...";
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> split_ws(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    std::size_t j = i;
    while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_double(const std::string& s, double& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
}

bool parse_ll(const std::string& s, long long& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
}

std::vector<uint8_t> parse_ascii_samples(const char* begin, const char* end, std::size_t count,
                                         Scalar type, const std::string& source) {
  const std::size_t sz = scalar_size(type);
  const std::size_t avail = static_cast<std::size_t>(end - begin);
  // Each value takes at least one character and one separator (none after the last).
  if (count > 0 && avail < 2 * count - 1)
    fail("TruncatedFile",
         "{}: {} bytes of ASCII data cannot hold the {} values the header claims (each needs at "
         "least 2 bytes)",
         source, avail, count);
  double lo = 0, hi = 0;  // integer types: the representable range
  switch (type) {
    case Scalar::u8:
      hi = 255;
      break;
    case Scalar::i8:
      lo = -128, hi = 127;
      break;
    case Scalar::u16:
      hi = 65535;
      break;
    case Scalar::i16:
      lo = -32768, hi = 32767;
      break;
    case Scalar::u32:
      hi = 4294967295.0;
      break;
    case Scalar::i32:
      lo = -2147483648.0, hi = 2147483647.0;
      break;
    case Scalar::f32:
      lo = -double(std::numeric_limits<float>::max());
      hi = double(std::numeric_limits<float>::max());
      break;
    case Scalar::f64:
      lo = -std::numeric_limits<double>::max();
      hi = std::numeric_limits<double>::max();
      break;
  }
  const std::string tname = scalar_name(type);
  std::vector<uint8_t> out(count * sz);
  const char* p = begin;
  for (std::size_t i = 0; i < count; ++i) {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    if (p >= end)
      fail("TruncatedFile", "{}: ASCII data ends after {} of {} values", source, i, count);
    const char* q = p;
    while (q < end && !std::isspace(static_cast<unsigned char>(*q))) ++q;
    const std::string tok(p, q);
    const char* b = tok.data();
    const char* e = b + tok.size();
    if (b != e && *b == '+') ++b;
    double x = 0;
    const auto r = std::from_chars(b, e, x);
    if (r.ptr != e || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range))
      fail("MalformedFile", "{}: ASCII value {} '{}' is not a number ({})", source, i, excerpt(tok),
           tname);
    if (r.ec == std::errc::result_out_of_range)
      fail("ValueOutOfRange", "{}: ASCII value {} '{}' is outside the {} range", source, i,
           excerpt(tok), tname);
    if (!std::isfinite(x))
      fail("NonFiniteValue", "{}: ASCII value {} '{}' is not a finite number ({})", source, i,
           excerpt(tok), tname);
    if (!scalar_is_float(type) && x != std::nearbyint(x))
      fail("BadValue", "{}: ASCII value {} '{}' is not an integer, the type is {}", source, i,
           excerpt(tok), tname);
    if (x < lo || x > hi)
      fail("ValueOutOfRange", "{}: ASCII value {} '{}' is outside the {} range {:g}..{:g}", source,
           i, excerpt(tok), tname, lo, hi);
    uint8_t* dst = out.data() + i * sz;
    auto put = [&](auto val) { std::memcpy(dst, &val, sizeof val); };
    switch (type) {
      case Scalar::u8:
        put(static_cast<uint8_t>(x));
        break;
      case Scalar::i8:
        put(static_cast<int8_t>(x));
        break;
      case Scalar::u16:
        put(static_cast<uint16_t>(x));
        break;
      case Scalar::i16:
        put(static_cast<int16_t>(x));
        break;
      case Scalar::u32:
        put(static_cast<uint32_t>(x));
        break;
      case Scalar::i32:
        put(static_cast<int32_t>(x));
        break;
      case Scalar::f32:
        put(static_cast<float>(x));
        break;
      case Scalar::f64:
        put(x);
        break;
    }
    p = q;
  }
  return out;
}

}  // namespace vpsim::io
