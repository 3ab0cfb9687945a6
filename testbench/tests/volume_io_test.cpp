// Volume readers on the real datasets in ../shared/data (numbers from each PROVENANCE.txt) and
// on malformed files built in a temporary directory.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "sim/error.h"
#include "testbench/tests/test_support.h"
#include "testbench/volume_io/volume_io.h"

namespace fs = std::filesystem;
using vpsim::Volume;
using vpsim::test::data_dir;

namespace {

double native_mean(const Volume& v) {
  long double sum = 0;
  for (uint16_t w : v.words) sum += v.mapping.to_native(w);
  return static_cast<double>(sum / v.voxel_count());
}

void expect_basic(const Volume& v, std::array<int, 3> dims, const std::string& type, double lo,
                  double hi, vpsim::dvec3 spacing) {
  EXPECT_EQ(v.dims, dims);
  EXPECT_EQ(v.native_type, type);
  EXPECT_DOUBLE_EQ(v.native_min, lo);
  EXPECT_DOUBLE_EQ(v.native_max, hi);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.spacing[a], spacing[a], 1e-5 * spacing[a]) << a;
  EXPECT_EQ(v.words.size(), v.voxel_count());
  EXPECT_NO_THROW(v.validate());
}

// Integer data: the mean of the native values matches PROVENANCE to 1e-6 relative.
void expect_mean(const Volume& v, double mean) {
  EXPECT_NEAR(native_mean(v), mean, 1e-6 * std::abs(mean));
}

void expect_diagonal_correction(const Volume& v, vpsim::dvec3 origin = {0, 0, 0}) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_DOUBLE_EQ(v.correction[c][r], c == r ? v.spacing[c] : 0.0);
  for (int r = 0; r < 3; ++r) EXPECT_DOUBLE_EQ(v.correction[3][r], origin[r]);
}

template <typename F>
void expect_error(const std::string& code, F&& f) {
  try {
    f();
    ADD_FAILURE() << "no vpsim::Error, expected " << code;
  } catch (const vpsim::Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_FALSE(std::string(e.what()).empty());
  }
}

// A scratch folder per test (test_support.h).
struct TempDir : vpsim::test::TempDir {
  TempDir() : vpsim::test::TempDir("vpsim_volume_io") {}
};

using vpsim::test::file_bytes;

std::string gzip_bytes(const std::string& data, const fs::path& scratch) {
  gzFile g = gzopen(scratch.string().c_str(), "wb");
  gzwrite(g, data.data(), unsigned(data.size()));
  gzclose(g);
  return file_bytes(scratch);
}

