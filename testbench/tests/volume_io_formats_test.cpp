// The readers of files as they come: TIFF stacks (multi-page and folders of slices), NumPy
// .npy, SLC files one voxel short per slice, DICOM folders with a DICOMDIR and extension-less
// slices. Hand-built files (a TIFF and .npy writer here, independent of the readers) for the
// encodings and every refusal; real datasets from ../shared/data converted by independent
// writers (tifffile and NumPy, testbench/tests/write_volume_copies.py; GDCM's DICOMDIR
// generator) and read back voxel for voxel against the original reader.
#include <fcntl.h>
#include <gdcmAttribute.h>
#include <gdcmDICOMDIRGenerator.h>
#include <gdcmImage.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>
#include <gdcmWriter.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <tiffio.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include "sim/error.h"
#include "testbench/fuzz/sample_files.h"
#include "testbench/tests/test_support.h"
#include "testbench/volume_io/volume_io.h"

namespace fs = std::filesystem;
using vpsim::Volume;
using vpsim::test::data_dir;

namespace {

using vpsim::test::expect_error;  // test_support.h

bool has_note(const Volume& v, const std::string& text) {
  for (const auto& n : v.notes)
    if (n.find(text) != std::string::npos) return true;
  return false;
}

std::string all_notes(const Volume& v) {
  std::string s;
  for (const auto& n : v.notes) s += "\n  " + n;
  return s;
}

// A scratch folder per test (test_support.h).
struct TempDir : vpsim::test::TempDir {
  TempDir() : vpsim::test::TempDir("vpsim_volume_io_formats") {}
};

using vpsim::test::file_bytes;

// ---------------------------------------------------------------- a hand-made TIFF writer

struct TiffPage {
  uint32_t width = 4, height = 3;
  uint16_t bits = 16, format = 1, spp = 1, photometric = 1, compression = 1;
  std::string data;  // the strip (one strip per page); empty: a ramp is made
  uint32_t xres_num = 0, xres_den = 1, yres_num = 0, yres_den = 1;  // 0: absent
  uint16_t unit = 0;                                                // 0: absent
  std::string description;
  uint32_t subfile = 0;
  bool tiled = false;           // TileWidth/TileLength 16 instead of strips
  long long strip_offset = -1;  // absolute offset instead of the page's own strip
  long long strip_bytes = -1;   // StripByteCounts instead of data.size()
  bool photometric_absent = false;
  uint16_t colormap_bits = 0;  // > 0: a ColorMap (tag 320) of 3 x 2^bits entries
};

struct TiffWriter {
  bool be = false;
  std::string out;
  void put16(std::string& s, uint16_t v) const {
    if (be)
      s += {char(v >> 8), char(v & 0xff)};
    else
      s += {char(v & 0xff), char(v >> 8)};
  }
  void put32(std::string& s, uint32_t v) const {
    if (be) {
      put16(s, uint16_t(v >> 16));
      put16(s, uint16_t(v));
    } else {
      put16(s, uint16_t(v));
      put16(s, uint16_t(v >> 16));
    }
  }
  void patch32(std::size_t at, uint32_t v) {
    std::string s;
    put32(s, v);
    out.replace(at, 4, s);
  }
};

// Sample bytes of a page with value (page * 100 + i) for sample i (masked to the width).
std::string ramp_page(const TiffPage& p, int page, bool be) {
  std::string s;
  const std::size_t n = std::size_t(p.width) * p.height * p.spp;
  for (std::size_t i = 0; i < n; ++i) {
    const uint64_t v = uint64_t(page) * 100 + i;
    const int bytes = p.bits / 8;
    for (int b = 0; b < bytes; ++b) {
      const int shift = be ? 8 * (bytes - 1 - b) : 8 * b;
      s += char((v >> shift) & 0xff);
    }
  }
  return s;
}

std::string tiff_file(const std::vector<TiffPage>& pages, bool be = false) {
  TiffWriter w;
  w.be = be;
  w.out = be ? std::string("MM\0*", 4) : std::string("II*\0", 4);
  w.put32(w.out, 0);
  std::size_t next_ptr = 4;
  int index = 0;
  for (TiffPage p : pages) {
    if (p.data.empty()) p.data = ramp_page(p, index, be);
    ++index;
    if (w.out.size() % 2) w.out += '\0';
    const uint32_t data_at = uint32_t(w.out.size());
    w.out += p.data;
    struct Entry {
      uint16_t tag, type;
      uint32_t count;
      std::string value;
    };
    std::vector<Entry> e;
    auto shorts = [&](uint16_t tag, std::vector<uint16_t> v) {
      std::string s;
      for (uint16_t x : v) w.put16(s, x);
      e.push_back({tag, 3, uint32_t(v.size()), s});
    };
    auto long1 = [&](uint16_t tag, uint32_t v) {
      std::string s;
      w.put32(s, v);
      e.push_back({tag, 4, 1, s});
    };
    auto rational = [&](uint16_t tag, uint32_t num, uint32_t den) {
      std::string s;
      w.put32(s, num);
      w.put32(s, den);
      e.push_back({tag, 5, 1, s});
    };
    if (p.subfile) long1(254, p.subfile);
    long1(256, p.width);
    long1(257, p.height);
    shorts(258, std::vector<uint16_t>(p.spp, p.bits));
    shorts(259, {p.compression});
    if (!p.photometric_absent) shorts(262, {p.photometric});
    if (!p.description.empty())
      e.push_back({270, 2, uint32_t(p.description.size() + 1), p.description + '\0'});
    const uint32_t off = p.strip_offset >= 0 ? uint32_t(p.strip_offset) : data_at;
    const uint32_t cnt = p.strip_bytes >= 0 ? uint32_t(p.strip_bytes) : uint32_t(p.data.size());
    if (!p.tiled) long1(273, off);
    shorts(277, {p.spp});
    if (!p.tiled) {
      long1(278, p.height);
      long1(279, cnt);
    }
    if (p.xres_num) rational(282, p.xres_num, p.xres_den);
    if (p.yres_num) rational(283, p.yres_num, p.yres_den);
    if (p.unit) shorts(296, {p.unit});
    if (p.colormap_bits) shorts(320, std::vector<uint16_t>(3u << p.colormap_bits, 0x8000));
    if (p.tiled) {
      long1(322, 16);
      long1(323, 16);
      long1(324, off);
      long1(325, cnt);
    }
    shorts(339, std::vector<uint16_t>(p.spp, p.format));
    // Values longer than 4 bytes go before the IFD.
    std::vector<uint32_t> at(e.size(), 0);
    for (std::size_t k = 0; k < e.size(); ++k)
      if (e[k].value.size() > 4) {
        if (w.out.size() % 2) w.out += '\0';
        at[k] = uint32_t(w.out.size());
        w.out += e[k].value;
      }
    if (w.out.size() % 2) w.out += '\0';
    const uint32_t ifd = uint32_t(w.out.size());
    w.patch32(next_ptr, ifd);
    w.put16(w.out, uint16_t(e.size()));
    for (std::size_t k = 0; k < e.size(); ++k) {
      w.put16(w.out, e[k].tag);
      w.put16(w.out, e[k].type);
      w.put32(w.out, e[k].count);
      if (e[k].value.size() > 4) {
        w.put32(w.out, at[k]);
      } else {
        std::string v = e[k].value;
        v.resize(4, '\0');
        w.out += v;
      }
    }
    next_ptr = w.out.size();
    w.put32(w.out, 0);
  }
  return w.out;
}

std::vector<TiffPage> pages(int n, TiffPage p = {}) {
  return std::vector<TiffPage>(std::size_t(n), p);
}

// ---------------------------------------------------------------- libtiff as a second writer

// Writes `n` pages of w x h uint16 (value page*100 + i) with libtiff and the given compression;
// false when this libtiff cannot encode it.
bool libtiff_write(const fs::path& f, uint16_t compression, uint16_t predictor, uint32_t w,
                   uint32_t h, int n) {
  if (!TIFFIsCODECConfigured(compression)) return false;
  TIFF* t = TIFFOpen(f.string().c_str(), "w");
  if (!t) return false;
  for (int page = 0; page < n; ++page) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_COMPRESSION, compression);
    if (predictor) TIFFSetField(t, TIFFTAG_PREDICTOR, predictor);
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 5u);  // several strips, the last one short
    std::vector<uint16_t> row(w);
    for (uint32_t y = 0; y < h; ++y) {
      for (uint32_t x = 0; x < w; ++x) row[x] = uint16_t(page * 100 + y * w + x);
      if (TIFFWriteScanline(t, row.data(), y, 0) < 0) {
        TIFFClose(t);
        return false;
      }
    }
    TIFFWriteDirectory(t);
  }
  TIFFClose(t);
  return true;
}

