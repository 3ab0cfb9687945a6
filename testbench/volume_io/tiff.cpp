// TIFF stack reader through libtiff: one multi-page file (.tif/.tiff, each page a z-slice) or a
// directory of single-page TIFF slices in natural name order. Greyscale pages only (one sample
// per pixel, 8/16/32-bit integers, 32/64-bit floats), in strips, uncompressed or LZW, Deflate,
// PackBits or ZSTD; every page the same size and type. Spacing from XResolution/YResolution and
// ResolutionUnit (and ImageJ's unit and z spacing in ImageDescription). libtiff's messages are
// caught per file and never reach stderr; its errors become vpsim errors.
#include <tiffio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

// ---- libtiff on an in-memory file, with its messages captured

struct MemFile {
  std::vector<uint8_t> bytes;
  uint64_t pos = 0;
  std::string first_error;            // libtiff's first error message on this file
  std::vector<std::string> warnings;  // its warnings (at most a few kept)
  std::size_t warning_count = 0;
};

tmsize_t mem_read(thandle_t h, void* dst, tmsize_t n) {
  auto* f = static_cast<MemFile*>(h);
  if (n <= 0 || f->pos >= f->bytes.size()) return 0;
  const uint64_t k = std::min<uint64_t>(uint64_t(n), f->bytes.size() - f->pos);
  std::memcpy(dst, f->bytes.data() + f->pos, k);
  f->pos += k;
  return tmsize_t(k);
}
tmsize_t mem_write(thandle_t, void*, tmsize_t) {
  return -1;
}
toff_t mem_seek(thandle_t h, toff_t off, int whence) {
  auto* f = static_cast<MemFile*>(h);
  uint64_t base = 0;
  if (whence == SEEK_CUR)
    base = f->pos;
  else if (whence == SEEK_END)
    base = f->bytes.size();
  else if (whence != SEEK_SET)
    return toff_t(-1);
  if (off > std::numeric_limits<uint64_t>::max() - base) return toff_t(-1);
  f->pos = base + off;  // beyond the end is allowed (reads there return nothing)
  return f->pos;
}
int mem_close(thandle_t) {
  return 0;
}
toff_t mem_size(thandle_t h) {
  return static_cast<MemFile*>(h)->bytes.size();
}
int mem_map(thandle_t h, void** base, toff_t* size) {
  auto* f = static_cast<MemFile*>(h);
  *base = f->bytes.data();
  *size = f->bytes.size();
  return 1;
}
void mem_unmap(thandle_t, void*, toff_t) {}

std::string vformat(const char* module, const char* fmt, va_list ap) {
  char text[512];
  std::vsnprintf(text, sizeof text, fmt, ap);
  std::string s = module && *module ? std::string(module) + ": " + text : std::string(text);
  return printable(s, 200);
}

int on_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* f = static_cast<MemFile*>(user);
  const std::string s = vformat(module, fmt, ap);
  if (f->first_error.empty()) f->first_error = s;
  return 1;  // handled: the global handler (stderr) is not called
}

int on_warning(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* f = static_cast<MemFile*>(user);
  const std::string s = vformat(module, fmt, ap);
  // Private tags (ImageJ's, GeoTIFF, ...) are not an issue for the voxels.
  if (s.find("Unknown field with tag") != std::string::npos) return 1;
  ++f->warning_count;
  if (f->warnings.size() < 3) f->warnings.push_back(s);
  return 1;
}

// The process-wide handlers write to stderr; messages that do not come through a file's own
// handlers (none should) are dropped instead.
void silence_libtiff() {
  static std::once_flag once;
  std::call_once(once, [] {
    TIFFSetErrorHandler(nullptr);
    TIFFSetWarningHandler(nullptr);
  });
}

// The largest single allocation libtiff may make for one file (directory arrays, codec state);
// the voxels are decoded into the reader's own buffer.
constexpr tmsize_t kMaxLibtiffAlloc = tmsize_t(256) << 20;

struct TiffCloser {
  void operator()(TIFF* t) const { TIFFClose(t); }
};
using TiffPtr = std::unique_ptr<TIFF, TiffCloser>;

