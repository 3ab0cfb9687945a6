// Checks a DICOM file's byte stream before GDCM sees it. GDCM asserts (aborting the process) or
// reads past its buffers on some malformed files: a cut-off file, a bad VR in the meta header,
// an element longer than the file, Rows x Columns larger than the PixelData. This walk checks
// every element's header and length (nested sequences included), the meta group length, the
// transfer syntax and the image-pixel tags the reader relies on, so GDCM only reads files whose
// structure is sound.
#include <algorithm>
#include <cmath>
#include <cstring>

#include <zlib.h>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim::io {

namespace {

constexpr uint32_t kUndefined = 0xffffffffu;
constexpr int kMaxDepth = 32;

bool known_vr(char a, char b) {
  static const char* vrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD",
                              "IS", "LO", "LT", "OB", "OD", "OF", "OL", "OV", "OW",
                              "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM", "UC",
                              "UI", "UL", "UN", "UR", "US", "UT", "UV"};
  for (const char* v : vrs)
    if (v[0] == a && v[1] == b) return true;
  return false;
}

// VRs with 2 reserved bytes and a 32-bit length in explicit VR encodings.
bool long_vr(const std::string& vr) {
  static const char* vrs[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                              "SV", "UC", "UN", "UR", "UT", "UV"};
  for (const char* v : vrs)
    if (vr == v) return true;
  return false;
}

std::string tag_name(uint16_t g, uint16_t e) {
  return fmt::format("({:04X},{:04X})", g, e);
}

struct Walker {
  const std::vector<uint8_t>& buf;
  const std::string& source;
  bool explicit_vr = true;
  bool big_endian = false;
  bool encapsulated = false;  // compressed transfer syntax: PixelData is encapsulated
  DicomStreamInfo& info;

  uint16_t u16(std::size_t at, bool big) const {
    return big ? uint16_t(buf[at] << 8 | buf[at + 1]) : uint16_t(buf[at] | buf[at + 1] << 8);
  }
  uint32_t u32(std::size_t at, bool big) const {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= uint32_t(buf[at + k]) << (big ? 24 - 8 * k : 8 * k);
    return v;
  }
  void need(std::size_t pos, std::size_t n, std::size_t end, const char* what) const {
    if (n > end - pos)
      fail("TruncatedFile", "{}: file ends inside {} at byte {} ({} bytes needed, {} left)", source,
           what, pos, n, end - pos);
  }

  // Reads one element header at pos; returns the value length and advances pos to the value.
  uint32_t header(std::size_t& pos, std::size_t end, bool expl, bool big, uint16_t& g, uint16_t& e,
                  std::string& vr) const {
    need(pos, 8, end, "an element header");
    g = u16(pos, big);
    e = u16(pos + 2, big);
    if (g == 0xfffe) {  // item / delimiters: no VR, 32-bit length
      const uint32_t len = u32(pos + 4, big);
      pos += 8;
      vr.clear();
      return len;
    }
    if (!expl) {
      const uint32_t len = u32(pos + 4, big);
      pos += 8;
      vr.clear();
      return len;
    }
    const char a = static_cast<char>(buf[pos + 4]), b = static_cast<char>(buf[pos + 5]);
    if (!known_vr(a, b))
      fail("MalformedFile", "{}: element {} at byte {} has the invalid VR 0x{:02x}{:02x}", source,
           tag_name(g, e), pos, uint8_t(a), uint8_t(b));
    vr = std::string{a, b};
    if (long_vr(vr)) {
      need(pos, 12, end, "an element header");
      const uint32_t len = u32(pos + 8, big);
      pos += 12;
      return len;
    }
    const uint32_t len = u16(pos + 6, big);
    pos += 8;
    return len;
  }

