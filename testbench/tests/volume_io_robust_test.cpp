// Volume readers on hostile input: every file here is made by the test in a temporary
// directory (a valid one first, then cut or corrupted), and each must end in the named
// vpsim::Error, without aborting, overreading, hanging or allocating for claims the file cannot
// back. Regression tests for the defects of the robustness issue (DICOM aborts and overreads,
// truncated pixel data, memory sized from header claims, silent ASCII value changes, float
// ranges that overflow, header numbers of every reader).
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"
#include "testbench/volume_io/volume_io.h"
#include "testbench/tests/test_support.h"

namespace fs = std::filesystem;
using vpsim::Volume;

namespace {

using vpsim::test::expect_error;  // test_support.h

// A scratch folder per test (test_support.h).
struct TempDir : vpsim::test::TempDir {
  TempDir() : vpsim::test::TempDir("vpsim_volume_io_robust") {}
};

std::string le16(uint16_t v) {
  return std::string{char(v & 0xff), char(v >> 8)};
}
std::string le32(uint32_t v) {
  return le16(uint16_t(v & 0xffff)) + le16(uint16_t(v >> 16));
}
std::string le64(uint64_t v) {
  return le32(uint32_t(v)) + le32(uint32_t(v >> 32));
}

std::string zlib_bytes(const std::string& data) {
  uLongf n = compressBound(uLong(data.size()));
  std::string out(n, '\0');
  compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(data.data()),
            uLong(data.size()), 9);
  out.resize(n);
  return out;
}

// ---------------------------------------------------------------- a minimal DICOM writer

// One little-endian element, explicit VR unless `implicit`; the value is padded to even length.
std::string element(uint16_t g, uint16_t e, const char* vr, std::string value,
                    bool implicit = false) {
  if (value.size() % 2) value += (std::string(vr) == "UI" || std::string(vr) == "OB") ? '\0' : ' ';
  if (implicit) return le16(g) + le16(e) + le32(uint32_t(value.size())) + value;
  const std::string v(vr);
  const bool lng = v == "OB" || v == "OW" || v == "SQ" || v == "UN" || v == "UT";
  std::string s = le16(g) + le16(e) + v;
  s += lng ? std::string(2, '\0') + le32(uint32_t(value.size())) : le16(uint16_t(value.size()));
  return s + value;
}

struct SliceSpec {
  unsigned rows = 32, cols = 32;
  unsigned bits = 16;
  unsigned spp = 1;
  double z = 0;
  std::string ts = "1.2.840.10008.1.2.1";
  std::string series = "1.2.3.4.5";
  std::string frames;          // NumberOfFrames, empty = absent
  long long pixel_bytes = -1;  // -1 = rows x cols x bits/8 x spp
  std::string iop = "1\\0\\0\\0\\1\\0";
  std::string spacing = "1\\1";
  std::string extra;      // elements inserted before PixelData (tags 0028,xxxx < ...)
  bool implicit = false;  // data set in implicit VR (give ts "1.2.840.10008.1.2" too)
};

// A CT slice holding value = (x + y + z index) for uint16 pixels.
std::string dicom_slice(const SliceSpec& s) {
  const std::string sop = "1.2.840.10008.5.1.4.1.1.2";
  const std::string inst = "1.2.3.4.5.6." + std::to_string(int(s.z * 10));
  std::string meta = element(0x0002, 0x0001, "OB", std::string("\0\1", 2)) +
                     element(0x0002, 0x0002, "UI", sop) + element(0x0002, 0x0003, "UI", inst) +
                     element(0x0002, 0x0010, "UI", s.ts) + element(0x0002, 0x0012, "UI", "1.2.3.4");
  std::string out(128, '\0');
  out += "DICM";
  out += element(0x0002, 0x0000, "UL", le32(uint32_t(meta.size()))) + meta;
  auto el = [&](uint16_t g, uint16_t e, const char* vr, const std::string& value) {
    return element(g, e, vr, value, s.implicit);
  };
  out += el(0x0008, 0x0016, "UI", sop) + el(0x0008, 0x0018, "UI", inst) +
         el(0x0008, 0x0060, "CS", "CT") + el(0x0020, 0x000d, "UI", "1.2.3.4") +
         el(0x0020, 0x000e, "UI", s.series) +
         el(0x0020, 0x0032, "DS", "0\\0\\" + std::to_string(int(s.z))) +
         el(0x0020, 0x0037, "DS", s.iop) + el(0x0028, 0x0002, "US", le16(uint16_t(s.spp))) +
         el(0x0028, 0x0004, "CS", "MONOCHROME2");
  if (!s.frames.empty()) out += el(0x0028, 0x0008, "IS", s.frames);
  out += el(0x0028, 0x0010, "US", le16(uint16_t(s.rows))) +
         el(0x0028, 0x0011, "US", le16(uint16_t(s.cols))) + el(0x0028, 0x0030, "DS", s.spacing) +
         el(0x0028, 0x0100, "US", le16(uint16_t(s.bits))) +
         el(0x0028, 0x0101, "US", le16(uint16_t(s.bits))) +
         el(0x0028, 0x0102, "US", le16(uint16_t(s.bits - 1))) + el(0x0028, 0x0103, "US", le16(0)) +
         s.extra;
  const std::size_t n = s.pixel_bytes >= 0 ? std::size_t(s.pixel_bytes)
                                           : std::size_t(s.rows) * s.cols * (s.bits / 8) * s.spp;
  std::string pixels(n, '\0');
  for (std::size_t i = 0; i + 1 < n; i += 2) {
    const std::size_t p = i / 2;
    const uint16_t v = uint16_t(p % s.cols + p / s.cols + std::size_t(s.z));
    pixels[i] = char(v & 0xff);
    pixels[i + 1] = char(v >> 8);
  }
  return out + el(0x7fe0, 0x0010, "OW", pixels);
}