TiffPtr open_tiff(MemFile& f, const std::string& source) {
  silence_libtiff();
  const auto& b = f.bytes;
  const bool classic_le = b.size() >= 4 && std::memcmp(b.data(), "II*\0", 4) == 0;
  const bool classic_be = b.size() >= 4 && std::memcmp(b.data(), "MM\0*", 4) == 0;
  const bool big_le = b.size() >= 4 && std::memcmp(b.data(), "II+\0", 4) == 0;
  const bool big_be = b.size() >= 4 && std::memcmp(b.data(), "MM\0+", 4) == 0;
  if (!classic_le && !classic_be && !big_le && !big_be) {
    if (b.size() < 4)
      fail("TruncatedFile", "{}: {} bytes, too short for a TIFF header", source, b.size());
    fail("MalformedFile", "{}: not a TIFF file (no 'II*' or 'MM*' byte-order mark)", source);
  }
  const std::size_t header = classic_le || classic_be ? 8 : 16;
  if (b.size() < header)
    fail("TruncatedFile", "{}: {} bytes, shorter than the {}-byte TIFF header", source, b.size(),
         header);
  TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
  if (!opts) fail("ReadError", "{}: libtiff could not allocate its options", source);
  TIFFOpenOptionsSetMaxSingleMemAlloc(opts, kMaxLibtiffAlloc);
  TIFFOpenOptionsSetErrorHandlerExtR(opts, on_error, &f);
  TIFFOpenOptionsSetWarningHandlerExtR(opts, on_warning, &f);
  TIFF* t = TIFFClientOpenExt(source.c_str(), "r", &f, mem_read, mem_write, mem_seek, mem_close,
                              mem_size, mem_map, mem_unmap, opts);
  TIFFOpenOptionsFree(opts);
  if (!t)
    fail("MalformedFile", "{}: libtiff cannot read the file ({})", source,
         f.first_error.empty() ? std::string("no first directory") : f.first_error);
  return TiffPtr(t);
}

// ---- pages

const char* compression_name(uint16_t c) {
  switch (c) {
    case COMPRESSION_NONE:
      return "none";
    case COMPRESSION_CCITTRLE:
      return "CCITT RLE";
    case COMPRESSION_CCITTFAX3:
      return "CCITT Group 3";
    case COMPRESSION_CCITTFAX4:
      return "CCITT Group 4";
    case COMPRESSION_LZW:
      return "LZW";
    case COMPRESSION_OJPEG:
      return "old-style JPEG";
    case COMPRESSION_JPEG:
      return "JPEG";
    case COMPRESSION_ADOBE_DEFLATE:
      return "Adobe Deflate";
    case COMPRESSION_DEFLATE:
      return "Deflate";
    case COMPRESSION_PACKBITS:
      return "PackBits";
    case COMPRESSION_JBIG:
      return "JBIG";
    case COMPRESSION_LZMA:
      return "LZMA";
    case COMPRESSION_ZSTD:
      return "ZSTD";
    case COMPRESSION_WEBP:
      return "WebP";
    case COMPRESSION_LERC:
      return "LERC";
    case COMPRESSION_JP2000:
      return "JPEG 2000";
    default:
      return "unknown";
  }
}

// The most bytes `compressed` bytes of a strip can decode to, per compression (0 when the
// compression is not read):
// - none: the bytes themselves;
// - PackBits: a 2-byte run gives at most 128 bytes, 64 per byte;
// - LZW: every code is at least 9 bits and emits at most one table string; the table holds
//   4096 entries, entry k (from 258 on) at most k - 256 bytes long, so at most 3839 bytes per
//   9 bits: 3412.4 per byte (3413);
// - Deflate: 1032 per byte (max_inflated_size, io_common.cpp);
// - ZSTD: a block regenerates at most 128 KiB and needs at least 4 bytes (3-byte header and one
//   byte of an RLE block): 32768 per byte.
// Each adds a constant for a partial run at the end.
uint64_t max_decoded(uint16_t compression, uint64_t compressed) {
  auto mul = [&](uint64_t ratio, uint64_t extra) {
    if (compressed > (std::numeric_limits<uint64_t>::max() - extra) / ratio)
      return std::numeric_limits<uint64_t>::max();
    return compressed * ratio + extra;
  };
  switch (compression) {
    case COMPRESSION_NONE:
      return compressed;
    case COMPRESSION_PACKBITS:
      return mul(64, 128);
    case COMPRESSION_LZW:
      return mul(3413, 4096);
    case COMPRESSION_ADOBE_DEFLATE:
    case COMPRESSION_DEFLATE:
      return max_inflated_size(std::size_t(compressed));
    case COMPRESSION_ZSTD:
      return mul(32768, 131072);
    default:
      return 0;
  }
}