  // Elements of a data set in [pos, end); returns at `end`, or after an item delimiter when
  // `until_delimiter` (an undefined-length item).
  std::size_t dataset(std::size_t pos, std::size_t end, int depth, bool until_delimiter) {
    if (depth > kMaxDepth)
      fail("MalformedFile", "{}: sequences nested deeper than {}", source, kMaxDepth);
    while (pos < end) {
      const std::size_t at = pos;
      uint16_t g, e;
      std::string vr;
      const uint32_t len = header(pos, end, explicit_vr, big_endian, g, e, vr);
      if (g == 0xfffe) {
        if (e == 0xe00d && until_delimiter) return pos;
        fail("MalformedFile", "{}: unexpected item tag {} at byte {}", source, tag_name(g, e), at);
      }
      if (g == 0x0002)
        fail("MalformedFile", "{}: meta element {} at byte {} inside the data set", source,
             tag_name(g, e), at);
      if (g == 0x7fe0 && e == 0x0010 && len == kUndefined) {
        if (!encapsulated)
          fail("UnsupportedFormat",
               "{}: PixelData is encapsulated (undefined length) under an uncompressed transfer "
               "syntax",
               source);
        if (vr != "OB" && vr != "OW" && vr != "UN")
          fail("MalformedFile", "{}: encapsulated PixelData at byte {} has the VR {} (OB needed)",
               source, at, vr.empty() ? "implicit" : vr);
        pos = fragments(pos, end, depth == 0);
        continue;
      }
      if (g == 0x7fe0 && e == 0x0010 && encapsulated && depth == 0)
        fail("MalformedFile",
             "{}: PixelData at byte {} has a defined length ({} bytes) under the compressed "
             "transfer syntax {}; compressed pixel data must be encapsulated",
             source, at, len, info.transfer_syntax);
      // Implicit VR has no VR to say "sequence": an undefined length, or a value opening with
      // an item tag (as GDCM guesses too), is walked as one.
      const bool sq = vr == "SQ" ||
                      (!explicit_vr && (len == kUndefined || (len >= 8 && len <= end - pos &&
                                                              u16(pos, big_endian) == 0xfffe &&
                                                              u16(pos + 2, big_endian) == 0xe000)));
      if (len == kUndefined) {
        if (!sq)
          fail("UnsupportedFormat",
               "{}: element {} (VR {}) at byte {} has undefined length (encapsulated or "
               "unknown-VR sequences are not read)",
               source, tag_name(g, e), vr.empty() ? "implicit" : vr, at);
        pos = sequence(pos, end, depth + 1, true);
        continue;
      }
      if (len > end - pos)
        fail("TruncatedFile", "{}: element {} at byte {} claims {} bytes, {} remain", source,
             tag_name(g, e), at, len, end - pos);
      if (sq) {
        sequence(pos, pos + len, depth + 1, false);
      } else if (depth == 0) {
        record(g, e, pos, len);
      }
      pos += len;
    }
    if (until_delimiter)
      fail("TruncatedFile", "{}: file ends inside an undefined-length item", source);
    return pos;
  }