std::size_t find_bytes(const std::string& hay, const std::string& needle) {
  const std::size_t at = hay.find(needle);
  EXPECT_NE(at, std::string::npos);
  return at;
}

// Offset of the PixelData value in a slice written by dicom_slice.
std::size_t pixel_value_at(const std::string& slice) {
  return find_bytes(slice, std::string("\xe0\x7f\x10\x00OW", 6)) + 12;
}

}  // namespace

// ---------------------------------------------------------------- DICOM (items 1 and 2)

TEST(VolumeIoRobust, DicomWriterMakesAReadableSeries) {
  // The base the corruptions below start from must itself load, else they prove nothing.
  TempDir t;
  for (int z = 0; z < 3; ++z) {
    SliceSpec s;
    s.z = z;
    t.write("series/" + std::to_string(z) + ".dcm", dicom_slice(s));
  }
  const Volume v = vpsim::load_volume(t.path() / "series");
  EXPECT_EQ(v.dims, (std::array<int, 3>{32, 32, 3}));
  EXPECT_EQ(v.native_type, "uint16");
  EXPECT_EQ(v.words[1 + 32 * 2 + 1024 * 2], 1 + 2 + 2);
  EXPECT_DOUBLE_EQ(v.spacing.z, 1.0);
}

TEST(VolumeIoRobust, DicomCutShortIsTruncatedNotAbort) {
  TempDir t;
  const std::string full = dicom_slice({});
  ASSERT_GT(full.size(), 2000u);
  for (std::size_t cut : {std::size_t(100), std::size_t(150), std::size_t(200), std::size_t(1000)})
    expect_error("TruncatedFile", {"cut.dcm"},
                 [&] { vpsim::load_volume(t.write("cut.dcm", full.substr(0, cut))); });
  // Cut inside the meta group and inside an element header: the message names the element.
  expect_error("TruncatedFile", {"meta group length 114", "runs past the end"},
               [&] { vpsim::load_volume(t.write("m.dcm", full.substr(0, 175))); });
}

TEST(VolumeIoRobust, DicomHalfPixelDataIsTruncated) {
  TempDir t;
  const std::string full = dicom_slice({});
  const std::size_t px = pixel_value_at(full);
  expect_error("TruncatedFile", {"(7FE0,0010)", "claims 2048 bytes, 1024 remain"},
               [&] { vpsim::load_volume(t.write("half.dcm", full.substr(0, px + 1024))); });
  // One slice inside a series: the error names that slice.
  for (int z = 0; z < 3; ++z) {
    SliceSpec s;
    s.z = z;
    const std::string b = dicom_slice(s);
    t.write("series/" + std::to_string(z) + ".dcm", z == 1 ? b.substr(0, px + 1024) : b);
  }
  expect_error("TruncatedFile", {"1.dcm", "(7FE0,0010)"},
               [&] { vpsim::load_volume(t.path() / "series"); });
}

TEST(VolumeIoRobust, DicomRowsColumnsBeyondPixelData) {
  TempDir t;
  SliceSpec s;
  s.rows = 64;  // header says 64x32, PixelData holds 32x32
  s.pixel_bytes = 32 * 32 * 2;
  expect_error("TruncatedFile", {"PixelData holds 2048 bytes", "Rows 64", "needs 4096"},
               [&] { vpsim::load_volume(t.write("big.dcm", dicom_slice(s))); });
  s.rows = 16;  // more pixel data than the header accounts for
  expect_error("MalformedFile", {"PixelData holds 2048 bytes", "Rows 16"},
               [&] { vpsim::load_volume(t.write("small.dcm", dicom_slice(s))); });
}

TEST(VolumeIoRobust, DicomBadMetaHeader) {
  TempDir t;
  const std::string full = dicom_slice({});
  // A bad VR on the TransferSyntaxUID.
  std::string bad = full;
  const std::size_t ts = find_bytes(bad, std::string("\x02\x00\x10\x00UI", 6));
  bad[ts + 4] = '\x01';
  bad[ts + 5] = 'z';
  expect_error("MalformedFile", {"(0002,0010)", "invalid VR"},
               [&] { vpsim::load_volume(t.write("vr.dcm", bad)); });
  // Meta group length 4 bytes too short, and one past the end of the file.
  std::string gl = full;
  const uint32_t len = uint32_t(uint8_t(gl[140])) | uint32_t(uint8_t(gl[141])) << 8;
  gl.replace(140, 4, le32(len - 4));
  expect_error("MalformedFile", {"meta"}, [&] { vpsim::load_volume(t.write("gl.dcm", gl)); });
  gl.replace(140, 4, le32(0x7ffffff0));
  expect_error("TruncatedFile", {"meta group length"},
               [&] { vpsim::load_volume(t.write("gl2.dcm", gl)); });
  // No DICM magic.
  std::string nomagic = full;
  nomagic[129] = 'X';
  expect_error("MalformedFile", {"DICM"}, [&] { vpsim::load_volume(t.write("nm.dcm", nomagic)); });
  // An element in the data set longer than the file.
  std::string el = full;
  const std::size_t mod = find_bytes(el, std::string("\x08\x00\x60\x00"
                                                     "CS",
                                                     6));
  el.replace(mod + 6, 2, le16(0xfff0));
  expect_error("TruncatedFile", {"(0008,0060)", "claims 65520 bytes"},
               [&] { vpsim::load_volume(t.write("el.dcm", el)); });
}