struct Page {
  tdir_t dir = 0;  // libtiff directory index
  uint32_t width = 0, height = 0;
  uint16_t bits = 0, format = SAMPLEFORMAT_UINT, compression = COMPRESSION_NONE;
  uint16_t photometric = PHOTOMETRIC_MINISBLACK;
  bool have_photometric = false;
  uint32_t rows_per_strip = 0;
  uint32_t strips = 0;
  uint64_t compressed_bytes = 0;
  // Spacing sources (first page of a file).
  bool have_xres = false, have_yres = false;
  float xres = 0, yres = 0;
  uint16_t res_unit = RESUNIT_INCH;
  std::string description;
  uint16_t orientation = ORIENTATION_TOPLEFT;
};

bool scalar_of(uint16_t bits, uint16_t format, Scalar& out) {
  if (format == SAMPLEFORMAT_UINT) {
    if (bits == 8)
      out = Scalar::u8;
    else if (bits == 16)
      out = Scalar::u16;
    else if (bits == 32)
      out = Scalar::u32;
    else
      return false;
  } else if (format == SAMPLEFORMAT_INT) {
    if (bits == 8)
      out = Scalar::i8;
    else if (bits == 16)
      out = Scalar::i16;
    else if (bits == 32)
      out = Scalar::i32;
    else
      return false;
  } else if (format == SAMPLEFORMAT_IEEEFP) {
    if (bits == 32)
      out = Scalar::f32;
    else if (bits == 64)
      out = Scalar::f64;
    else
      return false;
  } else {
    return false;
  }
  return true;
}

const char* format_name(uint16_t f) {
  switch (f) {
    case SAMPLEFORMAT_UINT:
      return "unsigned integer";
    case SAMPLEFORMAT_INT:
      return "signed integer";
    case SAMPLEFORMAT_IEEEFP:
      return "IEEE float";
    case SAMPLEFORMAT_VOID:
      return "untyped";
    case SAMPLEFORMAT_COMPLEXINT:
      return "complex integer";
    case SAMPLEFORMAT_COMPLEXIEEEFP:
      return "complex float";
    default:
      return "unknown";
  }
}