// Runs f with file descriptor 2 sent to a file; returns what was written there.
template <typename F>
std::string captured_stderr(F&& f) {
  const fs::path p = fs::temp_directory_path() / ("vpsim_stderr_" + std::to_string(::getpid()));
  std::fflush(stderr);
  const int saved = ::dup(2);
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ::dup2(fd, 2);
  ::close(fd);
  try {
    f();
  } catch (...) {
    std::fflush(stderr);
    ::dup2(saved, 2);
    ::close(saved);
    throw;
  }
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  const std::string s = file_bytes(p);
  fs::remove(p);
  return s;
}

// ---------------------------------------------------------------- a hand-made .npy writer

using vpsim::sample_files::npy;  // testbench/fuzz/sample_files.h

std::string header(const std::string& descr, bool fortran, const std::string& shape) {
  return "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
         ", 'shape': " + shape + ", }";
}

template <typename T>
std::string bytes_of(const std::vector<T>& v, bool be = false) {
  std::string s;
  for (T x : v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &x, sizeof(T));
    if (be) std::reverse(b, b + sizeof(T));
    s.append(reinterpret_cast<const char*>(b), sizeof(T));
  }
  return s;
}

}  // namespace

// ================================================================ TIFF, hand-made files

TEST(VolumeIoTiff, MultiPageUint16WithResolution) {
  TempDir t;
  TiffPage p;
  p.xres_num = 2;  // 2 pixels per cm -> 5 mm
  p.yres_num = 4;  // 4 pixels per cm -> 2.5 mm
  p.unit = 3;
  for (bool be : {false, true}) {
    SCOPED_TRACE(be ? "big-endian" : "little-endian");
    const Volume v =
        vpsim::load_volume(t.write(be ? "be.tif" : "le.tiff", tiff_file(pages(3, p), be)));
    EXPECT_EQ(v.dims, (std::array<int, 3>{4, 3, 3}));
    EXPECT_EQ(v.native_type, "uint16");
    ASSERT_EQ(v.words.size(), 36u);
    for (int z = 0; z < 3; ++z)
      for (int i = 0; i < 12; ++i) EXPECT_EQ(v.words[std::size_t(z * 12 + i)], z * 100 + i);
    EXPECT_DOUBLE_EQ(v.spacing.x, 5.0);
    EXPECT_DOUBLE_EQ(v.spacing.y, 2.5);
    EXPECT_DOUBLE_EQ(v.spacing.z, 1.0);
    EXPECT_DOUBLE_EQ(v.correction[0][0], 5.0);
    EXPECT_DOUBLE_EQ(v.correction[1][1], 2.5);
    EXPECT_TRUE(has_note(v, "no z spacing")) << all_notes(v);
    EXPECT_NE(v.format.find("TIFF (3 pages)"), std::string::npos) << v.format;
  }
}

TEST(VolumeIoTiff, TypesAndSpacingDefaults) {
  TempDir t;
  // uint8 without resolution: spacing 1, noted.
  TiffPage u8;
  u8.bits = 8;
  const Volume a = vpsim::load_volume(t.write("u8.tif", tiff_file(pages(2, u8))));
  EXPECT_EQ(a.native_type, "uint8");
  EXPECT_EQ(a.word_bits, 8);
  EXPECT_EQ(a.words[12 + 5], 105);
  EXPECT_EQ(a.spacing, vpsim::dvec3(1.0));
  EXPECT_TRUE(has_note(a, "no XResolution/YResolution: spacing x and y taken as 1"))
      << all_notes(a);
  // int16 (SampleFormat 2): offset binary like every other reader.
  TiffPage i16;
  i16.format = 2;
  std::string data;
  for (int16_t v : {-32768, -1, 0, 1, 32767, -300, 5, 6, 7, 8, 9, 10})
    data += {char(uint16_t(v) & 0xff), char(uint16_t(v) >> 8)};
  i16.data = data;
  const Volume b = vpsim::load_volume(t.write("i16.tif", tiff_file(pages(1, i16))));
  EXPECT_EQ(b.native_type, "int16");
  EXPECT_DOUBLE_EQ(b.native_min, -32768);
  EXPECT_DOUBLE_EQ(b.native_max, 32767);
  EXPECT_DOUBLE_EQ(b.mapping.offset, -32768);
  EXPECT_EQ(b.words[0], 0);
  EXPECT_EQ(b.words[1], 32767);
  EXPECT_EQ(b.words[5], 32768 - 300);
  // int8 and float32 pages go through the same encoder as the raw reader.
  TiffPage f32;
  f32.bits = 32;
  f32.format = 3;
  std::vector<float> fv;
  for (int i = 0; i < 24; ++i) fv.push_back(float(i) * 0.37f - 2.0f);
  f32.data = bytes_of(std::vector<float>(fv.begin(), fv.begin() + 12));
  TiffPage f32b = f32;
  f32b.data = bytes_of(std::vector<float>(fv.begin() + 12, fv.end()));
  const Volume c = vpsim::load_volume(t.write("f32.tif", tiff_file({f32, f32b})));
  vpsim::RawSpec spec;
  spec.dims = {4, 3, 2};
  spec.type = "float32";
  spec.files = {t.write("f32.raw", bytes_of(fv)).string()};
  const Volume ref = vpsim::load_raw(spec);
  EXPECT_EQ(c.native_type, "float32");
  EXPECT_EQ(c.words, ref.words);
  EXPECT_EQ(c.mapping.description, ref.mapping.description);
  // MinIsWhite is read as stored, and said so; no Photometric tag is greyscale, said so.
  TiffPage white = u8;
  white.photometric = 0;
  const Volume d = vpsim::load_volume(t.write("white.tif", tiff_file(pages(1, white))));
  EXPECT_EQ(d.words[3], 3);
  EXPECT_TRUE(has_note(d, "MinIsWhite: values read as stored")) << all_notes(d);
  TiffPage none = u8;
  none.photometric_absent = true;
  const Volume e = vpsim::load_volume(t.write("none.tif", tiff_file(pages(1, none))));
  EXPECT_TRUE(has_note(e, "no PhotometricInterpretation")) << all_notes(e);
  // ResolutionUnit inch (the TIFF default when absent): 254 pixels per inch = 0.1 mm.
  TiffPage inch = u8;
  inch.xres_num = 254;
  inch.yres_num = 127;
  const Volume g = vpsim::load_volume(t.write("inch.tif", tiff_file(pages(1, inch))));
  EXPECT_NEAR(g.spacing.x, 0.1, 1e-7);
  EXPECT_NEAR(g.spacing.y, 0.2, 1e-7);
}