TEST(VolumeIoRobust, DicomUnsupportedPixelModules) {
  TempDir t;
  SliceSpec s;
  s.spp = 3;
  expect_error("UnsupportedFormat", {"SamplesPerPixel 3"},
               [&] { vpsim::load_volume(t.write("rgb.dcm", dicom_slice(s))); });
  s = {};
  // Compressed syntaxes need encapsulated PixelData; a native (defined-length) one is refused.
  s.ts = "1.2.840.10008.1.2.5";
  expect_error("MalformedFile", {"defined length", "1.2.840.10008.1.2.5", "encapsulated"},
               [&] { vpsim::load_volume(t.write("rle.dcm", dicom_slice(s))); });
  s.ts = "1.2.840.10008.1.2.4.50";
  expect_error("MalformedFile", {"defined length", "1.2.840.10008.1.2.4.50"},
               [&] { vpsim::load_volume(t.write("jpg.dcm", dicom_slice(s))); });
  s.ts = "1.2.840.10008.1.2.4.100";  // MPEG2: not read
  expect_error("UnsupportedFormat", {"1.2.840.10008.1.2.4.100", "not supported"},
               [&] { vpsim::load_volume(t.write("mpeg.dcm", dicom_slice(s))); });
  s = {};
  s.bits = 12;
  expect_error("UnsupportedFormat", {"BitsAllocated 12"},
               [&] { vpsim::load_volume(t.write("b12.dcm", dicom_slice(s))); });
  s = {};
  s.frames = "2";
  s.pixel_bytes = 2 * 32 * 32 * 2;
  expect_error("UnsupportedFormat", {"2 frames"},
               [&] { vpsim::load_volume(t.write("mf.dcm", dicom_slice(s))); });
  s = {};
  s.iop = "0\\0\\0\\0\\0\\0";
  expect_error("MalformedFile", {"ImageOrientationPatient", "parallel or zero"},
               [&] { vpsim::load_volume(t.write("iop.dcm", dicom_slice(s))); });
  s.iop = "1\\0\\0\\0\\nan\\0";
  expect_error("MalformedFile", {"ImageOrientationPatient", "finite"},
               [&] { vpsim::load_volume(t.write("iop2.dcm", dicom_slice(s))); });
  s = {};
  s.spacing = "0\\1";
  expect_error("MalformedFile", {"PixelSpacing", "positive"},
               [&] { vpsim::load_volume(t.write("ps.dcm", dicom_slice(s))); });
  s = {};
  s.extra = element(0x0028, 0x1053, "DS", "abc");
  expect_error("MalformedFile", {"RescaleSlope", "'abc'"},
               [&] { vpsim::load_volume(t.write("rs.dcm", dicom_slice(s))); });
}

TEST(VolumeIoRobust, DicomSequences) {
  TempDir t;
  // A well-formed undefined-length sequence with one undefined-length item is walked and read.
  const std::string item_start = le16(0xfffe) + le16(0xe000) + le32(0xffffffffu);
  const std::string item_end = le16(0xfffe) + le16(0xe00d) + le32(0);
  const std::string seq_end = le16(0xfffe) + le16(0xe0dd) + le32(0);
  const std::string seq_head =
      le16(0x0028) + le16(0x3010) + "SQ" + std::string(2, '\0') + le32(0xffffffffu);
  const std::string inner = element(0x0028, 0x3002, "US", le16(256) + le16(0) + le16(8));
  SliceSpec s;
  s.extra = seq_head + item_start + inner + item_end + seq_end;
  EXPECT_EQ(vpsim::load_volume(t.write("ok.dcm", dicom_slice(s))).dims[0], 32);
  // The same sequence without its delimiters runs to the end of the file.
  std::string cut = dicom_slice(s);
  cut = cut.substr(0, find_bytes(cut, inner) + inner.size());
  expect_error("TruncatedFile", {"undefined-length"},
               [&] { vpsim::load_volume(t.write("cut.dcm", cut)); });
  // An item whose length exceeds its sequence.
  s.extra = le16(0x0028) + le16(0x3010) + "SQ" + std::string(2, '\0') + le32(16) + le16(0xfffe) +
            le16(0xe000) + le32(400) + std::string(8, '\0');
  expect_error("TruncatedFile", {"sequence item", "claims 400 bytes"},
               [&] { vpsim::load_volume(t.write("item.dcm", dicom_slice(s))); });
}

TEST(VolumeIoRobust, DicomImplicitVr) {
  TempDir t;
  SliceSpec s;
  s.implicit = true;
  s.ts = "1.2.840.10008.1.2";
  // A defined-length sequence (no VR to say so) holding one item is walked and read.
  const std::string inner = element(0x0028, 0x3002, "US", le16(256) + le16(0) + le16(8), true);
  const std::string item = le16(0xfffe) + le16(0xe000) + le32(uint32_t(inner.size())) + inner;
  s.extra = le16(0x0028) + le16(0x3010) + le32(uint32_t(item.size())) + item;
  EXPECT_EQ(vpsim::load_volume(t.write("ok.dcm", dicom_slice(s))).words[33], 2);
  // The item claims more than its sequence holds.
  std::string bad = dicom_slice(s);
  bad.replace(find_bytes(bad, item.substr(0, 4)) + 4, 4, le32(4000));
  expect_error("TruncatedFile", {"sequence item", "claims 4000 bytes"},
               [&] { vpsim::load_volume(t.write("bad.dcm", bad)); });
  // Half the PixelData, implicit VR.
  const std::string full = dicom_slice(s);
  const std::size_t px = find_bytes(full, le16(0x7fe0) + le16(0x0010)) + 8;
  expect_error("TruncatedFile", {"(7FE0,0010)", "claims 2048 bytes, 1024 remain"},
               [&] { vpsim::load_volume(t.write("half.dcm", full.substr(0, px + 1024))); });
}

// ---------------------------------------------------------------- compressed DICOM