// Reads and checks the current directory of `t`. `what` names the page in messages.
Page read_page(TIFF* t, MemFile& f, tdir_t dir, const std::string& what) {
  Page p;
  p.dir = dir;
  if (!TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &p.width) ||
      !TIFFGetField(t, TIFFTAG_IMAGELENGTH, &p.height))
    fail("MalformedFile", "{}: no ImageWidth/ImageLength", what);
  if (p.width == 0 || p.height == 0)
    fail("ImpossibleSize", "{}: {}x{} pixels (both must be positive)", what, p.width, p.height);
  uint16_t spp = 1;
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
  uint16_t photometric = 0;
  p.have_photometric = TIFFGetField(t, TIFFTAG_PHOTOMETRIC, &photometric) == 1;
  if (p.have_photometric) p.photometric = photometric;
  if (spp != 1)
    fail("UnsupportedFormat",
         "{}: {} samples per pixel (RGB or extra channels; only greyscale, 1 sample, is read)",
         what, spp);
  if (p.have_photometric && p.photometric != PHOTOMETRIC_MINISBLACK &&
      p.photometric != PHOTOMETRIC_MINISWHITE)
    fail("UnsupportedFormat",
         "{}: PhotometricInterpretation {} (only greyscale, MinIsBlack or MinIsWhite, is read)",
         what, p.photometric);
  TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &p.bits);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &p.format);
  Scalar type = Scalar::u8;
  if (!scalar_of(p.bits, p.format, type))
    fail("UnsupportedType",
         "{}: {}-bit {} samples (read: 8/16/32-bit unsigned or signed integers, 32/64-bit "
         "floats)",
         what, p.bits, format_name(p.format));
  if (TIFFIsTiled(t)) fail("UnsupportedFormat", "{}: tiled TIFF (only strips are read)", what);
  TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &p.compression);
  if (max_decoded(p.compression, 1) == 0)
    fail("UnsupportedFormat",
         "{}: compression {} ({}) is not read (none, LZW, Deflate, PackBits, ZSTD are)", what,
         p.compression, compression_name(p.compression));
  if (!TIFFIsCODECConfigured(p.compression))
    fail("UnsupportedFormat", "{}: compression {} ({}): this libtiff cannot decode it", what,
         p.compression, compression_name(p.compression));
  TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &p.rows_per_strip);
  if (p.rows_per_strip == 0 || p.rows_per_strip > p.height) p.rows_per_strip = p.height;
  p.strips = TIFFNumberOfStrips(t);
  const uint32_t need_strips =
      uint32_t((uint64_t(p.height) + p.rows_per_strip - 1) / p.rows_per_strip);
  if (p.strips != need_strips)
    fail("MalformedFile", "{}: {} strips, {} rows at {} rows per strip need {}", what, p.strips,
         p.height, p.rows_per_strip, need_strips);
  const uint64_t row_bytes = uint64_t(p.width) * (p.bits / 8);
  for (uint32_t s = 0; s < p.strips; ++s) {
    int err = 0;
    const uint64_t off = TIFFGetStrileOffsetWithErr(t, s, &err);
    const uint64_t len = err ? 0 : TIFFGetStrileByteCountWithErr(t, s, &err);
    if (err)
      fail("MalformedFile", "{}: strip {} has no offset or byte count{}", what, s,
           f.first_error.empty() ? "" : " (" + f.first_error + ")");
    if (off > f.bytes.size() || len > f.bytes.size() - off)
      fail("TruncatedFile", "{}: strip {} at byte {} claims {} bytes, the file has {}", what, s,
           off, len, f.bytes.size());
    const uint64_t rows =
        std::min<uint64_t>(p.rows_per_strip, p.height - uint64_t(s) * p.rows_per_strip);
    const uint64_t want = rows * row_bytes;
    if (p.compression == COMPRESSION_NONE && len < want)
      fail("TruncatedFile", "{}: strip {} holds {} bytes, {} rows x {} bytes need {}", what, s, len,
           rows, row_bytes, want);
    if (want > max_decoded(p.compression, len))
      fail("TooLarge",
           "{}: strip {} claims {} decoded bytes, but its {} {}-compressed bytes decode to at "
           "most {}",
           what, s, want, len, compression_name(p.compression), max_decoded(p.compression, len));
    p.compressed_bytes += len;
  }
  p.have_xres = TIFFGetField(t, TIFFTAG_XRESOLUTION, &p.xres) == 1;
  p.have_yres = TIFFGetField(t, TIFFTAG_YRESOLUTION, &p.yres) == 1;
  TIFFGetFieldDefaulted(t, TIFFTAG_RESOLUTIONUNIT, &p.res_unit);
  char* desc = nullptr;
  if (TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &desc) == 1 && desc)
    p.description.assign(desc, strnlen(desc, 1 << 16));
  TIFFGetFieldDefaulted(t, TIFFTAG_ORIENTATION, &p.orientation);
  return p;
}

// A reduced-resolution copy (a thumbnail or pyramid level) or a transparency mask, not a slice.
bool is_reduced(TIFF* t) {
  uint32_t sub = 0;
  return TIFFGetField(t, TIFFTAG_SUBFILETYPE, &sub) == 1 &&
         (sub & (FILETYPE_REDUCEDIMAGE | FILETYPE_MASK)) != 0;
}