  // Encapsulated PixelData from its first item to after the sequence delimiter: a Basic Offset
  // Table item (a multiple of 4 bytes of offsets, ascending, each starting a fragment), then one
  // or more fragment items of defined length inside the file, then (FFFE,E0DD) of length 0.
  std::size_t fragments(std::size_t pos, std::size_t end, bool top) {
    const std::size_t start = pos;
    need(pos, 8, end, "the Basic Offset Table item of the encapsulated PixelData");
    if (u16(pos, false) != 0xfffe || u16(pos + 2, false) != 0xe000)
      fail("MalformedFile",
           "{}: encapsulated PixelData at byte {} does not start with the Basic Offset Table item "
           "(found {})",
           source, pos, tag_name(u16(pos, false), u16(pos + 2, false)));
    const uint32_t bot = u32(pos + 4, false);
    if (bot == kUndefined || bot % 4 != 0)
      fail("MalformedFile",
           "{}: Basic Offset Table at byte {} has length {} (a multiple of 4 is needed)", source,
           pos, bot);
    if (bot > end - pos - 8)
      fail("TruncatedFile", "{}: Basic Offset Table at byte {} claims {} bytes, {} remain", source,
           pos, bot, end - pos - 8);
    const std::size_t bot_at = pos + 8;
    pos = bot_at + bot;
    std::vector<uint64_t> starts;  // fragment offsets from the first fragment item
    uint64_t fragment_bytes = 0;
    while (true) {
      const std::size_t at = pos;
      if (end - pos < 8)
        fail("TruncatedFile",
             "{}: file ends inside the encapsulated PixelData at byte {} (fragment {} or the "
             "sequence delimiter expected)",
             source, pos, starts.size() + 1);
      const uint16_t g = u16(pos, false), e = u16(pos + 2, false);
      const uint32_t len = u32(pos + 4, false);
      pos += 8;
      if (g == 0xfffe && e == 0xe0dd) {
        if (len != 0)
          fail("MalformedFile", "{}: sequence delimiter at byte {} has length {} (0 needed)",
               source, at, len);
        break;
      }
      if (g != 0xfffe || e != 0xe000)
        fail("MalformedFile",
             "{}: expected a fragment item or the sequence delimiter in the encapsulated PixelData "
             "at byte {}, found {}",
             source, at, tag_name(g, e));
      if (len == kUndefined)
        fail("MalformedFile", "{}: fragment {} at byte {} has undefined length", source,
             starts.size() + 1, at);
      if (len > end - pos)
        fail("TruncatedFile", "{}: fragment {} at byte {} claims {} bytes, {} remain", source,
             starts.size() + 1, at, len, end - pos);
      starts.push_back(at - (bot_at + bot));
      fragment_bytes += len;
      pos += len;
    }
    if (starts.empty())
      fail("MalformedFile", "{}: encapsulated PixelData at byte {} holds no fragment", source,
           start);
    uint64_t prev = 0;
    for (uint32_t k = 0; k < bot / 4; ++k) {
      const uint64_t off = u32(bot_at + 4 * k, false);
      if ((k > 0 && off <= prev) || std::find(starts.begin(), starts.end(), off) == starts.end())
        fail("MalformedFile",
             "{}: Basic Offset Table entry {} ({}) is not the start of a fragment, or not after "
             "the entry before it",
             source, k, off);
      prev = off;
    }
    if (top) {
      info.have_pixels = true;
      info.encapsulated = true;
      info.fragments = starts.size();
      info.fragment_bytes = fragment_bytes;
      info.offset_table_entries = bot / 4;
    }
    return pos;
  }

  std::size_t sequence(std::size_t pos, std::size_t end, int depth, bool undefined) {
    while (pos < end) {
      const std::size_t at = pos;
      need(pos, 8, end, "a sequence item");
      const uint16_t g = u16(pos, big_endian), e = u16(pos + 2, big_endian);
      const uint32_t len = u32(pos + 4, big_endian);
      pos += 8;
      if (g == 0xfffe && e == 0xe0dd && undefined) return pos;
      if (g != 0xfffe || e != 0xe000)
        fail("MalformedFile", "{}: expected a sequence item at byte {}, found {}", source, at,
             tag_name(g, e));
      if (len == kUndefined) {
        pos = dataset(pos, end, depth, true);
      } else {
        if (len > end - pos)
          fail("TruncatedFile", "{}: sequence item at byte {} claims {} bytes, {} remain", source,
               at, len, end - pos);
        dataset(pos, pos + len, depth, false);
        pos += len;
      }
    }
    if (undefined)
      fail("TruncatedFile", "{}: file ends inside an undefined-length sequence", source);
    return pos;
  }