namespace {

constexpr const char* kRle = "1.2.840.10008.1.2.5";
constexpr const char* kJpegLossless = "1.2.840.10008.1.2.4.70";  // process 14, SV1
constexpr const char* kJpegLs = "1.2.840.10008.1.2.4.80";        // JPEG-LS lossless
constexpr const char* kJpeg2000 = "1.2.840.10008.1.2.4.90";      // JPEG 2000 lossless

// Where the encapsulated PixelData of a GDCM-written file keeps its parts.
struct Encapsulated {
  std::size_t bot = 0;       // the Basic Offset Table item
  std::size_t fragment = 0;  // the first fragment item (its data 8 bytes later)
  uint32_t fragment_len = 0;
};

Encapsulated encapsulated(const std::string& f) {
  Encapsulated e;
  e.bot = find_bytes(f, std::string("\xe0\x7f\x10\x00OB\0\0\xff\xff\xff\xff", 12)) + 12;
  auto u32 = [&](std::size_t at) {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= uint32_t(uint8_t(f[at + k])) << (8 * k);
    return v;
  };
  EXPECT_EQ(f.substr(e.bot, 4), le16(0xfffe) + le16(0xe000));
  e.fragment = e.bot + 8 + u32(e.bot + 4);
  EXPECT_EQ(f.substr(e.fragment, 4), le16(0xfffe) + le16(0xe000));
  e.fragment_len = u32(e.fragment + 4);
  return e;
}

// Re-encodes a DICOM file in another transfer syntax with GDCM (the compressed files these
// tests need).
std::string dicom_transcode(const std::string& bytes, const std::string& ts_uid, std::string& why) {
  std::istringstream in(bytes);
  gdcm::ImageReader reader;
  reader.SetStream(in);
  if (!reader.Read()) {
    why = "GDCM cannot read the input";
    return {};
  }
  const gdcm::TransferSyntax ts = gdcm::TransferSyntax::GetTSType(ts_uid.c_str());
  if (ts == gdcm::TransferSyntax::TS_END) {
    why = "GDCM does not know the transfer syntax " + ts_uid;
    return {};
  }
  gdcm::ImageChangeTransferSyntax change;
  change.SetTransferSyntax(ts);
  change.SetInput(reader.GetImage());
  if (!change.Change()) {
    why = "GDCM cannot encode " + ts_uid;
    return {};
  }
  std::ostringstream out;
  gdcm::ImageWriter writer;
  writer.SetFile(reader.GetFile());
  writer.SetImage(change.GetOutput());
  writer.SetStream(out);
  if (!writer.Write()) {
    why = "GDCM cannot write " + ts_uid;
    return {};
  }
  return out.str();
}

// Three uncompressed slices in dir/raw and the same converted by GDCM to `ts` in dir/<name>;
// returns false (and the reason) when GDCM cannot write that syntax.
bool compressed_series(const TempDir& t, const std::string& ts, const std::string& name,
                       std::string& why) {
  for (int z = 0; z < 3; ++z) {
    SliceSpec s;
    s.z = z;
    const std::string raw = dicom_slice(s);
    t.write("raw/" + std::to_string(z) + ".dcm", raw);
    const std::string c = dicom_transcode(raw, ts, why);
    if (c.empty()) return false;
    t.write(name + "/" + std::to_string(z) + ".dcm", c);
  }
  return true;
}

std::string compressed_slice(const std::string& ts, std::string& why) {
  return dicom_transcode(dicom_slice({}), ts, why);
}

}  // namespace

TEST(VolumeIoRobust, DicomCompressedSeriesDecode) {
  // RLE, JPEG lossless, JPEG-LS and JPEG 2000 lossless series (converted by GDCM from an
  // uncompressed one)
  // load with the uncompressed series' voxels; the decoding runs in a child process.
  TempDir t;
  std::string skipped;
  for (const auto& [ts, name] : {std::pair{kRle, "rle"}, std::pair{kJpegLossless, "jpeg"},
                                 std::pair{kJpegLs, "jpegls"}, std::pair{kJpeg2000, "j2k"}}) {
    SCOPED_TRACE(name);
    std::string why;
    if (!compressed_series(t, ts, name, why)) {
      skipped += std::string(" ") + ts + " (" + why + ")";
      continue;
    }
    std::ifstream in(t.path() / name / "0.dcm", std::ios::binary);
    const std::string first((std::istreambuf_iterator<char>(in)), {});
    ASSERT_NE(first.find(ts), std::string::npos) << "not written as " << ts;
    const Volume ref = vpsim::load_volume(t.path() / "raw");
    const Volume v = vpsim::load_volume(t.path() / name);
    EXPECT_EQ(v.dims, ref.dims);
    EXPECT_EQ(v.native_type, ref.native_type);
    EXPECT_EQ(v.words, ref.words);
    EXPECT_EQ(v.correction, ref.correction);
  }
  if (!skipped.empty()) GTEST_SKIP() << "GDCM cannot write:" << skipped;
}

