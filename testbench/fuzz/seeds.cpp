// vpsim-fuzz-seeds OUT_DIR SOURCE_ROOT — writes the fuzz harnesses' seed corpora: small valid
// inputs of every encoding each reader takes, one folder per harness (OUT_DIR/<harness>/),
// plus the project's own scene files (SOURCE_ROOT/testbench/regress/*/scene.yaml) and the
// embedded default scene with its phantom made small. The build runs it; nothing here is a
// checked-in binary.
#include <zlib.h>

#include <gdcmImage.h>
#include <gdcmImageWriter.h>
#include <tiffio.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "testbench/fuzz/sample_files.h"
#include "testbench/scene/scene_file.h"

namespace fs = std::filesystem;

namespace {

fs::path out_root;

void put(const std::string& harness, const std::string& name, const std::string& bytes) {
  const fs::path dir = out_root / harness;
  fs::create_directories(dir);
  std::ofstream f(dir / name, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) {
    std::fprintf(stderr, "fuzz-seeds: cannot write %s\n", (dir / name).c_str());
    std::exit(1);
  }
}

std::string ramp(std::size_t n, int bytes_per_value) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i)
    for (int b = 0; b < bytes_per_value; ++b)
      s += static_cast<char>(b == 0 ? (i * 37) & 0xff : (i >> 3) & 0x0f);
  return s;
}

// zlib (window 15) or gzip (window 31) stream of `data`.
std::string deflate_bytes(const std::string& data, int window_bits) {
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY);
  std::string out(deflateBound(&z, data.size()) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

std::string base64(const std::string& s) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  for (std::size_t i = 0; i < s.size(); i += 3) {
    std::uint32_t v = std::uint32_t(std::uint8_t(s[i])) << 16;
    if (i + 1 < s.size()) v |= std::uint32_t(std::uint8_t(s[i + 1])) << 8;
    if (i + 2 < s.size()) v |= std::uint8_t(s[i + 2]);
    o += t[(v >> 18) & 63];
    o += t[(v >> 12) & 63];
    o += i + 1 < s.size() ? t[(v >> 6) & 63] : '=';
    o += i + 2 < s.size() ? t[v & 63] : '=';
  }
  return o;
}

std::string u32(std::uint32_t v) {
  return std::string(reinterpret_cast<const char*>(&v), 4);
}

void nrrd() {
  const std::string head = "NRRD0004\ndimension: 3\nsizes: 2 3 4\nspacings: 1 1 2\n";
  put("nrrd", "raw_uint8.nrrd", head + "type: uint8\nencoding: raw\n\n" + ramp(24, 1));
  put("nrrd", "gzip_int16.nrrd",
      head + "type: short\nendian: little\nencoding: gzip\n\n" + deflate_bytes(ramp(24, 2), 31));
  put("nrrd", "ascii_float.nrrd",
      head + "type: float\nencoding: ascii\n\n" +
          "0 0.5 1 1.5 2 2.5 3 3.5 4 4.5 5 5.5 6 6.5 7 7.5 8 8.5 9 9.5 10 10.5 11 11.5\n");
  put("nrrd", "space_directions.nrrd",
      "NRRD0005\ntype: uint16\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 2 2\n"
      "space directions: (0.5,0,0) (0,0.5,0) (0,0,2)\nspace origin: (1,2,3)\nendian: big\n"
      "encoding: raw\n\n" +
          ramp(8, 2));
}

std::string nifti_header(std::int16_t datatype, std::int16_t bitpix, float slope, float inter) {
  std::string h(352, '\0');
  auto at = [&](std::size_t o, auto v) { std::memcpy(&h[o], &v, sizeof v); };
  at(0, std::int32_t(348));
  const std::int16_t dim[8] = {3, 2, 2, 2, 1, 1, 1, 1};
  std::memcpy(&h[40], dim, sizeof dim);
  at(70, datatype);
  at(72, bitpix);
  const float pixdim[8] = {1, 0.5f, 0.5f, 2, 1, 1, 1, 1};
  std::memcpy(&h[76], pixdim, sizeof pixdim);
  at(108, 352.0f);
  at(112, slope);
  at(116, inter);
  h[123] = 2;  // mm
  std::memcpy(&h[344], "n+1\0", 4);
  return h;
}

void nifti() {
  put("nifti", "uint8.nii", nifti_header(2, 8, 0, 0) + ramp(8, 1));
  put("nifti", "int16_scaled.nii", nifti_header(4, 16, 2.0f, -3.0f) + ramp(8, 2));
  put("nifti", "float32.nii", nifti_header(16, 32, 0, 0) + std::string(32, '\0'));
}