  // Geometry and rescale strings (DS) GDCM would replace by defaults when unparsable: they
  // must hold the right count of finite numbers; orientation not degenerate, spacing positive.
  void check_ds(uint16_t g, uint16_t e, const std::string& raw) const {
    const std::string text = trim(raw);
    if (text.empty()) return;  // absent in effect: GDCM's documented defaults apply
    const char* name = g == 0x0020
                           ? (e == 0x0032 ? "ImagePositionPatient" : "ImageOrientationPatient")
                       : e == 0x0030 ? "PixelSpacing"
                       : e == 0x1052 ? "RescaleIntercept"
                                     : "RescaleSlope";
    const std::size_t want = g == 0x0020 ? (e == 0x0032 ? 3 : 6) : e == 0x0030 ? 2 : 1;
    std::vector<double> v;
    std::size_t a = 0;
    while (true) {
      const std::size_t b = text.find('\\', a);
      const std::string part = trim(text.substr(a, b == std::string::npos ? b : b - a));
      double x = 0;
      if (!parse_double(part, x) || !std::isfinite(x))
        fail("MalformedFile", "{}: {} {} '{}' is not a list of finite numbers", source, name,
             tag_name(g, e), excerpt(text));
      v.push_back(x);
      if (b == std::string::npos) break;
      a = b + 1;
    }
    if (v.size() != want)
      fail("MalformedFile", "{}: {} '{}' has {} values, needs {}", source, name, excerpt(text),
           v.size(), want);
    if (e == 0x0030 && !(v[0] > 0 && v[1] > 0))
      fail("MalformedFile", "{}: PixelSpacing '{}' (must be positive)", source, excerpt(text));
    if (e == 0x0037) {
      const double cx = v[1] * v[5] - v[2] * v[4], cy = v[2] * v[3] - v[0] * v[5],
                   cz = v[0] * v[4] - v[1] * v[3];
      if (!(std::sqrt(cx * cx + cy * cy + cz * cz) > 1e-6))
        fail("MalformedFile",
             "{}: ImageOrientationPatient '{}': row and column are parallel or zero", source,
             excerpt(text));
    }
  }

  unsigned us_value(uint16_t g, uint16_t e, std::size_t pos, uint32_t len) const {
    if (len != 2)
      fail("MalformedFile", "{}: element {} has {} bytes, a US value needs 2", source,
           tag_name(g, e), len);
    return u16(pos, big_endian);
  }

  void record(uint16_t g, uint16_t e, std::size_t pos, uint32_t len) {
    if (g == 0x0028) {
      switch (e) {
        case 0x0002:
          info.samples_per_pixel = us_value(g, e, pos, len);
          break;
        case 0x0010:
          info.rows = us_value(g, e, pos, len);
          info.have_rows = true;
          break;
        case 0x0011:
          info.columns = us_value(g, e, pos, len);
          info.have_columns = true;
          break;
        case 0x0100:
          info.bits_allocated = us_value(g, e, pos, len);
          break;
        case 0x0101:
          info.bits_stored = us_value(g, e, pos, len);
          break;
        case 0x0103:
          info.pixel_representation = us_value(g, e, pos, len);
          break;
        case 0x0008: {
          const std::string t =
              trim(std::string(reinterpret_cast<const char*>(buf.data()) + pos, len));
          long long f = 0;
          if (!parse_ll(t, f))
            fail("MalformedFile", "{}: NumberOfFrames '{}' is not an integer", source, excerpt(t));
          info.frames = f;
          break;
        }
        case 0x0030:
        case 0x1052:
        case 0x1053:
          check_ds(g, e, std::string(reinterpret_cast<const char*>(buf.data()) + pos, len));
          break;
        default:
          break;
      }
    } else if (g == 0x0020 && (e == 0x0032 || e == 0x0037)) {
      check_ds(g, e, std::string(reinterpret_cast<const char*>(buf.data()) + pos, len));
    } else if (g == 0x7fe0 && e == 0x0010) {
      info.have_pixels = true;
      info.pixel_length = len;
    } else if (g == 0x0008 && e == 0x0016) {
      info.sop_class = uid_value(pos, len);
    }
  }