TEST(VolumeIoRobust, DicomCorruptCompressedIsMalformedNotAbort) {
  TempDir t;
  std::string why;
  const std::string rle = compressed_slice(kRle, why);
  ASSERT_FALSE(rle.empty()) << why;
  const Encapsulated e = encapsulated(rle);
  const std::size_t header = e.fragment + 8;  // the RLE header: segment count, 15 offsets
  ASSERT_EQ(rle.substr(header, 4), le32(2));  // 16-bit pixels: two byte segments
  // A segment count of 2^24 (at most 15 are allowed): GDCM 3.0.21 reads segment offsets far
  // beyond the 64-byte RLE header and the fragment and dies with SIGSEGV. Checked on this very
  // file with an in-process gdcm::ImageReader + Image::GetBuffer (what dicom.cpp did before the
  // decoding was moved to a child process): exit by signal 11. Now only the child dies.
  std::string bad = rle;
  bad.replace(header, 4, le32(0x01000000));
  expect_error(
      "MalformedFile",
      {"bad_count.dcm", "GDCM could not decode the RLE lossless pixel data", "aborted by signal"},
      [&] { vpsim::load_volume(t.write("bad_count.dcm", bad)); });
  // The second segment's offset beyond the fragment: GDCM reports the failure itself.
  bad = rle;
  bad.replace(header + 8, 4, le32(e.fragment_len + 100));
  expect_error("MalformedFile",
               {"bad_offset.dcm", "GDCM could not decode the RLE lossless pixel data",
                "GDCM reported a decoding failure"},
               [&] { vpsim::load_volume(t.write("bad_offset.dcm", bad)); });
  // A fragment's run bytes overwritten (every byte a literal-run header of 128 bytes).
  bad = rle;
  bad.replace(header + 64, 200, std::string(200, '\x80'));
  expect_error("MalformedFile", {"bad_runs.dcm", "GDCM could not decode the RLE lossless"},
               [&] { vpsim::load_volume(t.write("bad_runs.dcm", bad)); });

  // JPEG lossless whose DHT marker (FFC4, at byte 15 of the stream) becomes FF01 with length 0:
  // GDCM's JPEG16Codec::GetHeaderInfo hits assert(0) (SIGABRT) in GDCM 3.0.21, checked in
  // process the same way as the RLE case above.
  const std::string jpeg = compressed_slice(kJpegLossless, why);
  if (jpeg.empty()) GTEST_SKIP() << "GDCM cannot write JPEG lossless: " << why;
  const std::size_t js = encapsulated(jpeg).fragment + 8;
  ASSERT_EQ(jpeg.substr(js + 15, 2), "\xff\xc4");
  bad = jpeg;
  bad[js + 16] = '\x01';
  bad[js + 17] = '\x00';
  bad[js + 18] = '\x00';
  expect_error("MalformedFile",
               {"bad.jpg.dcm", "GDCM could not decode the JPEG lossless SV1 pixel data",
                "aborted by signal 6"},
               [&] { vpsim::load_volume(t.write("bad.jpg.dcm", bad)); });
}

TEST(VolumeIoRobust, DicomEncapsulatedStructure) {
  TempDir t;
  std::string why;
  const std::string rle = compressed_slice(kRle, why);
  ASSERT_FALSE(rle.empty()) << why;
  const Encapsulated e = encapsulated(rle);
  // A fragment length running past the end of the file: the walk stops it before GDCM.
  std::string bad = rle;
  bad.replace(e.fragment + 4, 4, le32(0x7ffffff0));
  expect_error("TruncatedFile", {"fragment 1", "claims 2147483632 bytes"},
               [&] { vpsim::load_volume(t.write("len.dcm", bad)); });
  // Cut inside the fragment, and after it (no sequence delimiter).
  expect_error("TruncatedFile", {"fragment 1", "remain"},
               [&] { vpsim::load_volume(t.write("cut.dcm", rle.substr(0, e.fragment + 100))); });
  const std::size_t after = e.fragment + 8 + e.fragment_len;
  expect_error("TruncatedFile", {"encapsulated PixelData", "sequence delimiter"},
               [&] { vpsim::load_volume(t.write("nodelim.dcm", rle.substr(0, after))); });
  // No Basic Offset Table item first; an odd offset table length; a delimiter with a length.
  bad = rle;
  bad.replace(e.bot, 4, le16(0x0008) + le16(0x0010));
  expect_error("MalformedFile", {"Basic Offset Table"},
               [&] { vpsim::load_volume(t.write("nobot.dcm", bad)); });
  bad = rle;
  bad.replace(after + 4, 4, le32(8));
  expect_error("MalformedFile", {"sequence delimiter", "length 8"},
               [&] { vpsim::load_volume(t.write("delim.dcm", bad)); });
}