// Pages of one file: every full-resolution directory, in order. Reduced pages are counted.
std::vector<Page> list_pages(TIFF* t, MemFile& f, const std::string& source, std::size_t& reduced) {
  std::vector<Page> pages;
  tdir_t dir = 0;
  while (true) {
    if (!is_reduced(t)) {
      pages.push_back(read_page(t, f, dir, fmt::format("{}: page {}", source, dir)));
    } else {
      ++reduced;
    }
    f.first_error.clear();
    if (!TIFFReadDirectory(t)) {
      if (!f.first_error.empty())
        fail("MalformedFile", "{}: directory after page {}: {}", source, dir, f.first_error);
      break;
    }
    if (dir == std::numeric_limits<tdir_t>::max() - 1)
      fail("MalformedFile", "{}: more than {} directories", source, dir);
    ++dir;
  }
  if (pages.empty())
    fail("MalformedFile", "{}: no full-resolution page (only {} reduced-resolution ones)", source,
         reduced);
  return pages;
}

// Decodes page `p` of `t` into dst (width x height x bytes).
void decode_page(TIFF* t, MemFile& f, const Page& p, uint8_t* dst, const std::string& what) {
  f.first_error.clear();
  if (!TIFFSetDirectory(t, p.dir))
    fail("MalformedFile", "{}: cannot return to the directory ({})", what, f.first_error);
  const uint64_t row_bytes = uint64_t(p.width) * (p.bits / 8);
  if (uint64_t(TIFFScanlineSize64(t)) != row_bytes)
    fail("MalformedFile", "{}: libtiff's scanline is {} bytes, {} x {} bits need {}", what,
         uint64_t(TIFFScanlineSize64(t)), p.width, p.bits, row_bytes);
  for (uint32_t s = 0; s < p.strips; ++s) {
    const uint64_t rows =
        std::min<uint64_t>(p.rows_per_strip, p.height - uint64_t(s) * p.rows_per_strip);
    const uint64_t want = rows * row_bytes;
    f.first_error.clear();
    const tmsize_t got = TIFFReadEncodedStrip(t, s, dst, tmsize_t(want));
    if (got < 0)
      fail("MalformedFile", "{}: strip {} cannot be decoded ({})", what, s,
           f.first_error.empty() ? std::string("libtiff gave no reason") : f.first_error);
    if (uint64_t(got) != want)
      fail("TruncatedFile", "{}: strip {} decodes to {} of {} bytes", what, s, got, want);
    dst += want;
  }
}

// ---- spacing

// Millimetres per unit of an ImageJ `unit=` value; 0 when unknown.
double imagej_unit_mm(std::string u) {
  u = lower(trim(u));
  if (u == "mm" || u == "millimeter" || u == "millimetre") return 1.0;
  if (u == "cm" || u == "centimeter" || u == "centimetre") return 10.0;
  if (u == "m" || u == "meter" || u == "metre") return 1000.0;
  if (u == "micron" || u == "microns" || u == "um" || u == "\\u00b5m" || u == "\xc2\xb5m")
    return 1e-3;
  if (u == "nm" || u == "nanometer" || u == "nanometre") return 1e-6;
  if (u == "inch" || u == "in") return 25.4;
  return 0.0;
}

struct ImageJ {
  bool present = false;
  std::string unit;
  double unit_mm = 0.0;
  bool have_spacing = false;
  double spacing = 0.0;
  long long images = 0, channels = 1, slices = 0, frames = 1;
};

// ImageJ writes "ImageJ=1.x\nimages=N\nslices=N\nunit=mm\nspacing=2.5\n..." into the first
// page's ImageDescription.
ImageJ parse_imagej(const std::string& desc, const std::string& source) {
  ImageJ ij;
  if (desc.rfind("ImageJ=", 0) != 0) return ij;
  ij.present = true;
  std::size_t pos = 0;
  while (pos < desc.size()) {
    std::size_t e = desc.find('\n', pos);
    if (e == std::string::npos) e = desc.size();
    const std::string line = desc.substr(pos, e - pos);
    pos = e + 1;
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trim(line.substr(0, eq)), val = trim(line.substr(eq + 1));
    auto integer = [&](long long& out) {
      if (!parse_ll(val, out) || out < 0)
        fail("MalformedFile", "{}: ImageJ {}='{}' is not a count", source, key, excerpt(val));
    };
    if (key == "unit") {
      ij.unit = val;
      ij.unit_mm = imagej_unit_mm(val);
    } else if (key == "spacing") {
      if (!parse_double(val, ij.spacing) || !(ij.spacing > 0) || !std::isfinite(ij.spacing))
        fail("MalformedFile", "{}: ImageJ spacing='{}' (must be a positive number)", source,
             excerpt(val));
      ij.have_spacing = true;
    } else if (key == "images") {
      integer(ij.images);
    } else if (key == "channels") {
      integer(ij.channels);
    } else if (key == "slices") {
      integer(ij.slices);
    } else if (key == "frames") {
      integer(ij.frames);
    }
  }
  return ij;
}