  std::string uid_value(std::size_t pos, uint32_t len) const {
    std::string uid(reinterpret_cast<const char*>(buf.data()) + pos, std::min<uint32_t>(len, 64));
    while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
    return uid;
  }
};

// The compressed transfer syntaxes GDCM decodes (in a child process, see dicom.cpp).
const char* compressed_name(const std::string& uid) {
  static const std::pair<const char*, const char*> names[] = {
      {"1.2.840.10008.1.2.5", "RLE lossless"},
      {"1.2.840.10008.1.2.4.50", "JPEG baseline"},
      {"1.2.840.10008.1.2.4.51", "JPEG extended"},
      {"1.2.840.10008.1.2.4.57", "JPEG lossless"},
      {"1.2.840.10008.1.2.4.70", "JPEG lossless SV1"},
      {"1.2.840.10008.1.2.4.80", "JPEG-LS lossless"},
      {"1.2.840.10008.1.2.4.81", "JPEG-LS near-lossless"},
      {"1.2.840.10008.1.2.4.90", "JPEG 2000 lossless"},
      {"1.2.840.10008.1.2.4.91", "JPEG 2000"}};
  for (const auto& [u, n] : names)
    if (uid == u) return n;
  return nullptr;
}

// The raw deflate stream from `pos` to the end of the file, inflated to at most
// max_inflated_size() of its bytes (TooLarge beyond: a deflate bomb), TruncatedFile when it
// ends early, MalformedFile when it is not deflate data.
std::vector<uint8_t> inflate_dataset(const std::vector<uint8_t>& buf, std::size_t pos,
                                     const std::string& source) {
  const std::size_t in_size = buf.size() - pos;
  const std::size_t cap = max_inflated_size(in_size);
  z_stream z{};
  if (inflateInit2(&z, -15) != Z_OK)
    fail("ReadError", "{}: cannot start inflating the deflated data set", source);
  std::vector<uint8_t> out;
  z.next_in = const_cast<Bytef*>(buf.data() + pos);
  int r = Z_OK;
  std::size_t done = 0;
  while (r != Z_STREAM_END) {
    if (out.size() - z.total_out == 0) {
      if (out.size() >= cap) {
        inflateEnd(&z);
        fail("TooLarge", "{}: the deflated data set ({} bytes) inflates to more than {} bytes",
             source, in_size, cap);
      }
      out.resize(std::min(cap, std::max<std::size_t>(out.size() * 2, 1 << 16)));
    }
    const std::size_t in_left = in_size - done;
    z.avail_in = uInt(std::min<std::size_t>(in_left, 1u << 30));
    z.next_out = out.data() + z.total_out;
    z.avail_out = uInt(std::min<std::size_t>(out.size() - z.total_out, 1u << 30));
    const uLong before = z.total_in;
    r = inflate(&z, Z_NO_FLUSH);
    done += z.total_in - before;
    if (r == Z_STREAM_END) break;
    if (r == Z_BUF_ERROR && done == in_size) {
      inflateEnd(&z);
      fail("TruncatedFile", "{}: the deflated data set ends inside its deflate stream", source);
    }
    if (r != Z_OK && r != Z_BUF_ERROR) {
      const std::string msg = z.msg ? z.msg : "error " + std::to_string(r);
      inflateEnd(&z);
      fail("MalformedFile", "{}: the deflated data set is not a deflate stream ({})", source, msg);
    }
  }
  out.resize(z.total_out);
  inflateEnd(&z);
  return out;
}

// A preamble-less (ACR-NEMA style) file must open with a plausible data-set element: an even
// group, 0002 (a meta group without preamble) or at least 0008, that is not an item tag.
bool plausible_first_element(const std::vector<uint8_t>& buf) {
  if (buf.size() < 8) return false;
  const uint16_t g = uint16_t(buf[0] | buf[1] << 8);
  return g % 2 == 0 && (g == 0x0002 || g >= 0x0008) && g != 0xfffe;
}

}  // namespace