TEST(VolumeIoTiff, ImageJSpacingAndReducedPages) {
  TempDir t;
  TiffPage p;
  p.bits = 8;
  p.xres_num = 4;  // 4 pixels per micron -> 0.25 um = 0.00025 mm
  p.yres_num = 2;
  p.unit = 1;  // none: ImageJ's unit applies
  p.description = "ImageJ=1.54f\nimages=3\nslices=3\nunit=micron\nspacing=1.5\nloop=false\n";
  std::vector<TiffPage> ps = pages(3, p);
  for (std::size_t k = 1; k < ps.size(); ++k) ps[k].description.clear();
  // A thumbnail page (NewSubfileType 1) between them is not a slice.
  TiffPage thumb;
  thumb.bits = 8;
  thumb.width = 2;
  thumb.height = 2;
  thumb.subfile = 1;
  ps.insert(ps.begin() + 1, thumb);
  const Volume v = vpsim::load_volume(t.write("ij.tif", tiff_file(ps)));
  EXPECT_EQ(v.dims, (std::array<int, 3>{4, 3, 3}));
  EXPECT_NEAR(v.spacing.x, 0.00025, 1e-12);
  EXPECT_NEAR(v.spacing.y, 0.0005, 1e-12);
  EXPECT_NEAR(v.spacing.z, 0.0015, 1e-15);
  EXPECT_EQ(v.words[12], 200);  // page index 2 of the file (the thumbnail was 1) is slice 1
  EXPECT_TRUE(has_note(v, "1 reduced-resolution or mask page (NewSubfileType) skipped"))
      << all_notes(v);
  EXPECT_TRUE(has_note(v, "z spacing from ImageJ spacing=1.5 micron")) << all_notes(v);
  // ImageJ hyperstacks are not z-stacks.
  TiffPage h = p;
  h.description = "ImageJ=1.54f\nimages=4\nchannels=2\nslices=2\nhyperstack=true\n";
  expect_error("UnsupportedFormat", {"hyperstack with 2 channels"},
               [&] { vpsim::load_volume(t.write("hyper.tif", tiff_file(pages(4, h)))); });
  // ImageJ's contiguous stacks (one directory, images=N) are not read.
  TiffPage c = p;
  c.description = "ImageJ=1.54f\nimages=5\nslices=5\n";
  expect_error("UnsupportedFormat", {"ImageJ says 5 images, the file has 1 pages"},
               [&] { vpsim::load_volume(t.write("contig.tif", tiff_file(pages(1, c)))); });
  TiffPage bad = p;
  bad.description = "ImageJ=1.54f\nspacing=-2\n";
  expect_error("MalformedFile", {"ImageJ spacing='-2'"},
               [&] { vpsim::load_volume(t.write("badsp.tif", tiff_file(pages(1, bad)))); });
}

TEST(VolumeIoTiff, RefusedPages) {
  TempDir t;
  TiffPage rgb;
  rgb.bits = 8;
  rgb.spp = 3;
  rgb.photometric = 2;
  expect_error("UnsupportedFormat", {"rgb.tif: page 0", "3 samples per pixel"},
               [&] { vpsim::load_volume(t.write("rgb.tif", tiff_file(pages(1, rgb)))); });
  TiffPage palette;
  palette.bits = 8;
  palette.photometric = 3;
  palette.colormap_bits = 8;
  expect_error("UnsupportedFormat", {"PhotometricInterpretation 3"},
               [&] { vpsim::load_volume(t.write("pal.tif", tiff_file(pages(1, palette)))); });
  TiffPage tiled;
  tiled.bits = 8;
  tiled.width = 16;
  tiled.height = 16;
  tiled.data = std::string(256, '\x07');
  tiled.tiled = true;
  expect_error("UnsupportedFormat", {"tiled TIFF"},
               [&] { vpsim::load_volume(t.write("tiled.tif", tiff_file(pages(1, tiled)))); });
  for (auto [c, name] : {std::pair<uint16_t, const char*>{7, "JPEG"},
                         {34925, "LZMA"},
                         {4, "CCITT Group 4"},
                         {34712, "JPEG 2000"},
                         {12345, "unknown"}}) {
    TiffPage p;
    p.bits = 8;
    p.compression = c;
    expect_error("UnsupportedFormat", {"compression " + std::to_string(c), name, "is not read"},
                 [&] { vpsim::load_volume(t.write("comp.tif", tiff_file(pages(1, p)))); });
  }
  TiffPage b12;
  b12.bits = 12;
  b12.data = std::string(18, '\0');
  expect_error("UnsupportedType", {"12-bit unsigned integer"},
               [&] { vpsim::load_volume(t.write("b12.tif", tiff_file(pages(1, b12)))); });
  TiffPage cplx;
  cplx.bits = 32;
  cplx.format = 6;
  expect_error("UnsupportedType", {"complex float"},
               [&] { vpsim::load_volume(t.write("cplx.tif", tiff_file(pages(1, cplx)))); });
  // Pages must agree.
  std::vector<TiffPage> mixed = pages(3);
  mixed[2].width = 5;
  expect_error("InconsistentSeries", {"mixed.tif: page 2", "5x3 pixels", "page 0 has 4x3"},
               [&] { vpsim::load_volume(t.write("mixed.tif", tiff_file(mixed))); });
  std::vector<TiffPage> bits = pages(2);
  bits[1].bits = 8;
  expect_error("InconsistentSeries", {"page 1", "8-bit unsigned integer samples", "16-bit"},
               [&] { vpsim::load_volume(t.write("bits.tif", tiff_file(bits))); });
  std::vector<TiffPage> sign = pages(2);
  sign[1].format = 2;
  expect_error("InconsistentSeries", {"page 1", "signed integer"},
               [&] { vpsim::load_volume(t.write("sign.tif", tiff_file(sign))); });
}