std::string vti(const std::string& type, const std::string& format, const std::string& body,
                const std::string& extra = "", const std::string& appended = "") {
  return "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
         "byte_order=\"LittleEndian\" header_type=\"UInt32\"" +
         extra +
         ">\n<ImageData WholeExtent=\"0 1 0 2 0 3\" Origin=\"0 0 0\" Spacing=\"1 1 2\">\n"
         "<Piece Extent=\"0 1 0 2 0 3\">\n<PointData Scalars=\"s\">\n<DataArray type=\"" +
         type + "\" Name=\"s\" format=\"" + format + "\"" +
         (format == "appended" ? " offset=\"0\"/>\n" : ">\n" + body + "\n</DataArray>\n") +
         "</PointData>\n</Piece>\n</ImageData>\n" +
         (appended.empty()
              ? ""
              : "<AppendedData encoding=\"raw\">\n_" + appended + "\n</AppendedData>\n") +
         "</VTKFile>\n";
}

void vti_seeds() {
  std::string ascii;
  for (int i = 0; i < 24; ++i) ascii += std::to_string(i * 10) + " ";
  put("vti", "ascii_uint8.vti", vti("UInt8", "ascii", ascii));
  const std::string data = ramp(24, 2);
  put("vti", "binary_uint16.vti", vti("UInt16", "binary", base64(u32(48) + data)));
  const std::string z = deflate_bytes(data, 15);
  const std::string zhead = u32(1) + u32(48) + u32(48) + u32(static_cast<std::uint32_t>(z.size()));
  put("vti", "zlib_binary_uint16.vti",
      vti("UInt16", "binary", base64(zhead) + base64(z), " compressor=\"vtkZLibDataCompressor\""));
  put("vti", "appended_raw_float32.vti",
      vti("Float32", "appended", "", "", u32(96) + std::string(96, '\0')));
}

void vtk() {
  const std::string head =
      "# vtk DataFile Version 3.0\nseed\n%s\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 3 4\n"
      "SPACING 1 1 2\nORIGIN 0 0 0\nPOINT_DATA 24\nSCALARS s %s 1\nLOOKUP_TABLE default\n";
  auto make = [&](const char* enc, const char* type) {
    char b[512];
    std::snprintf(b, sizeof b, head.c_str(), enc, type);
    return std::string(b);
  };
  std::string ascii;
  for (int i = 0; i < 24; ++i) ascii += std::to_string(i) + " ";
  put("vtk", "ascii_uchar.vtk", make("ASCII", "unsigned_char") + ascii + "\n");
  put("vtk", "binary_short.vtk", make("BINARY", "short") + ramp(24, 2));
}

void slc() {
  std::string ok = "11111\n2 2 2 8\n1.0 1.0 1.0\n1 3 0 1\n0 0 X";
  ok += "3 X";
  ok += std::string("\x04\x07\x00", 3);
  put("slc", "rle.slc", ok + "6 X" + std::string("\x84\x01\x02\x03\x04\x00", 6));
  put("slc", "raw.slc", "11111\n2 2 2 8\n0.5 0.5 1.0\n1 2 0 0\n0 0 X" + ramp(8, 1));
}

// A TIFF of `pages` pages of 6 x 5 samples written by libtiff (2 rows per strip).
void tiff(const std::string& name, int pages, uint16_t bits, uint16_t format, uint16_t compression,
          uint16_t predictor, bool big_endian, const char* description) {
  const fs::path dir = out_root / "tiff";
  fs::create_directories(dir);
  const fs::path f = dir / name;
  if (!TIFFIsCODECConfigured(compression)) return;  // this libtiff cannot write it
  TIFF* t = TIFFOpen(f.string().c_str(), big_endian ? "wb" : "wl");
  if (!t) {
    std::fprintf(stderr, "fuzz-seeds: libtiff cannot write %s\n", f.c_str());
    std::exit(1);
  }
  const std::uint32_t w = 6, h = 5;
  for (int page = 0; page < pages; ++page) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, bits);
    TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, format);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_COMPRESSION, compression);
    if (predictor) TIFFSetField(t, TIFFTAG_PREDICTOR, predictor);
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 2u);
    TIFFSetField(t, TIFFTAG_XRESOLUTION, 4.0f);
    TIFFSetField(t, TIFFTAG_YRESOLUTION, 2.0f);
    TIFFSetField(t, TIFFTAG_RESOLUTIONUNIT, RESUNIT_CENTIMETER);
    if (description && page == 0) TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, description);
    const std::string row = ramp(w * h * 8, 1);
    std::vector<std::uint8_t> line(w * bits / 8);
    for (std::uint32_t y = 0; y < h; ++y) {
      for (std::size_t k = 0; k < line.size(); ++k)
        line[k] = std::uint8_t(row[(y * line.size() + k + std::size_t(page) * 7) % row.size()]);
      if (format == SAMPLEFORMAT_IEEEFP)  // finite floats: small integers as float32
        for (std::size_t k = 0; k + 3 < line.size(); k += 4) {
          const float v = float(y * w + k / 4 + std::size_t(page));
          std::memcpy(&line[k], &v, 4);
        }
      TIFFWriteScanline(t, line.data(), y, 0);
    }
    TIFFWriteDirectory(t);
  }
  TIFFClose(t);
}