DicomStreamInfo check_dicom_stream(const std::vector<uint8_t>& buf, const std::string& source,
                                   bool allow_non_image) {
  DicomStreamInfo info;
  Walker w{buf, source, true, false, false, info};
  std::size_t pos = 132;
  if (buf.size() < 132 || std::memcmp(buf.data() + 128, "DICM", 4) != 0) {
    // No preamble: an old ACR-NEMA style export, read as a data set from byte 0 (a meta group
    // there is read too); anything else is not DICOM.
    if (!plausible_first_element(buf)) {
      if (buf.size() < 132)
        fail("TruncatedFile", "{}: {} bytes, shorter than the 128-byte preamble and 'DICM'", source,
             buf.size());
      fail("MalformedFile",
           "{}: no 'DICM' after the 128-byte preamble, and byte 0 does not start a data set",
           source);
    }
    pos = 0;
    info.no_preamble = true;
  }

  // File meta group 0002: always explicit VR little endian.
  std::size_t meta_end = 0;  // from (0002,0000) when present
  bool have_ts = false, have_meta = false;
  std::string media_sop_class;
  while (pos + 2 <= buf.size() && w.u16(pos, false) == 0x0002) {
    have_meta = true;
    const std::size_t at = pos;
    uint16_t g, e;
    std::string vr;
    const uint32_t len = w.header(pos, buf.size(), true, false, g, e, vr);
    if (len == kUndefined || len > buf.size() - pos)
      fail(len == kUndefined ? "MalformedFile" : "TruncatedFile",
           "{}: meta element {} at byte {} claims {} bytes, {} remain", source, tag_name(g, e), at,
           len, buf.size() - pos);
    if (e == 0x0000) {
      if (len != 4)
        fail("MalformedFile", "{}: meta group length has {} bytes (UL needs 4)", source, len);
      const uint32_t gl = w.u32(pos, false);
      if (gl > buf.size() - pos - 4)
        fail("TruncatedFile", "{}: meta group length {} runs past the end of the file", source, gl);
      meta_end = pos + 4 + gl;
    } else if (e == 0x0010) {
      std::string uid(reinterpret_cast<const char*>(buf.data()) + pos, len);
      while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
      info.transfer_syntax = uid;
      have_ts = true;
    } else if (e == 0x0002) {
      media_sop_class = w.uid_value(pos, len);
    }
    pos += len;
    if (meta_end && pos > meta_end)
      fail("MalformedFile", "{}: meta element {} runs past the meta group length", source,
           tag_name(g, e));
  }
  if (meta_end && pos != meta_end)
    fail("MalformedFile", "{}: meta group length says it ends at byte {}, its elements at {}",
         source, meta_end, pos);
  if (!have_ts && (have_meta || !info.no_preamble))
    fail("MalformedFile", "{}: no TransferSyntaxUID (0002,0010) in the meta", source);
  if (!have_ts) {
    // No meta at all: implicit VR little endian (ACR-NEMA), or explicit VR little endian when
    // the first element carries a VR.
    if (pos + 8 > buf.size())
      fail("TruncatedFile", "{}: {} bytes after the meta, not even one element", source,
           buf.size() - pos);
    const bool expl = known_vr(char(buf[pos + 4]), char(buf[pos + 5]));
    info.transfer_syntax = expl ? "1.2.840.10008.1.2.1" : "1.2.840.10008.1.2";
  }

  const std::string& ts = info.transfer_syntax;
  if (ts == "1.2.840.10008.1.2") {
    w.explicit_vr = false;
  } else if (ts == "1.2.840.10008.1.2.1") {
  } else if (ts == "1.2.840.10008.1.2.2") {
    w.big_endian = true;
  } else if (ts == "1.2.840.10008.1.2.1.99") {
    // Deflated: the data set after the meta is one raw deflate stream of explicit VR LE. It is
    // inflated here and walked like any other; GDCM reads it in the decoding child.
    info.compressed = "deflated explicit VR little endian";
    info.deflated = true;
    const std::vector<uint8_t> inflated = inflate_dataset(buf, pos, source);
    Walker wi{inflated, source, true, false, false, info};
    wi.dataset(0, inflated.size(), 0, false);
  } else if (const char* name = compressed_name(ts)) {
    w.encapsulated = true;
    info.compressed = name;
  } else {
    fail("UnsupportedFormat",
         "{}: transfer syntax {} (unknown) is not supported; read are uncompressed "
         "implicit/explicit VR little endian, explicit VR big endian, deflated explicit VR "
         "little endian, RLE, JPEG, JPEG-LS and JPEG 2000",
         source, excerpt(ts, 64));
  }
  if (!info.deflated) w.dataset(pos, buf.size(), 0, false);

  if (info.sop_class.empty()) info.sop_class = media_sop_class;
  if (allow_non_image && (!info.have_pixels || info.sop_class == kDicomDirSopClass ||
                          media_sop_class == kDicomDirSopClass)) {
    info.non_image = true;
    return info;
  }

  // The image-pixel module, as the reader relies on it.
  if (!info.have_pixels) fail("MalformedFile", "{}: no PixelData (7FE0,0010)", source);
  if (!info.have_rows || !info.have_columns || info.rows == 0 || info.columns == 0)
    fail("MalformedFile", "{}: Rows {} x Columns {} (both must be present and positive)", source,
         info.rows, info.columns);
  if (info.samples_per_pixel != 1)
    fail("UnsupportedFormat", "{}: SamplesPerPixel {} (only greyscale, 1, is supported)", source,
         info.samples_per_pixel);
  if (info.bits_allocated != 8 && info.bits_allocated != 16 && info.bits_allocated != 32)
    fail("UnsupportedFormat", "{}: BitsAllocated {} (8, 16 or 32 are supported)", source,
         info.bits_allocated);
  if (info.bits_stored == 0) info.bits_stored = info.bits_allocated;
  if (info.bits_stored > info.bits_allocated)
    fail("MalformedFile", "{}: BitsStored {} exceeds BitsAllocated {}", source, info.bits_stored,
         info.bits_allocated);
  if (info.pixel_representation > 1)
    fail("MalformedFile", "{}: PixelRepresentation {} (0 or 1)", source, info.pixel_representation);
  if (info.frames < 1)
    fail("MalformedFile", "{}: NumberOfFrames {} (must be at least 1)", source, info.frames);
  if (info.frames > 1)
    fail("UnsupportedFormat", "{}: multi-frame image ({} frames) not supported", source,
         info.frames);
  const uint64_t need = uint64_t(info.rows) * info.columns * (info.bits_allocated / 8) *
                        info.samples_per_pixel * uint64_t(info.frames);
  const uint64_t padded = need + (need % 2);  // element values have even length
  info.pixel_bytes = static_cast<std::size_t>(need);
  if (info.encapsulated) return info;  // the decoder's output is checked against need
  if (info.pixel_length < need)
    fail("TruncatedFile", "{}: PixelData holds {} bytes, Rows {} x Columns {} x {} bytes needs {}",
         source, info.pixel_length, info.rows, info.columns, info.bits_allocated / 8, need);
  if (info.pixel_length > padded)
    fail("MalformedFile",
         "{}: PixelData holds {} bytes, more than Rows {} x Columns {} x {} bytes = {}", source,
         info.pixel_length, info.rows, info.columns, info.bits_allocated / 8, need);
  info.pixel_bytes = static_cast<std::size_t>(need);
  return info;
}

}  // namespace vpsim::io