namespace {

// Raw deflate (no zlib header), as the deflated transfer syntax stores the data set.
std::string raw_deflate(const std::string& data) {
  z_stream z{};
  EXPECT_EQ(deflateInit2(&z, 9, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&z, uLong(data.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = uInt(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

}  // namespace

TEST(VolumeIoRobust, DicomDeflated) {
  // Deflated explicit VR little endian: the data set after the meta is inflated and walked,
  // GDCM decodes it in the child; the voxels equal the explicit VR file's.
  TempDir t;
  SliceSpec s;
  const std::string plain = dicom_slice(s);
  s.ts = "1.2.840.10008.1.2.1.99";
  const std::string meta_ts = dicom_slice(s);
  const uint32_t gl = uint32_t(uint8_t(meta_ts[140])) | uint32_t(uint8_t(meta_ts[141])) << 8;
  const std::size_t body = 132 + 12 + gl;
  const std::string deflated = meta_ts.substr(0, body) + raw_deflate(meta_ts.substr(body));
  const Volume ref = vpsim::load_volume(t.write("plain.dcm", plain));
  const Volume v = vpsim::load_volume(t.write("deflated.dcm", deflated));
  EXPECT_EQ(v.dims, ref.dims);
  EXPECT_EQ(v.words, ref.words);
  // Cut inside the deflate stream; a stream that is not deflate data; half the PixelData
  // inside a complete deflate stream.
  expect_error("TruncatedFile", {"deflated data set", "ends inside"},
               [&] { vpsim::load_volume(t.write("cut.dcm", deflated.substr(0, body + 200))); });
  expect_error("MalformedFile", {"not a deflate stream"}, [&] {
    vpsim::load_volume(t.write("junk.dcm", meta_ts.substr(0, body) + std::string(300, '\xff')));
  });
  const std::size_t px = pixel_value_at(meta_ts) - body;
  expect_error("TruncatedFile", {"(7FE0,0010)", "claims 2048 bytes, 1024 remain"}, [&] {
    vpsim::load_volume(t.write(
        "half.dcm", meta_ts.substr(0, body) + raw_deflate(meta_ts.substr(body, px + 1024))));
  });
}

TEST(VolumeIoRobust, DicomWithoutPreamble) {
  // ACR-NEMA style: no preamble, no 'DICM', no meta group; the data set starts at byte 0.
  TempDir t;
  for (const bool implicit : {true, false}) {
    SCOPED_TRACE(implicit ? "implicit VR" : "explicit VR");
    SliceSpec s;
    s.implicit = implicit;
    s.ts = implicit ? "1.2.840.10008.1.2" : "1.2.840.10008.1.2.1";
    const std::string full = dicom_slice(s);
    const uint32_t gl = uint32_t(uint8_t(full[140])) | uint32_t(uint8_t(full[141])) << 8;
    const std::string bare = full.substr(132 + 12 + gl);
    ASSERT_EQ(bare.substr(0, 4), le16(0x0008) + le16(0x0016));
    const Volume ref = vpsim::load_volume(t.write("full.dcm", full));
    const Volume v = vpsim::load_volume(t.write("bare.dcm", bare));
    EXPECT_EQ(v.dims, ref.dims);
    EXPECT_EQ(v.words, ref.words);
    EXPECT_EQ(v.correction, ref.correction);
    // The same structural checks apply: half the PixelData is TruncatedFile.
    const std::size_t px = find_bytes(bare, le16(0x7fe0) + le16(0x0010)) + (implicit ? 8 : 12);
    expect_error("TruncatedFile", {"(7FE0,0010)", "claims 2048 bytes, 1024 remain"},
                 [&] { vpsim::load_volume(t.write("half.dcm", bare.substr(0, px + 1024))); });
  }
  // Bytes that start neither with a preamble nor with a data-set element are still refused.
  expect_error("MalformedFile", {"DICM", "does not start a data set"},
               [&] { vpsim::load_volume(t.write("junk.dcm", std::string(400, '\x01'))); });
}

// ---------------------------------------------------------------- item 3: claims vs file

TEST(VolumeIoRobust, GzipNrrdClaimBeyondMaximumRatio) {
  TempDir t;
  const std::string z = zlib_bytes(std::string(64, '\0'));
  const std::string h =
      "NRRD0004\ntype: double\ndimension: 3\nsizes: 1200 1200 1400\nendian: little\n"
      "encoding: gzip\n\n";
  // 16 128 000 000 bytes claimed from a ~12-byte stream: refused before allocating.
  expect_error("TooLarge", {"16128000000", "1032:1"},
               [&] { vpsim::load_volume(t.write("bomb.nrrd", h + z)); });
}

TEST(VolumeIoRobust, AsciiAndRawClaimsBeyondTheFile) {
  TempDir t;
  expect_error("TruncatedFile", {"cannot hold the 2016000000 values"}, [&] {
    vpsim::load_volume(t.write("a.nrrd",
                               "NRRD0004\ntype: double\ndimension: 3\nsizes: 1200 1200 1400\n"
                               "encoding: ascii\n\n1 2 3 4 5\n"));
  });
  expect_error("TruncatedFile", {"cannot hold"}, [&] {
    vpsim::load_volume(t.write(
        "a.vtk",
        "# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 1000 1000 "
        "1000\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 1000000000\nSCALARS s double\n1 2 3\n"));
  });
  expect_error("TruncatedFile", {"hold at most"}, [&] {
    vpsim::load_volume(t.write(
        "raw.slc", "11111\n2000 2000 500 8\n1 1 1\n1 0 0 0\n0 0 X" + std::string(100, '\0')));
  });
  expect_error("TooLarge", {"run-length", "2000x2000x500"}, [&] {
    vpsim::load_volume(t.write(
        "rle.slc", "11111\n2000 2000 500 8\n1 1 1\n1 0 0 1\n0 0 X" + std::string(100, '\0')));
  });
  vpsim::RawSpec spec;
  spec.dims = {2, 2, 2};
  spec.type = "uint8";
  spec.header_bytes = std::numeric_limits<std::size_t>::max() - 4;  // would wrap with the data
  spec.files = {t.write("x.raw", std::string(8, '\0')).string()};
  expect_error("BadArgument", {"header_bytes"}, [&] { vpsim::load_raw(spec); });
}

namespace {

// A 2x2x2 UInt8 .vti with an appended raw zlib-compressed array whose UInt64 block header is
// given (number of blocks, block size, last block size, compressed sizes), followed by `body`.
std::string vti_zlib(const std::string& extent, std::vector<uint64_t> header,
                     const std::string& body) {
  std::string s =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
      "byte_order=\"LittleEndian\" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n"
      "<ImageData WholeExtent=\"" +
      extent + "\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n<Piece Extent=\"" + extent +
      "\">\n<PointData Scalars=\"v\">\n<DataArray type=\"UInt8\" Name=\"v\" format=\"appended\" "
      "offset=\"0\"/>\n</PointData>\n</Piece>\n</ImageData>\n<AppendedData encoding=\"raw\">\n_";
  for (uint64_t h : header) s += le64(h);
  return s + body + "\n</AppendedData>\n</VTKFile>\n";
}

}  // namespace

TEST(VolumeIoRobust, VtiZlibBlockHeader) {
  TempDir t;
  const std::string z = zlib_bytes(std::string(8, '\x05'));
  // The base: one block of 8 bytes decodes.
  const Volume v =
      vpsim::load_volume(t.write("ok.vti", vti_zlib("0 1 0 1 0 1", {1, 8, 8, z.size()}, z)));
  EXPECT_EQ(v.words[7], 5);
  // (nblocks - 1) * block + last wraps to 8 in 64 bits: refused, not taken as 8.
  const uint64_t big = (uint64_t(1) << 63) + 4;
  expect_error("MalformedFile", {"overflows 64 bits"}, [&] {
    vpsim::load_volume(t.write("wrap.vti", vti_zlib("0 1 0 1 0 1", {2, big, big, 1, 1}, z)));
  });
  // 1000^3 voxels claimed from the same 12-odd compressed bytes.
  expect_error("TooLarge", {"1000000000 bytes", "1032:1"}, [&] {
    vpsim::load_volume(
        t.write("bomb.vti", vti_zlib("0 999 0 999 0 999", {1, 1000000000, 0, z.size()}, z)));
  });
}

// ---------------------------------------------------------------- item 4: ASCII values

namespace {

fs::path ascii_nrrd(const TempDir& t, const std::string& type, const std::string& values) {
  return t.write("v.nrrd", "NRRD0004\ntype: " + type +
                               "\ndimension: 3\nsizes: 2 1 1\nencoding: ascii\n\n" + values);
}

}  // namespace

TEST(VolumeIoRobust, AsciiValuesAreNeverAltered) {
  TempDir t;
  const Volume ok = vpsim::load_volume(ascii_nrrd(t, "uint8", "0 255\n"));
  EXPECT_EQ(ok.words, (std::vector<uint16_t>{0, 255}));
  expect_error("ValueOutOfRange", {"value 1", "'300'", "uint8 range 0..255"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "uint8", "1 300")); });
  expect_error("ValueOutOfRange", {"value 0", "'-1'", "uint8"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "uchar", "-1 3")); });
  expect_error("NonFiniteValue", {"value 1", "'nan'", "uint8"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "uint8", "7 nan")); });
  expect_error("ValueOutOfRange", {"'40000'", "int16 range -32768..32767"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "short", "40000 1")); });
  expect_error("BadValue", {"value 0", "'1.7'", "not an integer", "uint8"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "uint8", "1.7 2")); });
  expect_error("MalformedFile", {"'abc'", "not a number"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "float", "abc 2")); });
  expect_error("ValueOutOfRange", {"'1e39'", "float32"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "float", "1e39 2")); });
  expect_error("ValueOutOfRange", {"'1e999'", "float64"},
               [&] { vpsim::load_volume(ascii_nrrd(t, "double", "1e999 2")); });
  // Legacy VTK ASCII goes through the same parser.
  expect_error("ValueOutOfRange", {"'256'", "uint8"}, [&] {
    vpsim::load_volume(t.write(
        "v.vtk",
        "# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 1 1\n"
        "SPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 2\nSCALARS s unsigned_char\nLOOKUP_TABLE "
        "default\n1 256\n"));
  });
}