TEST(VolumeIoTiff, HostileFiles) {
  TempDir t;
  expect_error("TruncatedFile", {"too short for a TIFF header"},
               [&] { vpsim::load_volume(t.write("short.tif", "II")); });
  expect_error("TruncatedFile", {"shorter than the 8-byte TIFF header"},
               [&] { vpsim::load_volume(t.write("hdr.tif", std::string("II*\0\x08", 5))); });
  expect_error("MalformedFile", {"not a TIFF file"},
               [&] { vpsim::load_volume(t.write("png.tif", "\x89PNG\r\n\x1a\n....")); });
  // First IFD beyond the end of the file.
  expect_error("MalformedFile", {"libtiff cannot read the file"}, [&] {
    vpsim::load_volume(t.write("ifd.tif", std::string("II*\0\xff\xff\x00\x00", 8)));
  });
  // Zero width: libtiff refuses the directory, or the reader does; never a volume.
  TiffPage zero;
  zero.width = 0;
  zero.data = "xx";
  try {
    vpsim::load_volume(t.write("zero.tif", tiff_file(pages(1, zero))));
    ADD_FAILURE() << "a zero-width page was read";
  } catch (const vpsim::Error& e) {
    EXPECT_TRUE(e.code() == "ImpossibleSize" || e.code() == "MalformedFile") << e.what();
  }
  // The strip beyond the end of the file, and a strip shorter than its rows.
  TiffPage far;
  far.strip_offset = 1 << 20;
  expect_error("TruncatedFile", {"strip 0 at byte 1048576 claims 24 bytes"},
               [&] { vpsim::load_volume(t.write("far.tif", tiff_file(pages(1, far)))); });
  // The strip's 24 bytes run past the end of the file, 20 of them present.
  TiffPage cut;
  cut.strip_offset = 0;
  const std::size_t size = tiff_file(pages(1, cut)).size();
  cut.strip_offset = (long long)size - 20;
  expect_error("TruncatedFile", {"strip 0"},
               [&] { vpsim::load_volume(t.write("cut.tif", tiff_file(pages(1, cut)))); });
  // A Deflate strip of 20 bytes claiming 10000 x 10000 voxels: refused before any allocation.
  TiffPage bomb;
  bomb.bits = 8;
  bomb.width = 10000;
  bomb.height = 10000;
  bomb.compression = 8;
  bomb.data = std::string(20, 'x');
  expect_error("TooLarge", {"claims 100000000 decoded bytes", "20 Adobe Deflate-compressed bytes"},
               [&] { vpsim::load_volume(t.write("bomb.tif", tiff_file(pages(1, bomb)))); });
  // 600 pages sharing one 64 x 64 strip: each page is inside the file, together they claim
  // far more than it holds.
  TiffPage shared;
  shared.bits = 8;
  shared.width = 64;
  shared.height = 64;
  shared.data = std::string(1, 'x');
  shared.strip_offset = 8;
  shared.strip_bytes = 4096;
  std::vector<TiffPage> many = pages(600, shared);
  many[0].data.assign(4096, '\x05');
  expect_error("TooLarge", {"600 pages of 64x64", "claim 2457600 bytes"},
               [&] { vpsim::load_volume(t.write("shared.tif", tiff_file(many))); });
  // Corrupt LZW data: libtiff's decoder fails; nothing reaches stderr.
  const fs::path lzw = t.path() / "lzw.tif";
  ASSERT_TRUE(libtiff_write(lzw, COMPRESSION_LZW, 0, 16, 12, 1));
  std::string bad = file_bytes(lzw);
  for (std::size_t k = 8; k < 60 && k < bad.size(); ++k) bad[k] = char(0xff);
  const std::string err = captured_stderr([&] {
    try {
      vpsim::load_volume(t.write("badlzw.tif", bad));
      ADD_FAILURE() << "corrupt LZW read";
    } catch (const vpsim::Error& e) {
      EXPECT_TRUE(e.code() == "MalformedFile" || e.code() == "TruncatedFile") << e.what();
    }
  });
  EXPECT_EQ(err, "") << "libtiff wrote to stderr";
}

TEST(VolumeIoTiff, CompressedByLibtiffEqualsUncompressed) {
  // LZW (with and without the horizontal predictor), PackBits, Deflate and ZSTD files written
  // by libtiff decode to the voxels of the hand-made uncompressed file (5 rows per strip, the
  // last strip short).
  TempDir t;
  TiffPage p;
  p.width = 16;
  p.height = 12;
  std::vector<TiffPage> ps = pages(3, p);
  for (int z = 0; z < 3; ++z) {
    std::string s;
    for (uint32_t i = 0; i < 16 * 12; ++i) {
      const uint16_t v = uint16_t(z * 100 + i);
      s += {char(v & 0xff), char(v >> 8)};
    }
    ps[std::size_t(z)].data = s;
  }
  const Volume ref = vpsim::load_volume(t.write("plain.tif", tiff_file(ps)));
  std::string skipped;
  for (auto [c, pred, name] :
       {std::tuple<uint16_t, uint16_t, const char*>{COMPRESSION_LZW, 0, "LZW"},
        {COMPRESSION_LZW, 2, "LZW predictor"},
        {COMPRESSION_PACKBITS, 0, "PackBits"},
        {COMPRESSION_ADOBE_DEFLATE, 2, "Deflate predictor"},
        {COMPRESSION_ZSTD, 0, "ZSTD"}}) {
    SCOPED_TRACE(name);
    const fs::path f = t.path() / (std::string(name) + ".tif");
    if (!libtiff_write(f, c, pred, 16, 12, 3)) {
      skipped += std::string(" ") + name;
      continue;
    }
    const Volume v = vpsim::load_volume(f);
    EXPECT_EQ(v.dims, ref.dims);
    EXPECT_EQ(v.words, ref.words);
    EXPECT_TRUE(has_note(v, "compression: ")) << all_notes(v);
  }
  if (!skipped.empty()) GTEST_SKIP() << "this libtiff cannot write:" << skipped;
}

TEST(VolumeIoTiff, FolderOfSlicesInNaturalOrder) {
  TempDir t;
  // slice_1 .. slice_12: in plain string order slice_10 would come before slice_2.
  TiffPage p;
  p.bits = 8;
  p.xres_num = 10;  // 10 per cm: 1 mm
  p.yres_num = 5;
  p.unit = 3;
  for (int k = 1; k <= 12; ++k) {
    TiffPage s = p;
    s.data = std::string(12, char(k));
    t.write("stack/slice_" + std::to_string(k) + ".tif", tiff_file({s}));
  }
  t.write("stack/notes.txt", "not a slice");
  const Volume v = vpsim::load_volume(t.path() / "stack");
  EXPECT_EQ(v.dims, (std::array<int, 3>{4, 3, 12}));
  for (int z = 0; z < 12; ++z) EXPECT_EQ(v.at(3, 2, z), z + 1) << z;
  EXPECT_NEAR(v.spacing.x, 1.0, 1e-7);
  EXPECT_NEAR(v.spacing.y, 2.0, 1e-7);
  EXPECT_EQ(v.format, "TIFF slices (12 files)");
  EXPECT_TRUE(has_note(v, "1 other entry in the directory ignored")) << all_notes(v);
  // Zero-padded and mixed names: img009 < img10 < img011 (numbers compared as numbers).
  for (const char* name : {"img10.tiff", "img009.TIF", "img011.tif"})
    t.write(std::string("pad/") + name, tiff_file({[&] {
              TiffPage s = p;
              s.data = std::string(12, char(std::atoi(name + 3)));
              return s;
            }()}));
  const Volume w = vpsim::load_volume(t.path() / "pad");
  EXPECT_EQ(w.at(0, 0, 0), 9);
  EXPECT_EQ(w.at(0, 0, 1), 10);
  EXPECT_EQ(w.at(0, 0, 2), 11);
  // A slice of another size is named.
  TiffPage big = p;
  big.width = 5;
  t.write("stack/slice_13.tif", tiff_file({big}));
  expect_error("InconsistentSeries", {"slice_13.tif", "5x3 pixels", "slice_1.tif has 4x3"},
               [&] { vpsim::load_volume(t.path() / "stack"); });
  fs::remove(t.path() / "stack" / "slice_13.tif");
  // A multi-page file among the slices.
  t.write("stack/slice_13.tif", tiff_file(pages(2, p)));
  expect_error("UnsupportedFormat", {"slice_13.tif", "2 pages", "single-page"},
               [&] { vpsim::load_volume(t.path() / "stack"); });
  fs::remove(t.path() / "stack" / "slice_13.tif");
  // TIFF and DICOM files together: which one is meant is not guessed.
  t.write("stack/x.dcm", "whatever");
  expect_error("UnsupportedFormat", {"both TIFF", "DICOM"},
               [&] { vpsim::load_volume(t.path() / "stack"); });
}

// ================================================================ NumPy .npy, hand-made files