// x/y spacing (mm) from the first page's resolution; notes say what was assumed.
dvec3 page_spacing(const Page& p, const ImageJ& ij, const std::string& source,
                   std::vector<std::string>& notes) {
  dvec3 sp(1.0);
  double unit = 1.0;
  std::string unit_text;
  if (p.res_unit == RESUNIT_INCH) {
    unit = 25.4;
    unit_text = "pixels per inch";
  } else if (p.res_unit == RESUNIT_CENTIMETER) {
    unit = 10.0;
    unit_text = "pixels per centimetre";
  } else if (ij.unit_mm > 0) {
    unit = ij.unit_mm;
    unit_text = "pixels per " + printable(ij.unit, 20) + " (ResolutionUnit none, ImageJ unit)";
  } else {
    unit_text = "per unit (ResolutionUnit none, no ImageJ unit): taken as pixels per mm";
  }
  for (int a = 0; a < 2; ++a) {
    const bool have = a == 0 ? p.have_xres : p.have_yres;
    const double res = a == 0 ? p.xres : p.yres;
    if (!have) continue;
    if (!(res > 0) || !std::isfinite(res))
      fail("MalformedFile", "{}: {} {} (must be positive and finite)", source,
           a == 0 ? "XResolution" : "YResolution", res);
    sp[a] = unit / res;
  }
  if (p.have_xres || p.have_yres)
    notes.push_back(fmt::format("x/y spacing from XResolution/YResolution {:g}/{:g} {}",
                                p.have_xres ? p.xres : 0.0, p.have_yres ? p.yres : 0.0, unit_text));
  if (!p.have_xres || !p.have_yres)
    notes.push_back(fmt::format("no {}: spacing {} taken as 1",
                                !p.have_xres && !p.have_yres ? "XResolution/YResolution"
                                : !p.have_xres               ? "XResolution"
                                                             : "YResolution",
                                !p.have_xres && !p.have_yres ? "x and y"
                                : !p.have_xres               ? "x"
                                                             : "y"));
  if (ij.have_spacing) {
    const double k = ij.unit_mm > 0 ? ij.unit_mm : 1.0;
    sp[2] = ij.spacing * k;
    notes.push_back(fmt::format(
        "z spacing from ImageJ spacing={:g} {}", ij.spacing,
        ij.unit_mm > 0 ? printable(ij.unit, 20) : std::string("(no known ImageJ unit: mm)")));
  } else {
    notes.push_back("no z spacing in the file (TIFF has none; ImageJ's spacing= absent): 1");
  }
  return sp;
}

// ---- natural order of slice file names

// Compares names with runs of digits taken as numbers ("s2" < "s10"); ties (leading zeros)
// by the plain string.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t is = i, js = j;  // skip leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if ((i < a.size()) != (j < b.size())) return i >= a.size();
  return a < b;
}

bool has_tiff_extension(const fs::path& p) {
  const std::string e = lower(p.extension().string());
  return e == ".tif" || e == ".tiff";
}

struct SliceFile {
  fs::path path;
  std::unique_ptr<MemFile> mem;
  TiffPtr tiff;
  std::vector<Page> pages;
};

}  // namespace

namespace io {

bool directory_has_tiff(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (!name.empty() && name[0] != '.' && has_tiff_extension(e.path()) && e.is_regular_file(ec))
      return true;
  }
  return false;
}

}  // namespace io