// ---------------------------------------------------------------- item 5: float ranges

TEST(VolumeIoRobust, FloatRangesThatOverflow) {
  TempDir t;
  auto raw_f64 = [&](std::vector<double> v) {
    vpsim::RawSpec spec;
    spec.dims = {int(v.size()), 1, 1};
    spec.type = "float64";
    spec.files = {t.write("f.raw", std::string(reinterpret_cast<const char*>(v.data()),
                                               v.size() * sizeof(double)))
                      .string()};
    return vpsim::load_raw(spec);
  };
  expect_error("ValueOutOfRange", {"-1e+308..1e+308", "float64"}, [&] {
    raw_f64({-1e308, 0, 1e308, 5});
  });
  expect_error("NonFiniteValue", {"sample 2"}, [&] {
    raw_f64({0, 1, std::numeric_limits<double>::infinity(), 3});
  });
  // The widest range that fits still quantises to the full code range.
  const Volume wide = raw_f64({-8e307, 0, 8e307});
  EXPECT_EQ(wide.words, (std::vector<uint16_t>{0, 32768, 65535}));
  // A subnormal range: levels / range overflows; codes must still be 0 and 65535.
  const Volume tiny = raw_f64({0, 5e-324});
  EXPECT_EQ(tiny.words, (std::vector<uint16_t>{0, 65535}));
}

// ---------------------------------------------------------------- item 6: header numbers

TEST(VolumeIoRobust, NrrdHeaderNumbers) {
  TempDir t;
  const std::string data(8, '\1');
  auto nrrd = [&](const std::string& fields) {
    return vpsim::load_volume(t.write(
        "h.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n" + fields + "encoding: raw\n\n" + data));
  };
  EXPECT_EQ(nrrd("sizes: 2 2 2\n").dims[2], 2);
  expect_error("MalformedFile", {"'5.9'", "not an integer"}, [&] { nrrd("sizes: 2 2 5.9\n"); });
  expect_error("ImpossibleSize", {"-2"}, [&] { nrrd("sizes: 2 -2 2\n"); });
  expect_error("ImpossibleSize", {"2147483648"}, [&] { nrrd("sizes: 2147483648 1 1\n"); });
  expect_error("MalformedFile", {"spacing y is 0"},
               [&] { nrrd("sizes: 2 2 2\nspacings: 1 0 1\n"); });
  expect_error("MalformedFile", {"spacing x is -1"},
               [&] { nrrd("sizes: 2 2 2\nspacings: -1 1 1\n"); });
  expect_error("MalformedFile", {"spacing z is inf"},
               [&] { nrrd("sizes: 2 2 2\nspacings: 1 1 inf\n"); });
  const Volume nan_sp = nrrd("sizes: 2 2 2\nspacings: 1 nan 1\n");
  ASSERT_FALSE(nan_sp.notes.empty());
  EXPECT_NE(nan_sp.notes.back().find("spacing y is NaN"), std::string::npos);
  expect_error("MalformedFile", {"space direction", "non-finite"}, [&] {
    nrrd("sizes: 2 2 2\nspace dimension: 3\nspace directions: (1,0,0) (0,inf,0) (0,0,1)\n");
  });
  expect_error("MalformedFile", {"space origin", "non-finite"},
               [&] { nrrd("sizes: 2 2 2\nspace dimension: 3\nspace origin: (0,nan,0)\n"); });
  expect_error("MalformedFile", {"header line 5", "100002 bytes long"},
               [&] { nrrd("sizes: 2 2 2\n# " + std::string(100000, 'x') + "\n"); });
  expect_error("TruncatedFile", {"byte skip"}, [&] { nrrd("sizes: 2 2 2\nbyte skip: 100\n"); });
  expect_error("MalformedFile", {"negative"}, [&] { nrrd("sizes: 2 2 2\nbyte skip: -5\n"); });
}