TEST(VolumeIoNpy, DtypesOrdersAndVersions) {
  TempDir t;
  // Shape (Z, Y, X) = (2, 3, 4): value = 100 z + 10 y + x at a[z, y, x].
  std::vector<uint16_t> c_order, f_order;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) c_order.push_back(uint16_t(100 * z + 10 * y + x));
  for (int x = 0; x < 4; ++x)
    for (int y = 0; y < 3; ++y)
      for (int z = 0; z < 2; ++z) f_order.push_back(uint16_t(100 * z + 10 * y + x));
  const std::string shape = "(2, 3, 4)";
  const Volume c =
      vpsim::load_volume(t.write("c.npy", npy(header("<u2", false, shape), bytes_of(c_order))));
  EXPECT_EQ(c.dims, (std::array<int, 3>{4, 3, 2}));
  EXPECT_EQ(c.native_type, "uint16");
  EXPECT_EQ(c.at(3, 2, 1), 123);
  EXPECT_EQ(c.at(1, 0, 0), 1);
  EXPECT_EQ(c.spacing, vpsim::dvec3(1.0));
  EXPECT_EQ(c.format, ".npy 1.0, dtype '<u2', C order");
  const Volume f =
      vpsim::load_volume(t.write("f.npy", npy(header("<u2", true, shape), bytes_of(f_order))));
  EXPECT_EQ(f.dims, c.dims);
  EXPECT_EQ(f.words, c.words);
  EXPECT_TRUE(has_note(f, "Fortran order transposed")) << all_notes(f);
  const Volume be = vpsim::load_volume(
      t.write("be.npy", npy(header(">u2", false, shape), bytes_of(c_order, true))));
  EXPECT_EQ(be.words, c.words);
  for (int major : {2, 3}) {
    const Volume v = vpsim::load_volume(
        t.write("v.npy", npy(header("<u2", false, shape), bytes_of(c_order), major)));
    EXPECT_EQ(v.words, c.words) << major;
  }
  // Key order, double quotes, Python 2 longs, a one-element tuple spacing, no trailing comma.
  const Volume k = vpsim::load_volume(t.write(
      "k.npy", npy("{\"shape\": (2L, 3L, 4L), \"fortran_order\": False, \"descr\": \"<u2\"}",
                   bytes_of(c_order))));
  EXPECT_EQ(k.words, c.words);
  // Signed and float types: the same codes as the raw reader gives for the same bytes.
  std::vector<int16_t> s16;
  for (uint16_t v : c_order) s16.push_back(int16_t(int(v) - 200));
  for (bool big : {false, true}) {
    const Volume s = vpsim::load_volume(
        t.write("s.npy", npy(header(big ? ">i2" : "<i2", false, shape), bytes_of(s16, big))));
    EXPECT_EQ(s.native_type, "int16");
    EXPECT_DOUBLE_EQ(s.native_min, -200);
    EXPECT_EQ(s.at(3, 2, 1), 123 - 200 - (-200));  // coded from the smallest value, -200
  }
  std::vector<int8_t> s8;
  for (uint16_t v : c_order) s8.push_back(int8_t(int(v) - 100));
  const Volume i1 =
      vpsim::load_volume(t.write("i1.npy", npy(header("|i1", false, shape), bytes_of(s8))));
  EXPECT_EQ(i1.native_type, "int8");
  EXPECT_EQ(i1.at(3, 2, 1), 123 - 100 + 128);
  std::vector<uint8_t> u8(c_order.begin(), c_order.end());
  const Volume u1 =
      vpsim::load_volume(t.write("u1.npy", npy(header("|u1", false, shape), bytes_of(u8))));
  EXPECT_EQ(u1.word_bits, 8);
  EXPECT_EQ(u1.at(2, 1, 1), 112);
  std::vector<float> fl;
  for (uint16_t v : c_order) fl.push_back(float(v) * 0.5f);
  const Volume f4 =
      vpsim::load_volume(t.write("f4.npy", npy(header("<f4", false, shape), bytes_of(fl))));
  vpsim::RawSpec spec;
  spec.dims = {4, 3, 2};
  spec.type = "float32";
  spec.files = {t.write("f4.raw", bytes_of(fl)).string()};
  EXPECT_EQ(f4.words, vpsim::load_raw(spec).words);
  std::vector<double> db(fl.begin(), fl.end());
  const Volume f8 = vpsim::load_volume(
      t.write("f8.npy", npy(header(">f8", true, shape),
                            bytes_of(
                                [&] {
                                  std::vector<double> fo;
                                  for (int x = 0; x < 4; ++x)
                                    for (int y = 0; y < 3; ++y)
                                      for (int z = 0; z < 2; ++z)
                                        fo.push_back(db[std::size_t((z * 3 + y) * 4 + x)]);
                                  return fo;
                                }(),
                                true))));
  EXPECT_EQ(f8.native_type, "float64");
  EXPECT_EQ(f8.words, f4.words);
  std::vector<uint32_t> u4(c_order.begin(), c_order.end());
  const Volume w4 =
      vpsim::load_volume(t.write("u4.npy", npy(header("<u4", false, shape), bytes_of(u4))));
  EXPECT_EQ(w4.words, c.words);
  // Extra bytes after the array are noted.
  const Volume tr = vpsim::load_volume(
      t.write("tr.npy", npy(header("<u2", false, shape), bytes_of(c_order) + "xyz")));
  EXPECT_TRUE(has_note(tr, "3 trailing bytes ignored")) << all_notes(tr);
}

TEST(VolumeIoNpy, Refused) {
  TempDir t;
  const std::string d24(24, '\0');
  auto load = [&](const std::string& bytes) { vpsim::load_volume(t.write("x.npy", bytes)); };
  expect_error("UnsupportedType", {"'|O'", "object arrays"},
               [&] { load(npy(header("|O", false, "(1, 1, 3)"), d24)); });
  expect_error("UnsupportedType", {"'<c8'", "complex"},
               [&] { load(npy(header("<c8", false, "(1, 1, 3)"), d24)); });
  expect_error("UnsupportedType", {"'<i8'", "64-bit"},
               [&] { load(npy(header("<i8", false, "(1, 1, 3)"), d24)); });
  expect_error("UnsupportedType", {"'<f2'"},
               [&] { load(npy(header("<f2", false, "(1, 1, 3)"), d24)); });
  expect_error("UnsupportedType", {"'|b1'", "booleans"},
               [&] { load(npy(header("|b1", false, "(1, 1, 3)"), d24)); });
  expect_error("UnsupportedType", {"structured"}, [&] {
    load(npy("{'descr': [('a', '<u2')], 'fortran_order': False, 'shape': (1, 1, 3), }", d24));
  });
  expect_error("MalformedFile", {"byte order '='"},
               [&] { load(npy(header("=u2", false, "(1, 1, 3)"), d24)); });
  expect_error("MalformedFile", {"byte order '|'"},
               [&] { load(npy(header("|u2", false, "(1, 1, 3)"), d24)); });
  expect_error("MalformedFile", {"not a .npy file"}, [&] { load("\x93NUMPZ\x01\x00"); });
  expect_error("TruncatedFile", {"shorter than the .npy magic"}, [&] { load("\x93NUM"); });
  expect_error("UnsupportedFormat", {"version 4.0"}, [&] {
    std::string s = npy(header("<u2", false, "(1, 1, 3)"), d24, 2);
    s[6] = 4;
    load(s);
  });
  expect_error("TruncatedFile", {"header of 65535 bytes"},
               [&] { load(std::string("\x93NUMPY\x01\x00\xff\xff{", 11)); });
  expect_error("TruncatedFile", {"needs 6 bytes", "the file has 4"},
               [&] { load(npy(header("<u2", false, "(1, 1, 3)"), std::string(4, '\0'))); });
  // A claim far beyond the file is refused before anything is allocated.
  expect_error("TruncatedFile", {"(1000, 1000, 1000)", "needs 4000000000 bytes"},
               [&] { load(npy(header("<f4", false, "(1000, 1000, 1000)"), d24)); });
  expect_error("ImpossibleSize", {"exceed 2^31 voxels"},
               [&] { load(npy(header("<u2", false, "(100000, 100000, 100000)"), d24)); });
  expect_error("ImpossibleSize", {"dimension y is 0"},
               [&] { load(npy(header("<u2", false, "(3, 0, 3)"), d24)); });
  expect_error("UnsupportedFormat", {"2 dimensions"},
               [&] { load(npy(header("<u2", false, "(3, 4)"), d24)); });
  expect_error("UnsupportedFormat", {"0 dimensions"},
               [&] { load(npy(header("<u2", false, "()"), d24)); });
  expect_error("MalformedFile", {"an integer below 10^18"},
               [&] { load(npy(header("<u2", false, "(1, 1, 99999999999999999999)"), d24)); });
  expect_error("MalformedFile", {"a non-negative integer"},
               [&] { load(npy(header("<u2", false, "(1, -1, 3)"), d24)); });
  expect_error("MalformedFile", {"lacks 'shape'"},
               [&] { load(npy("{'descr': '<u2', 'fortran_order': False}", d24)); });
  expect_error("MalformedFile", {"unknown key 'extra'"}, [&] {
    load(npy("{'descr': '<u2', 'fortran_order': False, 'shape': (1, 1, 3), 'extra': 1}", d24));
  });
  expect_error("MalformedFile", {"'descr' twice"}, [&] {
    load(npy("{'descr': '<u2', 'descr': '<u2', 'fortran_order': False, 'shape': (1,1,3)}", d24));
  });
  expect_error("MalformedFile", {"expected a string, True, False or a tuple"},
               [&] { load(npy("{'descr': '<u2', 'fortran_order': 0, 'shape': (1,1,3)}", d24)); });
  expect_error("MalformedFile", {"the end of the string"},
               [&] { load(npy("{'descr': '<u2", d24)); });
  expect_error("MalformedFile", {"only padding after the header dict"}, [&] {
    load(npy("{'descr': '<u2', 'fortran_order': False, 'shape': (1,1,3)} junk", d24));
  });
  expect_error("MalformedFile", {"not ASCII"}, [&] {
    load(npy("{'descr': '<u2', 'fortran_order': False, 'shape': (1,1,3)}\xff", d24));
  });
  expect_error("MalformedFile", {"'{' opening the header dict"}, [&] { load(npy("", d24)); });
}