void tiffs() {
  tiff("uint8.tif", 3, 8, SAMPLEFORMAT_UINT, COMPRESSION_NONE, 0, false, nullptr);
  tiff("uint16_be_lzw_predictor.tif", 2, 16, SAMPLEFORMAT_UINT, COMPRESSION_LZW, 2, true, nullptr);
  tiff("int16_deflate.tif", 2, 16, SAMPLEFORMAT_INT, COMPRESSION_ADOBE_DEFLATE, 0, false, nullptr);
  tiff("float32_packbits.tif", 2, 32, SAMPLEFORMAT_IEEEFP, COMPRESSION_PACKBITS, 0, false, nullptr);
  tiff("uint8_zstd.tif", 2, 8, SAMPLEFORMAT_UINT, COMPRESSION_ZSTD, 0, false, nullptr);
  tiff("uint8_imagej.tif", 3, 8, SAMPLEFORMAT_UINT, COMPRESSION_NONE, 0, false,
       "ImageJ=1.54f\nimages=3\nslices=3\nunit=mm\nspacing=2.5\n");
}

using vpsim::sample_files::npy;  // testbench/fuzz/sample_files.h

void npys() {
  auto dict = [](const char* descr, bool fortran) {
    return std::string("{'descr': '") + descr +
           "', 'fortran_order': " + (fortran ? "True" : "False") + ", 'shape': (4, 3, 2), }";
  };
  put("npy", "uint8.npy", npy(dict("|u1", false), ramp(24, 1), 1));
  put("npy", "uint16_fortran.npy", npy(dict("<u2", true), ramp(24, 2), 1));
  put("npy", "int16_be.npy", npy(dict(">i2", false), ramp(24, 2), 1));
  put("npy", "int8_v2.npy", npy(dict("|i1", false), ramp(24, 1), 2));
  std::string floats;
  for (int i = 0; i < 24; ++i) {
    const float v = float(i) * 0.25f;
    floats.append(reinterpret_cast<const char*>(&v), 4);
  }
  put("npy", "float32_v3.npy", npy(dict("<f4", false), floats, 3));
}

void dicom(const std::string& name, gdcm::PixelFormat::ScalarType type, double slope,
           double intercept) {
  gdcm::ImageWriter w;
  gdcm::Image& img = w.GetImage();
  img.SetNumberOfDimensions(2);
  const unsigned int dims[2] = {4, 3};
  img.SetDimensions(dims);
  img.SetPixelFormat(gdcm::PixelFormat(type));
  img.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  img.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  const double spacing[3] = {0.5, 0.5, 2.0};
  img.SetSpacing(spacing);
  const double origin[3] = {1.0, 2.0, 3.0};
  img.SetOrigin(origin);
  img.SetSlope(slope);
  img.SetIntercept(intercept);
  const std::string px = ramp(12, img.GetPixelFormat().GetPixelSize());
  gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
  pixels.SetByteValue(px.data(), static_cast<std::uint32_t>(px.size()));
  img.SetDataElement(pixels);
  const fs::path dir = out_root / "dicom";
  fs::create_directories(dir);
  w.SetFileName((dir / name).string().c_str());
  if (!w.Write()) {
    std::fprintf(stderr, "fuzz-seeds: GDCM could not write %s\n", name.c_str());
    std::exit(1);
  }
}

void raw() {
  // Spec bytes (see fuzz_raw.cpp): dims 2x3x4, type, header bytes, value bits, mask.
  put("raw", "uint8.bin", std::string("\x01\x02\x03\x00\x00\x00\x01\x00", 8) + ramp(24, 1));
  put("raw", "int16_big_header.bin",
      std::string("\x01\x02\x03\x83\x04\x00\x01\x00", 8) + "HEAD" + ramp(24, 2));
  put("raw", "float32.bin", std::string("\x01\x01\x01\x06\x00\x00\x01\x00", 8) + ramp(8, 4));
}

void scenes(const fs::path& source_root) {
  std::string def = vpsim::default_scene_text();
  const std::string big = "[128, 128, 128]";
  if (const auto p = def.find(big); p != std::string::npos)
    def.replace(p, big.size(), "[16, 16, 16]");
  put("scene", "default_small.yaml", def);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(source_root / "testbench" / "regress", ec)) {
    const fs::path f = e.path() / "scene.yaml";
    if (!fs::is_regular_file(f)) continue;
    std::ifstream in(f, std::ios::binary);
    put("scene", e.path().filename().string() + ".yaml",
        std::string(std::istreambuf_iterator<char>(in), {}));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: vpsim-fuzz-seeds OUT_DIR SOURCE_ROOT\n");
    return 2;
  }
  out_root = argv[1];
  nrrd();
  nifti();
  vti_seeds();
  vtk();
  slc();
  tiffs();
  npys();
  dicom("uint16.dcm", gdcm::PixelFormat::UINT16, 1.0, 0.0);
  dicom("int16_rescaled.dcm", gdcm::PixelFormat::INT16, 1.0, -1024.0);
  dicom("uint8.dcm", gdcm::PixelFormat::UINT8, 1.0, 0.0);
  raw();
  scenes(argv[2]);
  std::printf("fuzz-seeds: corpora written under %s\n", out_root.c_str());
  return 0;
}