TEST(VolumeIoRobust, OtherReadersHeaderNumbers) {
  TempDir t;
  const std::string vtk_head = "# vtk DataFile Version 3.0\nx\nBINARY\nDATASET STRUCTURED_POINTS\n";
  auto vtk = [&](const std::string& fields) {
    return vpsim::load_volume(t.write(
        "h.vtk",
        vtk_head + fields + "POINT_DATA 8\nSCALARS s unsigned_char\n" + std::string(8, '\2')));
  };
  EXPECT_EQ(vtk("DIMENSIONS 2 2 2\n").words[0], 2);
  expect_error("MalformedFile", {"'5.9'"}, [&] { vtk("DIMENSIONS 2 2 5.9\n"); });
  expect_error("ImpossibleSize", {"-2"}, [&] { vtk("DIMENSIONS 2 -2 2\n"); });
  expect_error("MalformedFile", {"spacing y"}, [&] { vtk("DIMENSIONS 2 2 2\nSPACING 1 0 1\n"); });
  expect_error("MalformedFile", {"origin z"}, [&] { vtk("DIMENSIONS 2 2 2\nORIGIN 0 0 nan\n"); });
  expect_error("MalformedFile", {"header line at byte 27", "100000 bytes long"}, [&] {
    vpsim::load_volume(t.write(
        "long.vtk", "# vtk DataFile Version 3.0\n" + std::string(100000, 't') + "\nBINARY\n"));
  });

  expect_error("MalformedFile", {"'5.9'"}, [&] {
    vpsim::load_volume(t.write("h.slc", "11111\n2 2 5.9 8\n1 1 1\n1 0 0 0\n0 0 X"));
  });
  expect_error("MalformedFile", {"spacing y"}, [&] {
    vpsim::load_volume(
        t.write("s.slc", "11111\n2 2 2 8\n1 -1 1\n1 0 0 0\n0 0 X" + std::string(8, '\0')));
  });

  auto vti = [&](const std::string& extent, const std::string& origin) {
    std::string s =
        "<VTKFile type=\"ImageData\" byte_order=\"LittleEndian\">\n<ImageData WholeExtent=\"" +
        extent + "\" Origin=\"" + origin + "\">\n<Piece>\n<PointData>\n<DataArray type=\"UInt8\" " +
        "Name=\"v\" format=\"ascii\">1 2 3 4 5 6 7 8</DataArray>\n</PointData>\n</Piece>\n"
        "</ImageData>\n</VTKFile>\n";
    return vpsim::load_volume(t.write("h.vti", s));
  };
  EXPECT_EQ(vti("0 1 0 1 0 1", "0 0 0").words[7], 8);
  expect_error("MalformedFile", {"WholeExtent", "1e+300"},
               [&] { vti("0 1e300 0 1 0 1", "0 0 0"); });
  expect_error("MalformedFile", {"WholeExtent", "1.5"}, [&] { vti("0 1.5 0 1 0 1", "0 0 0"); });
  expect_error("MalformedFile", {"Origin y"}, [&] { vti("0 1 0 1 0 1", "0 inf 0"); });
}

TEST(VolumeIoRobust, NiftiHeaderNumbers) {
  TempDir t;
  // A 2x2x2 uint8 NIfTI-1 without sform/qform: spacing comes from pixdim.
  auto nii = [&](float pz, float vox_offset = 352.0f) {
    std::string h(352, '\0');
    auto put = [&](std::size_t at, auto v) { std::memcpy(&h[at], &v, sizeof v); };
    put(0, int32_t(348));
    const int16_t dim[8] = {3, 2, 2, 2, 1, 1, 1, 1};
    std::memcpy(&h[40], dim, sizeof dim);
    put(70, int16_t(2));
    put(72, int16_t(8));
    const float pixdim[8] = {1, 1, 1, pz, 1, 1, 1, 1};
    std::memcpy(&h[76], pixdim, sizeof pixdim);
    put(108, vox_offset);
    h[123] = 2;
    std::memcpy(&h[344], "n+1\0", 4);
    return vpsim::load_volume(t.write("p.nii", h + std::string(8, '\1')));
  };
  EXPECT_DOUBLE_EQ(nii(2.0f).spacing.z, 2.0);
  expect_error("MalformedFile", {"pixdim[3]", "-2"}, [&] { nii(-2.0f); });
  expect_error("MalformedFile", {"pixdim[3]"}, [&] { nii(NAN); });
  // niftilib would size extension buffers from this offset: refused against the file size.
  expect_error("MalformedFile", {"vox_offset 1000000000", "360-byte file"}, [&] { nii(1, 1e9f); });
}

TEST(VolumeIoRobust, NotARegularFile) {
  // A FIFO named like a volume would block the reader on open; it is refused first.
  TempDir t;
  const fs::path fifo = t.path() / "pipe.nrrd";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  expect_error("UnsupportedFormat", {"not a regular file"}, [&] { vpsim::load_volume(fifo); });
}