// ================================================================ SLC one voxel short per slice

namespace {

// Run-length codes for `voxels` as literal runs of at most 127, then the terminating 0.
std::string slc_rle(const uint8_t* voxels, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n;) {
    const std::size_t k = std::min<std::size_t>(127, n - i);
    s += char(0x80 | k);
    s.append(reinterpret_cast<const char*>(voxels + i), k);
    i += k;
  }
  return s + '\0';
}

// An SLC file of the volume's (8-bit) codes, each slice written `short_by` voxels short.
std::string slc_file(const Volume& v, std::size_t short_by) {
  std::string s = "11111\n" + std::to_string(v.dims[0]) + " " + std::to_string(v.dims[1]) + " " +
                  std::to_string(v.dims[2]) + " 8\n1.0 1.0 1.0\n1 3 0 1\n0 0 X";
  const std::size_t plane = std::size_t(v.dims[0]) * v.dims[1];
  std::vector<uint8_t> b(plane);
  for (int z = 0; z < v.dims[2]; ++z) {
    for (std::size_t i = 0; i < plane; ++i) b[i] = uint8_t(v.words[z * plane + i]);
    const std::string r = slc_rle(b.data(), plane - short_by);
    s += std::to_string(r.size()) + " X" + r;
  }
  return s;
}

}  // namespace

TEST(VolumeIoSlc, OneVoxelShortPerSlice) {
  TempDir t;
  // 3 x 2 x 2: each slice codes 5 of its 6 voxels.
  std::string s = "11111\n3 2 2 8\n1.0 1.0 1.0\n1 3 0 1\n0 0 X";
  s += "6 X" + std::string("\x85\x01\x02\x03\x04\x05\x00", 7).substr(0, 6);
  s += "7 X" + std::string("\x85\x0b\x0c\x0d\x0e\x0f\x00", 7);
  const Volume v = vpsim::load_volume(t.write("short.slc", s));
  EXPECT_EQ(v.words, (std::vector<uint16_t>{1, 2, 3, 4, 5, 0, 11, 12, 13, 14, 15, 0}));
  ASSERT_TRUE(has_note(v, "warning:")) << all_notes(v);
  EXPECT_TRUE(has_note(v,
                       "warning: 2 of 2 slices run-length decode to 1 voxel short (3x2-1 = 5 of 6 "
                       "voxels): slices 0..1; the missing voxel, the last of the slice (x 2, y 1), "
                       "is set to 0"))
      << all_notes(v);
  // Only slice 1 short.
  std::string one = "11111\n3 2 2 8\n1.0 1.0 1.0\n1 3 0 1\n0 0 X";
  one += "8 X" + std::string("\x86\x01\x02\x03\x04\x05\x06\x00", 8);
  one += "7 X" + std::string("\x85\x0b\x0c\x0d\x0e\x0f\x00", 7);
  const Volume w = vpsim::load_volume(t.write("one.slc", one));
  EXPECT_EQ(w.words[5], 6);
  EXPECT_TRUE(has_note(w, "1 of 2 slices run-length decode to 1 voxel short")) << all_notes(w);
  EXPECT_TRUE(has_note(w, "slice 1;")) << all_notes(w);
  // Two voxels short is not a known writer's habit: refused.
  std::string two = "11111\n3 2 1 8\n1.0 1.0 1.0\n1 3 0 1\n0 0 X";
  two += "6 X" + std::string("\x84\x01\x02\x03\x04\x00", 6);
  expect_error("MalformedFile", {"slice 0 decodes to 4 of 6 voxels"},
               [&] { vpsim::load_volume(t.write("two.slc", two)); });
  // A complete file has no warning.
  std::string full = "11111\n3 2 1 8\n1.0 1.0 1.0\n1 3 0 1\n0 0 X";
  full += "8 X" + std::string("\x86\x01\x02\x03\x04\x05\x06\x00", 8);
  EXPECT_FALSE(has_note(vpsim::load_volume(t.write("full.slc", full)), "warning"));
}

TEST(VolumeIoSlc, NeghipOneVoxelShortPerSlice) {
  // neghip re-encoded complete reads as neghip exactly. Its last voxel of every slice is in the
  // zero border, so it is first set to z + 1: encoded complete, those values come back; encoded
  // one voxel short, each is 0 and every other voxel is neghip's.
  const fs::path f = data_dir() / "neghip" / "neghip.slc";
  VPSIM_REQUIRE_DATA(f);
  TempDir t;
  const Volume ref = vpsim::load_volume(f);
  const Volume same = vpsim::load_volume(t.write("full.slc", slc_file(ref, 0)));
  EXPECT_EQ(same.words, ref.words);
  Volume marked = ref;
  std::vector<uint16_t> expect = ref.words;
  for (int z = 0; z < ref.dims[2]; ++z) {
    const std::size_t last = ref.index(ref.dims[0] - 1, ref.dims[1] - 1, z);
    marked.words[last] = uint16_t(z + 1);
    expect[last] = 0;
  }
  EXPECT_EQ(vpsim::load_volume(t.write("marked.slc", slc_file(marked, 0))).words, marked.words);
  const Volume v = vpsim::load_volume(t.write("short.slc", slc_file(marked, 1)));
  ASSERT_EQ(v.dims, ref.dims);
  EXPECT_EQ(v.words, expect);
  EXPECT_TRUE(has_note(v,
                       "warning: 66 of 66 slices run-length decode to 1 voxel short (66x66-1 = "
                       "4355 of 4356 voxels): slices 0..65"))
      << all_notes(v);
}