// Independent float decoding for the round-trip tests.
float be_float(const unsigned char* p) {
  uint32_t u = (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3];
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

std::vector<unsigned char> b64(const std::string& s) {
  auto val = [](char c) -> int {
    const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* p = std::strchr(a, c);
    return p && c ? int(p - a) : -1;
  };
  std::vector<unsigned char> out;
  std::string q;
  for (char c : s)
    if (val(c) >= 0 || c == '=') q += c;
  for (std::size_t i = 0; i + 3 < q.size(); i += 4) {
    int n = 0;
    uint32_t w = 0;
    for (int k = 0; k < 4; ++k) {
      w <<= 6;
      if (q[i + k] != '=') w |= uint32_t(val(q[i + k])), ++n;
    }
    for (int k = 0; k < n - 1; ++k) out.push_back((unsigned char)(w >> (16 - 8 * k)));
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------- real datasets

TEST(VolumeIo, ToothNrrd) {
  const fs::path f = data_dir() / "tooth" / "tooth.nrrd";
  VPSIM_REQUIRE_DATA(f);
  const Volume v = vpsim::load_volume(f);
  expect_basic(v, {103, 94, 161}, "uint8", 0, 255, {1, 1, 1});
  expect_mean(v, 103.16516465850057);
  EXPECT_EQ(v.word_bits, 8);
  EXPECT_EQ(v.value_bits, 8);
  expect_diagonal_correction(v);
  EXPECT_NE(v.format.find("NRRD"), std::string::npos);
}

TEST(VolumeIo, NeghipSlc) {
  const fs::path f = data_dir() / "neghip" / "neghip.slc";
  VPSIM_REQUIRE_DATA(f);
  const Volume v = vpsim::load_volume(f);
  expect_basic(v, {66, 66, 66}, "uint8", 0, 255, {1, 1, 1});
  expect_mean(v, 16.77997954754153);
  expect_diagonal_correction(v);
}

TEST(VolumeIo, IronProtLegacyVtk) {
  const fs::path f = data_dir() / "ironprot" / "ironProt.vtk";
  VPSIM_REQUIRE_DATA(f);
  const Volume v = vpsim::load_volume(f);
  expect_basic(v, {68, 68, 68}, "uint8", 0, 255, {1, 1, 1});
  expect_mean(v, 13.138258828617952);
  expect_diagonal_correction(v);
}

TEST(VolumeIo, CarotidLegacyVtkFloatQuantised) {
  const fs::path f = data_dir() / "carotid" / "carotid.vtk";
  VPSIM_REQUIRE_DATA(f);
  const Volume v = vpsim::load_volume(f);
  expect_basic(v, {76, 49, 45}, "float32", 0, 580, {1, 1, 1});
  expect_diagonal_correction(v, {100, 80, 1});
  EXPECT_EQ(v.word_bits, 16);
  EXPECT_EQ(v.value_bits, 16);
  const double step = v.mapping.scale;
  EXPECT_NEAR(step, 580.0 / 65535.0, 1e-12);
  EXPECT_DOUBLE_EQ(v.mapping.offset, 0.0);
  EXPECT_NE(v.mapping.description.find("quantised to 16 bits"), std::string::npos);
  EXPECT_NEAR(native_mean(v), 99.04909297052154, step / 2);
  // Round trip against the float32 scalars decoded here (big-endian after LOOKUP_TABLE).
  const std::string bytes = file_bytes(f);
  const std::size_t lut = bytes.find("LOOKUP_TABLE default\n");
  ASSERT_NE(lut, std::string::npos);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + lut + 21);
  double worst = 0;
  for (std::size_t i = 0; i < v.voxel_count(); ++i)
    worst = std::max(worst, std::abs(v.mapping.to_native(v.words[i]) - be_float(p + 4 * i)));
  EXPECT_LE(worst, step / 2 * (1 + 1e-9));
  // Narrower quantisation: 8-bit words.
  const Volume v8 = vpsim::load_volume(f, {.float_bits = 8});
  EXPECT_EQ(v8.word_bits, 8);
  EXPECT_EQ(v8.code_range()[1], 255);
  EXPECT_NEAR(v8.mapping.scale, 580.0 / 255.0, 1e-12);
}

TEST(VolumeIo, HydrogenVtiFloatQuantised) {
  const fs::path f = data_dir() / "hydrogen" / "hydrogen.vti";
  VPSIM_REQUIRE_DATA(f);
  const Volume v = vpsim::load_volume(f);
  expect_basic(v, {64, 64, 64}, "float32", 0, 1, {1, 1, 1});
  expect_diagonal_correction(v);
  const double step = v.mapping.scale;
  EXPECT_NEAR(step, 1.0 / 65535.0, 1e-15);
  EXPECT_NEAR(native_mean(v), 0.01852420414098101, step / 2);
  // Independent decode: base64 (header and blocks encoded apart), UInt32 header, zlib blocks.
  const std::string text = file_bytes(f);
  const std::size_t a = text.find('>', text.find("<DataArray")) + 1;
  const std::size_t b = text.find("</DataArray>", a);
  const std::vector<unsigned char> raw = b64(text.substr(a, b - a));
  uint32_t h[3];
  std::memcpy(h, raw.data(), 12);
  std::vector<unsigned char> floats;
  std::size_t at = 12 + 4 * std::size_t(h[0]);
  for (uint32_t k = 0; k < h[0]; ++k) {
    uint32_t cs;
    std::memcpy(&cs, raw.data() + 12 + 4 * k, 4);
    uLongf len = (k + 1 == h[0] && h[2]) ? h[2] : h[1];
    std::vector<unsigned char> out(len);
    ASSERT_EQ(uncompress(out.data(), &len, raw.data() + at, cs), Z_OK);
    floats.insert(floats.end(), out.begin(), out.begin() + long(len));
    at += cs;
  }
  ASSERT_EQ(floats.size(), v.voxel_count() * 4);
  double worst = 0;
  for (std::size_t i = 0; i < v.voxel_count(); ++i) {
    float x;
    std::memcpy(&x, floats.data() + 4 * i, 4);
    worst = std::max(worst, std::abs(v.mapping.to_native(v.words[i]) - x));
  }
  EXPECT_LE(worst, step / 2 * (1 + 1e-9));
}

struct VtiCase {
  const char* dir;
  const char* file;
  std::array<int, 3> dims;
  double mean;
  vpsim::dvec3 spacing;
};
void PrintTo(const VtiCase& c, std::ostream* os) {
  *os << c.dir;
}

class VtiUint8 : public ::testing::TestWithParam<VtiCase> {};

TEST_P(VtiUint8, Reads) {
  const VtiCase& c = GetParam();
  const fs::path f = data_dir() / c.dir / c.file;
  VPSIM_REQUIRE_DATA(f);
  const Volume v = vpsim::load_volume(f);
  expect_basic(v, c.dims, "uint8", 0, 255, c.spacing);
  expect_mean(v, c.mean);
  expect_diagonal_correction(v);
  EXPECT_EQ(v.word_bits, 8);
}

INSTANTIATE_TEST_SUITE_P(
    Datasets, VtiUint8,
    ::testing::Values(
        VtiCase{"aneurism", "aneurism.vti", {256, 256, 256}, 1.0692098736763, {1, 1, 1}},
        VtiCase{"engine", "engine.vti", {256, 256, 128}, 22.34876835346222, {1, 1, 1}},
        VtiCase{"bonsai", "bonsai.vti", {256, 256, 256}, 13.711380004882812, {1, 1, 1}},
        VtiCase{"ct_lung_lidc2",
                "LIDC2.vti",
                {256, 256, 133},
                7.054514261116659,
                {1.40625, 1.40625, 2.5}}),
    [](const auto& info) { return std::string(info.param.dir); });

TEST(VolumeIo, HeadsqRaw) {
  const fs::path dir = data_dir() / "ct_head_headsq";
  VPSIM_REQUIRE_DATA(dir / "quarter.1");
  vpsim::RawSpec spec;
  spec.dims = {64, 64, 93};
  spec.type = "uint16";
  spec.mask = 0x7fff;
  spec.spacing = {3.2, 3.2, 1.5};
  for (int k = 1; k <= 93; ++k)
    spec.files.push_back((dir / ("quarter." + std::to_string(k))).string());
  const Volume v = vpsim::load_raw(spec);
  expect_basic(v, {64, 64, 93}, "uint16", 0, 3926, {3.2, 3.2, 1.5});
  expect_mean(v, 507.6873241137433);
  EXPECT_EQ(v.word_bits, 16);
  EXPECT_EQ(v.value_bits, 12);
  expect_diagonal_correction(v);
  // The slice order is the list order: reversing the list mirrors z.
  std::reverse(spec.files.begin(), spec.files.end());
  const Volume r = vpsim::load_raw(spec);
  EXPECT_EQ(r.at(10, 20, 0), v.at(10, 20, 92));
  EXPECT_EQ(r.at(33, 40, 50), v.at(33, 40, 42));
  // Declared value bits that the data does not fit are refused.
  spec.value_bits = 10;
  expect_error("ValueOutOfRange", [&] { vpsim::load_raw(spec); });
}

struct NiftiCase {
  const char* dir;
  const char* file;
  std::array<int, 3> dims;
  double max, mean;
  vpsim::dvec3 spacing;
  std::array<double, 12> affine;  // rows 0..2 of PROVENANCE "affine" (4 decimals)
};
void PrintTo(const NiftiCase& c, std::ostream* os) {
  *os << c.dir;
}

class Nifti : public ::testing::TestWithParam<NiftiCase> {};

TEST_P(Nifti, SformCorrection) {
  const NiftiCase& c = GetParam();
  const fs::path f = data_dir() / c.dir / c.file;
  VPSIM_REQUIRE_DATA(f);
  const Volume v = vpsim::load_volume(f);
  expect_basic(v, c.dims, "uint8", 0, c.max, c.spacing);
  expect_mean(v, c.mean);
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 4; ++col)
      EXPECT_NEAR(v.correction[col][r], c.affine[r * 4 + col], 6e-5) << r << "," << col;
  EXPECT_NE(v.notes.front().find("sform"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(
    Datasets, Nifti,
    ::testing::Values(NiftiCase{"ct_head_pitch",
                                "CT_pitch.nii.gz",
                                {175, 248, 58},
                                255,
                                38.0100095344033,
                                {0.8125, 0.8125, 2.3970494270324707},
                                {0.8125, 0, 0, -69.0208, 0, 0.779, 0.6808, -134.3856, 0, -0.2308,
                                 2.2983, -13.5688}},
                      NiftiCase{"mri_pd_aniso",
                                "chris_PD.nii.gz",
                                {191, 256, 54},
                                252,
                                47.433965665600155,
                                {0.8578751087188721, 0.8593749403953552, 2.3999972343444824},
                                {0.8579, -0.0052, 0.0084, -80.8311, 0.0047, 0.8498, 0.3568,
                                 -131.4941, -0.0038, -0.1277, 2.3733, -30.3499}}),
    [](const auto& info) { return std::string(info.param.dir); });

TEST(VolumeIo, DicomGantryTiltAndIrregularSpacing) {
  const fs::path dir = data_dir() / "ct_head_gantry_tilt";
  VPSIM_REQUIRE_DATA(dir / "01.dcm");
  const Volume v = vpsim::load_volume(dir);
  expect_basic(v, {512, 512, 28}, "int16", -1500, 2121, {0.4882812, 0.4882812, 4.22});
  expect_mean(v, -661.7291207994733);
  EXPECT_EQ(v.word_bits, 16);
  EXPECT_DOUBLE_EQ(v.mapping.offset, -1500.0);  // coded from the smallest value
  EXPECT_EQ(v.mapping.description, "code = value + 1500 (int16, from the smallest value)");
  EXPECT_EQ(v.code_range()[0], 0);     // -1500
  EXPECT_EQ(v.code_range()[1], 3621);  // 2121
  EXPECT_EQ(v.value_bits, 12);
  EXPECT_NEAR(v.gantry_tilt_deg, 18.5, 0.1);
  EXPECT_TRUE(v.irregular_spacing);
  ASSERT_EQ(v.slice_steps.size(), 27u);
  EXPECT_NEAR(*std::min_element(v.slice_steps.begin(), v.slice_steps.end()), 1.14, 0.005);
  EXPECT_NEAR(*std::max_element(v.slice_steps.begin(), v.slice_steps.end()), 7.38, 0.005);
  bool named = false;
  for (const auto& n : v.notes)
    if (n.find("irregular slice spacing: steps 1.14..7.38 mm") != std::string::npos) named = true;
  EXPECT_TRUE(named);
  // Shear: the z column is the mean stacking vector, 18.5 deg off the slice normal.
  const vpsim::dvec3 x(v.correction[0]), y(v.correction[1]), z(v.correction[2]);
  const vpsim::dvec3 normal = glm::normalize(glm::cross(x, y));
  const double angle = std::acos(glm::dot(glm::normalize(z), normal)) * 180.0 / M_PI;
  EXPECT_NEAR(angle, 18.5, 0.1);
  double sum = 0;
  for (double s : v.slice_steps) sum += s;
  EXPECT_NEAR(glm::length(z), sum / 27.0, 1e-6);  // collinear steps: |mean vector| = mean step
  EXPECT_NEAR(glm::length(x), 0.4882812, 1e-7);
  // Origin: the most inferior slice along the normal; rows ordered by position, not file name.
  EXPECT_NEAR(v.correction[3][0], -125.0, 1e-6);
  const std::string text = vpsim::describe_volume(v);
  EXPECT_NE(text.find("gantry tilt:  18.50 deg"), std::string::npos) << text;
  EXPECT_NE(text.find("irregular"), std::string::npos);
  EXPECT_NE(text.find("code = value + 1500"), std::string::npos);
}

TEST(VolumeIo, DescribeVolume) {
  const fs::path f = data_dir() / "hydrogen" / "hydrogen.vti";
  VPSIM_REQUIRE_DATA(f);
  const std::string text = vpsim::describe_volume(vpsim::load_volume(f));
  for (const char* key :
       {"source:", "format:", "dims:         64 x 64 x 64", "native type:  float32",
        "native range: 0 .. 1", "codes:", "16 value bits", "mapping:", "quantised to 16 bits",
        "spacing:", "correction"})
    EXPECT_NE(text.find(key), std::string::npos) << key << "\n" << text;
}

// ---------------------------------------------------------------- synthetic and malformed

TEST(VolumeIo, RawSignedAndFloatCodes) {
  TempDir t;
  std::string bytes;
  const int16_t vals[8] = {-1500, 0, 2121, -32768, 32767, 5, -5, 100};
  bytes.assign(reinterpret_cast<const char*>(vals), sizeof vals);
  vpsim::RawSpec spec;
  spec.dims = {2, 2, 2};
  spec.type = "int16";
  spec.files = {t.write("a.raw", bytes).string()};
  const Volume v = vpsim::load_raw(spec);
  EXPECT_EQ(v.words[0], 31268);
  EXPECT_EQ(v.words[3], 0);
  EXPECT_EQ(v.words[4], 65535);
  // The minimum present is -32768: coded from it, which is value + 32768 here.
  EXPECT_EQ(v.mapping.description, "code = value + 32768 (int16, from the smallest value)");
  EXPECT_DOUBLE_EQ(v.mapping.to_native(v.words[0]), -1500);
  // CT-like data: coded from its minimum, so -1024..3071 HU fills exactly 12 value bits.
  const int16_t ct[8] = {-1024, 0, 3071, 40, -1000, 1, 2, 3};
  spec.files = {t.write("ct.raw", std::string(reinterpret_cast<const char*>(ct), sizeof ct)).string()};
  const Volume c = vpsim::load_raw(spec);
  EXPECT_EQ(c.words[0], 0);
  EXPECT_EQ(c.words[1], 1024);
  EXPECT_EQ(c.words[2], 4095);
  EXPECT_EQ(c.value_bits, 12);
  EXPECT_EQ(c.mapping.description, "code = value + 1024 (int16, from the smallest value)");
  // Signed data without negative values is coded as it is.
  const int16_t pos[8] = {0, 1, 2, 3, 4, 5, 6, 1000};
  spec.files = {t.write("pos.raw", std::string(reinterpret_cast<const char*>(pos), sizeof pos)).string()};
  const Volume q = vpsim::load_raw(spec);
  EXPECT_EQ(q.words[7], 1000);
  EXPECT_EQ(q.value_bits, 10);
  EXPECT_EQ(q.mapping.description, "code = value (int16)");

  // Big-endian float64 with a header, one file per slice.
  vpsim::RawSpec fs64;
  fs64.dims = {2, 1, 2};
  fs64.type = "float64";
  fs64.big_endian = true;
  fs64.header_bytes = 3;
  const double d[4] = {-1.0, 0.5, 2.0, 1.0};
  for (int z = 0; z < 2; ++z) {
    std::string s = "HDR";
    for (int i = 0; i < 2; ++i) {
      uint64_t u;
      std::memcpy(&u, &d[z * 2 + i], 8);
      u = __builtin_bswap64(u);
      s.append(reinterpret_cast<const char*>(&u), 8);
    }
    fs64.files.push_back(t.write("s" + std::to_string(z), s).string());
  }
  const Volume f = vpsim::load_raw(fs64, {.float_bits = 12});
  EXPECT_EQ(f.native_min, -1.0);
  EXPECT_EQ(f.native_max, 2.0);
  EXPECT_EQ(f.words[0], 0);
  EXPECT_EQ(f.words[2], 4095);
  EXPECT_EQ(f.value_bits, 12);
  EXPECT_NEAR(f.mapping.to_native(f.words[1]), 0.5, f.mapping.scale / 2);
}

TEST(VolumeIo, NrrdGzipDetachedAndAttached) {
  TempDir t;
  std::string data(4 * 3 * 2 * 2, '\0');
  for (std::size_t i = 0; i < data.size() / 2; ++i) {
    const uint16_t w = uint16_t(i * 100);
    data[2 * i] = char(w >> 8);  // big-endian
    data[2 * i + 1] = char(w & 0xff);
  }
  const std::string gz = gzip_bytes(data, t.path() / "scratch.gz");
  const std::string header =
      "NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 4 3 2\nendian: big\n"
      "encoding: gzip\nspace dimension: 3\nspace directions: (0.5,0,0) (0,2,0) (0,0,3)\n"
      "space origin: (10,20,30)\n";
  const Volume a = vpsim::load_volume(t.write("a.nrrd", header + "\n" + gz));
  EXPECT_EQ(a.dims, (std::array<int, 3>{4, 3, 2}));
  EXPECT_EQ(a.words[5], 500);
  EXPECT_EQ(a.native_max, 2300);
  EXPECT_DOUBLE_EQ(a.spacing.x, 0.5);
  EXPECT_DOUBLE_EQ(a.correction[3][2], 30.0);
  EXPECT_DOUBLE_EQ(a.correction[2][2], 3.0);
  t.write("d.raw.gz", gz);
  const Volume b = vpsim::load_volume(t.write("d.nhdr", header + "data file: d.raw.gz\n"));
  EXPECT_EQ(b.words, a.words);
  EXPECT_NE(b.format.find("detached"), std::string::npos);
  // Truncated gzip stream and truncated raw data.
  expect_error("TruncatedFile", [&] {
    vpsim::load_volume(t.write("tg.nrrd", header + "\n" + gz.substr(0, gz.size() / 2)));
  });
  std::string raw_header = header;
  raw_header.replace(raw_header.find("gzip"), 4, "raw");
  expect_error("TruncatedFile", [&] {
    vpsim::load_volume(t.write("tr.nrrd", raw_header + "\n" + data.substr(0, 30)));
  });
  std::string zero = raw_header;
  zero.replace(zero.find("sizes: 4 3 2"), 12, "sizes: 4 0 2");
  expect_error("ImpossibleSize",
               [&] { vpsim::load_volume(t.write("z.nrrd", zero + "\n" + data)); });
  std::string huge = raw_header;
  huge.replace(huge.find("sizes: 4 3 2"), 12, "sizes: 4000000 3000000 2");
  expect_error("ImpossibleSize",
               [&] { vpsim::load_volume(t.write("h.nrrd", huge + "\n" + data)); });
  std::string badtype = raw_header;
  badtype.replace(badtype.find("unsigned short"), 14, "complex");
  expect_error("UnsupportedType",
               [&] { vpsim::load_volume(t.write("ty.nrrd", badtype + "\n" + data)); });
}

TEST(VolumeIo, MalformedSlc) {
  TempDir t;
  expect_error("MalformedFile", [&] {
    vpsim::load_volume(t.write("bad.slc", "12345\n2 2 2 8\n1 1 1\n1 0 0 0\n0 0 X"));
  });
  // Valid header, slice 1 truncated.
  std::string ok = "11111\n2 2 2 8\n1.0 1.0 1.0\n1 3 0 1\n0 0 X";
  ok += "3 X";
  ok += std::string("\x04\x07\x00", 3);
  expect_error("TruncatedFile", [&] { vpsim::load_volume(t.write("trunc.slc", ok + "9 X\x84")); });
  // A complete file decodes: slice 0 = four 7s, slice 1 = 1 2 3 4.
  const std::string full = ok + "6 X" + std::string("\x84\x01\x02\x03\x04\x00", 6);
  const Volume v = vpsim::load_volume(t.write("ok.slc", full));
  EXPECT_EQ(v.words, (std::vector<uint16_t>{7, 7, 7, 7, 1, 2, 3, 4}));
  // Run longer than the slice.
  expect_error("MalformedFile", [&] {
    vpsim::load_volume(t.write("long.slc", ok + "3 X" + std::string("\x09\x01\x00", 3)));
  });
  expect_error("ImpossibleSize", [&] {
    vpsim::load_volume(t.write("neg.slc", "11111\n-2 2 2 8\n1 1 1\n1 0 0 1\n0 0 X"));
  });
}

TEST(VolumeIo, MalformedVti) {
  TempDir t;
  // 2x2x2 uint8, uncompressed appended raw, header says 7 bytes instead of 8.
  auto vti = [](const std::string& extent, uint32_t nbytes, std::size_t payload) {
    std::string s =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
        "byte_order=\"LittleEndian\" header_type=\"UInt32\">\n<ImageData WholeExtent=\"" +
        extent + "\" Origin=\"1 2 3\" Spacing=\"0.5 0.5 2\">\n<Piece Extent=\"" + extent +
        "\">\n<PointData Scalars=\"v\">\n<DataArray type=\"UInt8\" Name=\"v\" "
        "format=\"appended\" offset=\"0\"/>\n</PointData>\n</Piece>\n</ImageData>\n"
        "<AppendedData encoding=\"raw\">\n_";
    s.append(reinterpret_cast<const char*>(&nbytes), 4);
    for (std::size_t i = 0; i < payload; ++i) s += char(i * 10);
    return s + "\n</AppendedData>\n</VTKFile>\n";
  };
  const Volume v = vpsim::load_volume(t.write("ok.vti", vti("0 1 0 1 0 1", 8, 8)));
  EXPECT_EQ(v.words[7], 70);
  EXPECT_DOUBLE_EQ(v.correction[3][2], 3.0);
  EXPECT_DOUBLE_EQ(v.spacing.z, 2.0);
  expect_error("MalformedFile",
               [&] { vpsim::load_volume(t.write("a.vti", vti("0 1 0 1 0 1", 7, 8))); });
  expect_error("TruncatedFile",
               [&] { vpsim::load_volume(t.write("b.vti", vti("0 1 0 1 0 1", 8, 5))); });
  expect_error("ImpossibleSize",
               [&] { vpsim::load_volume(t.write("c.vti", vti("0 1 0 -1 0 1", 0, 0))); });
}

TEST(VolumeIo, MalformedLegacyVtkAndRaw) {
  TempDir t;
  const std::string head =
      "# vtk DataFile Version 3.0\nx\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\n"
      "SPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 8\nSCALARS s short 1\nLOOKUP_TABLE default\n";
  expect_error("TruncatedFile", [&] { vpsim::load_volume(t.write("t.vtk", head + "abc")); });
  const Volume v = vpsim::load_volume(
      t.write("ok.vtk", head + std::string("\xff\xfe", 2) + std::string(14, '\0')));
  EXPECT_EQ(v.native_min, -2.0);  // big-endian 0xfffe
  expect_error("UnsupportedType", [&] {
    std::string h = head;
    h.replace(h.find("short"), 5, "bit");
    vpsim::load_volume(t.write("b.vtk", h + std::string(16, '\0')));
  });

  vpsim::RawSpec spec;
  spec.dims = {4, 4, 4};
  spec.type = "uint16";
  spec.files = {t.write("short.raw", std::string(100, '\1')).string()};
  expect_error("TruncatedFile", [&] { vpsim::load_raw(spec); });
  spec.dims = {4, 0, 4};
  expect_error("ImpossibleSize", [&] { vpsim::load_raw(spec); });
  spec.dims = {65536, 65536, 2};
  expect_error("ImpossibleSize", [&] { vpsim::load_raw(spec); });
  spec.dims = {2, 2, 2};
  spec.type = "complex64";
  expect_error("UnsupportedType", [&] { vpsim::load_raw(spec); });
  spec.type = "float32";
  const float nan_data[8] = {0, 1, NAN, 2, 3, 4, 5, 6};
  spec.files = {
      t.write("nan.raw", std::string(reinterpret_cast<const char*>(nan_data), 32)).string()};
  expect_error("NonFiniteValue", [&] { vpsim::load_raw(spec); });
  spec.files = {(t.path() / "missing.raw").string()};
  expect_error("FileNotFound", [&] { vpsim::load_raw(spec); });
  expect_error("FileNotFound", [&] { vpsim::load_volume(t.path() / "missing.nrrd"); });
  expect_error("UnsupportedFormat", [&] { vpsim::load_volume(t.write("x.xyz", "hello")); });
}

TEST(VolumeIo, TruncatedNifti) {
  const fs::path f = data_dir() / "ct_head_pitch" / "CT_pitch.nii.gz";
  VPSIM_REQUIRE_DATA(f);
  TempDir t;
  const std::string bytes = file_bytes(f);
  const fs::path cut = t.write("cut.nii.gz", bytes.substr(0, bytes.size() / 2));
  expect_error("TruncatedFile", [&] { vpsim::load_volume(cut); });
  expect_error("MalformedFile",
               [&] { vpsim::load_volume(t.write("junk.nii", std::string(400, 'x'))); });
}

namespace {

// A minimal single-file NIfTI-1 (348-byte header, empty extension) holding 2x2x2 uint8 0..7.
std::string tiny_nifti(float slope, float inter) {
  std::string h(352, '\0');
  auto put = [&](std::size_t at, auto v) { std::memcpy(&h[at], &v, sizeof v); };
  put(0, int32_t(348));
  const int16_t dim[8] = {3, 2, 2, 2, 1, 1, 1, 1};
  std::memcpy(&h[40], dim, sizeof dim);
  put(70, int16_t(2));  // DT_UINT8
  put(72, int16_t(8));
  const float pixdim[8] = {1, 0.5f, 0.5f, 2, 1, 1, 1, 1};
  std::memcpy(&h[76], pixdim, sizeof pixdim);
  put(108, 352.0f);
  put(112, slope);
  put(116, inter);
  h[123] = 2;  // mm
  std::memcpy(&h[344], "n+1\0", 4);
  for (char c = 0; c < 8; ++c) h += c;
  return h;
}

}  // namespace

TEST(VolumeIo, NiftiScaledValuesAndPixdimFallback) {
  TempDir t;
  const Volume q = vpsim::load_volume(t.write("q.nii", tiny_nifti(0.5f, 1.0f)));
  EXPECT_EQ(q.native_min, 1.0);
  EXPECT_EQ(q.native_max, 4.5);
  EXPECT_EQ(q.word_bits, 16);
  EXPECT_NE(q.mapping.description.find("quantised to 16 bits"), std::string::npos);
  EXPECT_NE(q.mapping.description.find("scl_slope/scl_inter"), std::string::npos);
  for (int i = 0; i < 8; ++i)
    EXPECT_NEAR(q.mapping.to_native(q.words[i]), 1.0 + 0.5 * i, q.mapping.scale / 2);
  EXPECT_DOUBLE_EQ(q.spacing.z, 2.0);
  EXPECT_DOUBLE_EQ(q.correction[0][0], 0.5);
  EXPECT_NE(q.notes.front().find("pixdim"), std::string::npos);

  const Volume s = vpsim::load_volume(t.write("s.nii", tiny_nifti(2.0f, -3.0f)));
  EXPECT_EQ(s.native_min, -3.0);
  EXPECT_EQ(s.native_max, 11.0);
  EXPECT_DOUBLE_EQ(s.mapping.offset, -3.0);  // coded from the smallest value, -3
  EXPECT_EQ(s.words[0], 0);
  EXPECT_DOUBLE_EQ(s.mapping.to_native(s.words[7]), 11.0);
}