Volume load_tiff(const fs::path& file_or_dir, const LoadOptions& options) {
  const std::string source = file_or_dir.string();
  std::error_code ec;
  if (!fs::exists(file_or_dir, ec)) fail("FileNotFound", "{}: no such file or directory", source);
  const bool is_dir = fs::is_directory(file_or_dir, ec);
  std::vector<std::string> notes;

  // The files: one, or the directory's *.tif/*.tiff in natural order.
  std::vector<fs::path> paths;
  if (is_dir) {
    std::size_t others = 0;
    for (const auto& e : fs::directory_iterator(file_or_dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name.empty() || name[0] == '.') continue;
      if (has_tiff_extension(e.path()) && e.is_regular_file(ec))
        paths.push_back(e.path());
      else
        ++others;
    }
    if (ec) fail("ReadError", "{}: cannot list the directory ({})", source, ec.message());
    if (paths.empty())
      fail("UnsupportedFormat", "{}: directory holds no TIFF files (*.tif, *.tiff)", source);
    std::sort(paths.begin(), paths.end(), [](const fs::path& a, const fs::path& b) {
      return natural_less(a.filename().string(), b.filename().string());
    });
    if (others)
      notes.push_back(fmt::format("{} other entr{} in the directory ignored", others,
                                  others == 1 ? "y" : "ies"));
  } else {
    paths.push_back(file_or_dir);
  }

  // Pass 1: open every file and check every page, before the voxels are allocated.
  std::vector<SliceFile> files;
  files.reserve(paths.size());
  std::size_t reduced = 0;
  uint64_t bound = 0;  // the most voxel bytes the files' strips can decode to
  for (const auto& path : paths) {
    SliceFile sf;
    sf.path = path;
    sf.mem = std::make_unique<MemFile>();
    sf.mem->bytes = read_file(path);
    sf.tiff = open_tiff(*sf.mem, path.string());
    sf.pages = list_pages(sf.tiff.get(), *sf.mem, path.string(), reduced);
    if (is_dir && sf.pages.size() != 1)
      fail("UnsupportedFormat",
           "{}: {} pages; the slices of a TIFF directory must be single-page files", path.string(),
           sf.pages.size());
    uint64_t worst = 0;
    for (const Page& p : sf.pages)
      worst = std::max(worst, max_decoded(p.compression, sf.mem->bytes.size()));
    bound += worst;  // overlapping strips cannot make the pages hold more than the file
    files.push_back(std::move(sf));
  }
  const Page& first = files.front().pages.front();
  const std::string first_name = files.front().path.string();
  std::size_t nz = 0;
  bool resolution_differs = false;
  for (const auto& sf : files)
    for (const Page& p : sf.pages) {
      const std::string what =
          is_dir ? sf.path.string() : fmt::format("{}: page {}", sf.path.string(), p.dir);
      if (p.width != first.width || p.height != first.height)
        fail("InconsistentSeries", "{}: {}x{} pixels, {} has {}x{}", what, p.width, p.height,
             is_dir ? first_name : "page 0", first.width, first.height);
      if (p.bits != first.bits || p.format != first.format)
        fail("InconsistentSeries", "{}: {}-bit {} samples, {} has {}-bit {}", what, p.bits,
             format_name(p.format), is_dir ? first_name : "page 0", first.bits,
             format_name(first.format));
      if (p.have_xres != first.have_xres || p.have_yres != first.have_yres ||
          p.xres != first.xres || p.yres != first.yres || p.res_unit != first.res_unit)
        resolution_differs = true;
      ++nz;
    }
  Scalar type = Scalar::u8;
  scalar_of(first.bits, first.format, type);  // checked by read_page
  const std::size_t n = checked_voxel_count({first.width, first.height, (long long)nz}, source);
  const std::size_t sz = scalar_size(type);
  const uint64_t total = uint64_t(n) * sz;
  if (total > bound)
    fail(
        "TooLarge",
        "{}: {} pages of {}x{} x {} bytes claim {} bytes, more than the files' {} "
        "bytes can decode to ({})",
        source, nz, first.width, first.height, sz, total,
        [&] {
          uint64_t b = 0;
          for (const auto& sf : files) b += sf.mem->bytes.size();
          return b;
        }(),
        bound);

  const ImageJ ij = parse_imagej(first.description, first_name);
  if (ij.present) {
    if (ij.channels > 1)
      fail("UnsupportedFormat", "{}: ImageJ hyperstack with {} channels (one channel is read)",
           first_name, ij.channels);
    if (ij.frames > 1 && ij.slices > 1)
      fail("UnsupportedFormat", "{}: ImageJ hyperstack of {} slices x {} frames (3-D is read)",
           first_name, ij.slices, ij.frames);
    if (!is_dir && ij.images > static_cast<long long>(nz))
      fail("UnsupportedFormat",
           "{}: ImageJ says {} images, the file has {} pages (ImageJ's contiguous stacks without "
           "a directory per image are not read)",
           first_name, ij.images, nz);
  }

  // Pass 2: decode.
  std::vector<uint8_t> data(n * sz);
  const std::size_t page_bytes = std::size_t(first.width) * first.height * sz;
  std::size_t z = 0;
  for (auto& sf : files) {
    for (const Page& p : sf.pages) {
      const std::string what =
          is_dir ? sf.path.string() : fmt::format("{}: page {}", sf.path.string(), p.dir);
      decode_page(sf.tiff.get(), *sf.mem, p, data.data() + z * page_bytes, what);
      ++z;
    }
    sf.tiff.reset();
    std::vector<uint8_t>().swap(sf.mem->bytes);
  }

  Volume v;
  v.source = source;
  v.dims = {int(first.width), int(first.height), int(nz)};
  v.format = is_dir ? fmt::format("TIFF slices ({} files)", files.size())
                    : fmt::format("TIFF ({} page{})", nz, nz == 1 ? "" : "s");
  Samples s;
  s.type = type;
  s.data = data.data();
  s.count = n;
  encode_samples(v, s, options);
  v.spacing = page_spacing(first, ij, first_name, notes);
  v.correction =
      make_correction({v.spacing.x, 0, 0}, {0, v.spacing.y, 0}, {0, 0, v.spacing.z}, {0, 0, 0});
  std::vector<uint16_t> compressions;
  for (const auto& sf : files)
    for (const Page& p : sf.pages)
      if (std::find(compressions.begin(), compressions.end(), p.compression) == compressions.end())
        compressions.push_back(p.compression);
  std::string comp;
  for (uint16_t c : compressions)
    comp += (comp.empty() ? "" : ", ") + std::string(compression_name(c));
  notes.insert(notes.begin(), fmt::format("compression: {}", comp));
  if (resolution_differs)
    notes.push_back(
        fmt::format("pages differ in XResolution/YResolution/ResolutionUnit; {}'s are "
                    "used",
                    is_dir ? first_name : std::string("page 0")));
  if (reduced)
    notes.push_back(fmt::format("{} reduced-resolution or mask page{} (NewSubfileType) skipped",
                                reduced, reduced == 1 ? "" : "s"));
  if (first.have_photometric && first.photometric == PHOTOMETRIC_MINISWHITE)
    notes.push_back("PhotometricInterpretation MinIsWhite: values read as stored (not inverted)");
  else if (!first.have_photometric)
    notes.push_back("no PhotometricInterpretation: read as greyscale MinIsBlack");
  if (first.orientation != ORIENTATION_TOPLEFT)
    notes.push_back(
        fmt::format("Orientation {} ignored: rows and columns read as stored (row 0 "
                    "is y = 0)",
                    first.orientation));
  std::size_t warnings = 0;
  std::string first_warning;
  for (const auto& sf : files) {
    warnings += sf.mem->warning_count;
    if (first_warning.empty() && !sf.mem->warnings.empty()) first_warning = sf.mem->warnings[0];
  }
  if (warnings)
    notes.push_back(fmt::format("libtiff warned {} time{} (first: {})", warnings,
                                warnings == 1 ? "" : "s", first_warning));
  for (auto& n : notes) v.notes.push_back(std::move(n));
  v.validate();
  return v;
}

}  // namespace vpsim