// ================================================================ DICOM with a DICOMDIR

namespace {

// A 4 x 3 uint16 slice at z, written by GDCM (value = 10 z + i).
void gdcm_slice(const fs::path& file, int z, const std::string& series_uid) {
  gdcm::Trace::WarningOff();
  gdcm::ImageWriter w;
  gdcm::Image& img = w.GetImage();
  img.SetNumberOfDimensions(2);
  const unsigned dims[2] = {4, 3};
  img.SetDimensions(dims);
  img.SetPixelFormat(gdcm::PixelFormat(gdcm::PixelFormat::UINT16));
  img.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  img.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  const double spacing[3] = {0.5, 0.5, 2.0};
  img.SetSpacing(spacing);
  img.SetOrigin(0, 0.0);
  img.SetOrigin(1, 0.0);
  img.SetOrigin(2, 2.0 * z);  // SetOrigin(const double*) of a 2-D image keeps only x and y
  std::string px;
  for (int i = 0; i < 12; ++i) {
    const uint16_t v = uint16_t(10 * z + i);
    px += {char(v & 0xff), char(v >> 8)};
  }
  gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
  pixels.SetByteValue(px.data(), uint32_t(px.size()));
  img.SetDataElement(pixels);
  gdcm::DataSet& ds = w.GetFile().GetDataSet();
  gdcm::Attribute<0x0020, 0x000e> series;
  series.SetValue(series_uid);
  ds.Replace(series.GetAsDataElement());
  gdcm::Attribute<0x0020, 0x000d> study;
  study.SetValue("1.2.826.0.1.3680043.2.1125.1.1");
  ds.Replace(study.GetAsDataElement());
  gdcm::Attribute<0x0008, 0x0016> sop;
  sop.SetValue("1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage (has ImagePositionPatient)
  ds.Replace(sop.GetAsDataElement());
  gdcm::UIDGenerator uid;
  gdcm::Attribute<0x0008, 0x0018> inst;
  inst.SetValue(uid.Generate());
  ds.Replace(inst.GetAsDataElement());
  gdcm::Attribute<0x0010, 0x0010> name;
  name.SetValue("TEST^DICOMDIR");
  ds.Replace(name.GetAsDataElement());
  gdcm::Attribute<0x0010, 0x0020> id;
  id.SetValue("1");
  ds.Replace(id.GetAsDataElement());
  gdcm::Attribute<0x0008, 0x0060> modality;
  modality.SetValue("CT");
  ds.Replace(modality.GetAsDataElement());
  gdcm::Attribute<0x0020, 0x0013> number;
  number.SetValue(z + 1);
  ds.Replace(number.GetAsDataElement());
  w.SetFileName(file.string().c_str());
  ASSERT_TRUE(w.Write()) << file;
}

// A Basic Text SR object: a DICOM file without PixelData.
void gdcm_sr(const fs::path& file, const std::string& series_uid) {
  gdcm::Writer w;
  gdcm::File& f = w.GetFile();
  f.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  gdcm::DataSet& ds = f.GetDataSet();
  gdcm::Attribute<0x0008, 0x0016> sop;
  sop.SetValue("1.2.840.10008.5.1.4.1.1.88.11");
  ds.Replace(sop.GetAsDataElement());
  gdcm::UIDGenerator uid;
  gdcm::Attribute<0x0008, 0x0018> inst;
  inst.SetValue(uid.Generate());
  ds.Replace(inst.GetAsDataElement());
  gdcm::Attribute<0x0008, 0x0060> modality;
  modality.SetValue("SR");
  ds.Replace(modality.GetAsDataElement());
  gdcm::Attribute<0x0020, 0x000e> series;
  series.SetValue(series_uid + ".9");
  ds.Replace(series.GetAsDataElement());
  w.SetFileName(file.string().c_str());
  ASSERT_TRUE(w.Write()) << file;
}

// Writes dir/DICOMDIR for the files with GDCM's generator; false (and why) when it cannot.
bool gdcm_dicomdir(const fs::path& dir, const std::vector<fs::path>& files, std::string& why) {
  gdcm::Trace::WarningOff();  // the generator's remarks on the test's own files
  gdcm::DICOMDIRGenerator gen;
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.string());
  gen.SetFilenames(names);
  gen.SetRootDirectory(dir.string());
  gen.SetDescriptor("VPSIM_TEST");
  if (!gen.Generate()) {
    why = "DICOMDIRGenerator::Generate failed";
    return false;
  }
  gdcm::Writer w;
  w.SetFile(gen.GetFile());
  w.SetFileName((dir / "DICOMDIR").string().c_str());
  if (!w.Write()) {
    why = "writing the DICOMDIR failed";
    return false;
  }
  return true;
}

}  // namespace

TEST(VolumeIoDicomDir, ExtensionlessSlicesWithDicomdirAndSr) {
  TempDir t;
  const fs::path dir = t.path() / "series";
  fs::create_directories(dir);
  std::vector<fs::path> slices;
  for (int z = 0; z < 3; ++z) {
    slices.push_back(dir / ("IM00000" + std::to_string(z + 1)));
    gdcm_slice(slices.back(), z, "1.2.826.0.1.3680043.2.1125.1.2");
  }
  std::string why;
  ASSERT_TRUE(gdcm_dicomdir(dir, slices, why)) << why;
  gdcm_sr(dir / "SR000001", "1.2.826.0.1.3680043.2.1125.1.2");
  const Volume v = vpsim::load_volume(dir);
  EXPECT_EQ(v.dims, (std::array<int, 3>{4, 3, 3}));
  for (int z = 0; z < 3; ++z)
    for (int i = 0; i < 12; ++i) EXPECT_EQ(v.words[std::size_t(z * 12 + i)], 10 * z + i);
  EXPECT_DOUBLE_EQ(v.spacing.z, 2.0);
  EXPECT_NE(v.format.find("3 files"), std::string::npos) << v.format;
  EXPECT_TRUE(has_note(v,
                       "2 non-image DICOM objects skipped: 1 x DICOMDIR (DICOMDIR); 1 x no "
                       "PixelData: Basic Text SR (SR000001)"))
      << all_notes(v);
  // Only non-image objects: refused, listing them.
  for (const auto& s : slices) fs::remove(s);
  expect_error("UnsupportedFormat",
               {"no DICOM image", "2 non-image objects skipped", "DICOMDIR", "Basic Text SR"},
               [&] { vpsim::load_volume(dir); });
  // A single file without PixelData is still refused as before.
  expect_error("MalformedFile", {"no PixelData"},
               [&] { vpsim::load_dicom_series(dir / "SR000001"); });
}

TEST(VolumeIoDicomDir, GantryTiltSeriesAsMediaFolder) {
  // The real series copied to extension-less IM000001.. names beside a DICOMDIR made by GDCM
  // reads exactly as the original folder.
  const fs::path src = data_dir() / "ct_head_gantry_tilt";
  VPSIM_REQUIRE_DATA(src / "01.dcm");
  const fs::path dir = fs::path(VPSIM_BINARY_DIR) / "test-volumes" / "gantry_dicomdir";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<fs::path> in;
  for (const auto& e : fs::directory_iterator(src))
    if (e.path().extension() == ".dcm") in.push_back(e.path());
  std::sort(in.begin(), in.end());
  ASSERT_EQ(in.size(), 28u);
  std::vector<fs::path> out;
  for (std::size_t k = 0; k < in.size(); ++k) {
    out.push_back(dir / fmt::format("IM{:06}", k + 1));
    fs::copy_file(in[k], out.back());
  }
  std::string why;
  const bool have_dicomdir = gdcm_dicomdir(dir, out, why);
  const Volume ref = vpsim::load_volume(src);
  const Volume v = vpsim::load_volume(dir);
  EXPECT_EQ(v.dims, ref.dims);
  EXPECT_EQ(v.words, ref.words);
  EXPECT_EQ(v.correction, ref.correction);
  EXPECT_EQ(v.spacing, ref.spacing);
  fs::remove_all(dir);
  if (!have_dicomdir) GTEST_SKIP() << "GDCM could not make a DICOMDIR of the series: " << why;
  EXPECT_TRUE(has_note(v, "1 non-image DICOM object skipped: 1 x DICOMDIR (DICOMDIR)"))
      << all_notes(v);
}

// ================================================================ real datasets, converted

namespace {

// The Python that has tifffile: $VPSIM_TEST_PYTHON, the venv setup.sh makes under build/, or
// python3.
std::string test_python() {
  if (const char* p = std::getenv("VPSIM_TEST_PYTHON")) return p;
  for (const fs::path& p : {vpsim::test::source_root() / "build" / "pyvenv" / "bin" / "python",
                            fs::path(VPSIM_BINARY_DIR) / "pyvenv" / "bin" / "python"})
    if (fs::exists(p)) return p.string();
  return "python3";
}

struct Dataset {
  const char* name;
  const char* path;  // under data_dir(); a raw spec for ct_head_headsq
};
void PrintTo(const Dataset& d, std::ostream* os) {
  *os << d.name;
}

Volume load_original(const Dataset& d) {
  if (std::string(d.name) == "headsq") {
    vpsim::RawSpec spec;
    spec.dims = {64, 64, 93};
    spec.type = "uint16";
    spec.mask = 0x7fff;
    spec.spacing = {3.2, 3.2, 1.5};
    for (int k = 1; k <= 93; ++k)
      spec.files.push_back((data_dir() / d.path / ("quarter." + std::to_string(k))).string());
    return vpsim::load_raw(spec);
  }
  return vpsim::load_volume(data_dir() / d.path);
}

// The native values of an integer volume (code + mapping offset) as little-endian bytes.
std::string native_bytes(const Volume& v) {
  std::string s;
  for (uint16_t w : v.words) {
    const long long x = llround(v.mapping.to_native(w));
    if (v.native_type == "uint8") {
      s += char(x);
    } else {
      const uint16_t u = uint16_t(x);
      s += {char(u & 0xff), char(u >> 8)};
    }
  }
  return s;
}

void expect_same(const Volume& v, const Volume& ref, bool xy_spacing, bool z_spacing) {
  EXPECT_EQ(v.dims, ref.dims);
  EXPECT_EQ(v.native_type, ref.native_type);
  EXPECT_EQ(v.word_bits, ref.word_bits);
  EXPECT_EQ(v.value_bits, ref.value_bits);
  EXPECT_DOUBLE_EQ(v.native_min, ref.native_min);
  EXPECT_DOUBLE_EQ(v.native_max, ref.native_max);
  EXPECT_EQ(v.mapping.description, ref.mapping.description);
  EXPECT_TRUE(v.words == ref.words) << "voxels differ";
  for (int a = 0; a < 2; ++a)
    EXPECT_NEAR(v.spacing[a], xy_spacing ? ref.spacing[a] : 1.0, 1e-6 * ref.spacing[a]) << a;
  if (z_spacing)
    EXPECT_NEAR(v.spacing.z, ref.spacing.z, 1e-12 * ref.spacing.z);
  else
    EXPECT_DOUBLE_EQ(v.spacing.z, 1.0);
  for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(v.correction[c][c], v.spacing[c]);
}

class Converted : public ::testing::TestWithParam<Dataset> {};

}  // namespace

TEST_P(Converted, TiffAndNpyCopiesReadAsTheOriginal) {
  const Dataset& d = GetParam();
  VPSIM_REQUIRE_DATA(data_dir() / d.path);
  const Volume ref = load_original(d);
  ASSERT_EQ(ref.mapping.scale, 1.0);  // integer data: code + offset is the value
  const fs::path dir = fs::path(VPSIM_BINARY_DIR) / "test-volumes" / d.name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path raw = dir / "original.raw";
  std::ofstream(raw, std::ios::binary) << native_bytes(ref);
  const fs::path prefix = dir / d.name;
  const std::string cmd =
      "'" + test_python() + "' '" +
      (vpsim::test::source_root() / "testbench" / "tests" / "write_volume_copies.py").string() +
      "' '" + raw.string() + "' '" + prefix.string() + "' " + std::to_string(ref.dims[0]) + " " +
      std::to_string(ref.dims[1]) + " " + std::to_string(ref.dims[2]) + " " + ref.native_type +
      " " + fmt::format("{:.17g} {:.17g} {:.17g}", ref.spacing.x, ref.spacing.y, ref.spacing.z);
  const int rc = std::system(cmd.c_str());
  if (WIFEXITED(rc) && WEXITSTATUS(rc) == 3) {
    if (vpsim::test::in_ci())
      FAIL() << "CI=true and tifffile missing (scripts/setup.sh installs it)";
    GTEST_SKIP() << "tifffile is not installed (scripts/setup.sh installs it into build/pyvenv)";
  }
  ASSERT_EQ(rc, 0) << cmd;
  const std::string p = prefix.string();
  if (ref.native_type != "int16") {
    SCOPED_TRACE("ImageJ multi-page TIFF");
    const Volume v = vpsim::load_volume(p + ".tif");
    expect_same(v, ref, true, true);
    EXPECT_NE(v.format.find("TIFF (" + std::to_string(ref.dims[2]) + " pages"), std::string::npos);
  }
  {
    SCOPED_TRACE("big-endian Deflate+predictor TIFF, centimetres");
    expect_same(vpsim::load_volume(p + "_cm_deflate.tif"), ref, true, false);
  }
  {
    SCOPED_TRACE("BigTIFF, resolution 1 per unit (none)");
    expect_same(vpsim::load_volume(p + "_bigtiff.tif"), ref, false, false);
  }
  {
    SCOPED_TRACE("folder of single-page slices");
    const Volume v = vpsim::load_volume(p + "_slices");
    expect_same(v, ref, true, false);
    EXPECT_EQ(v.format, "TIFF slices (" + std::to_string(ref.dims[2]) + " files)");
  }
  expect_error("UnsupportedFormat", {"LZMA", "is not read"},
               [&] { vpsim::load_volume(p + "_lzma.tif"); });
  std::vector<std::string> npys = {".npy", "_fortran.npy", "_v2.npy", "_v3.npy"};
  if (ref.native_type != "uint8") npys.push_back("_be.npy");
  for (const auto& suffix : npys) {
    SCOPED_TRACE(suffix);
    expect_same(vpsim::load_volume(p + suffix), ref, false, false);
  }
  // vpsim info prints the new formats.
  const std::string info = vpsim::describe_volume(vpsim::load_volume(p + "_fortran.npy"));
  EXPECT_NE(info.find("Fortran order"), std::string::npos) << info;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(RealData, Converted,
                         ::testing::Values(Dataset{"neghip", "neghip/neghip.slc"},
                                           Dataset{"tooth", "tooth/tooth.nrrd"},
                                           Dataset{"lidc2", "ct_lung_lidc2/LIDC2.vti"},
                                           Dataset{"headsq", "ct_head_headsq"},
                                           Dataset{"gantry", "ct_head_gantry_tilt"}),
                         [](const auto& info) { return std::string(info.param.name); });
