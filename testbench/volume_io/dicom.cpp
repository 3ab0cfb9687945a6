// DICOM series reader (a directory of slice files, or one file) through GDCM: sorts slices by
// ImagePositionPatient projected on the slice normal, applies RescaleSlope/Intercept, puts
// gantry tilt (stacking direction not along the normal) into the Correction matrix as a shear,
// and reports irregular slice spacing.
#include <gdcmAttribute.h>
#include <gdcmImageReader.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

struct Slice {
  fs::path file;
  dvec3 position{0.0};
  double key = 0.0;  // position projected on the normal
  double slope = 1.0, inter = 0.0;
  std::vector<char> pixels;
};

bool has_dicm_magic(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char buf[132];
  if (!in.read(buf, 132)) return false;
  return std::memcmp(buf + 128, "DICM", 4) == 0;
}

std::vector<fs::path> series_files(const fs::path& dir) {
  std::vector<fs::path> dcm, other;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = lower(e.path().extension().string());
    if (ext == ".dcm")
      dcm.push_back(e.path());
    else if (e.path().filename().string()[0] != '.' && has_dicm_magic(e.path()))
      other.push_back(e.path());
  }
  if (ec) fail("ReadError", "{}: cannot list the directory ({})", dir.string(), ec.message());
  std::vector<fs::path> out = dcm.empty() ? other : dcm;
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

Volume load_dicom_series(const fs::path& dir_or_file, const LoadOptions& options) {
  const std::string source = dir_or_file.string();
  std::error_code ec;
  if (!fs::exists(dir_or_file, ec)) fail("FileNotFound", "{}: no such file or directory", source);
  const bool is_dir = fs::is_directory(dir_or_file, ec);
  const std::vector<fs::path> files =
      is_dir ? series_files(dir_or_file) : std::vector<fs::path>{dir_or_file};
  if (files.empty())
    fail("UnsupportedFormat", "{}: directory holds no DICOM files (*.dcm)", source);

  std::vector<Slice> slices;
  slices.reserve(files.size());
  std::array<unsigned, 2> dims{0, 0};
  dvec3 row(0.0), col(0.0);
  double sx = 1, sy = 1, sz = 1;
  gdcm::PixelFormat pf;
  std::string series_uid;
  double tilt_tag = 0.0;
  bool have_tilt_tag = false;
  for (const auto& f : files) {
    // GDCM trusts lengths and tags it should not (it aborts or overreads on some malformed
    // files): the stream is checked first, and GDCM reads the checked bytes.
    const std::vector<uint8_t> bytes = read_file(f);
    const DicomStreamInfo info = check_dicom_stream(bytes, f.string());
    std::istringstream stream(std::string(bytes.begin(), bytes.end()));
    gdcm::ImageReader reader;
    reader.SetStream(stream);
    if (!reader.Read()) fail("MalformedFile", "{}: not a readable DICOM image", f.string());
    const gdcm::Image& img = reader.GetImage();
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    const unsigned* d = img.GetDimensions();
    if (d[0] != info.columns || d[1] != info.rows)
      fail("MalformedFile", "{}: GDCM sees {}x{} pixels, the Rows/Columns tags say {}x{}",
           f.string(), d[0], d[1], info.columns, info.rows);
    if (img.GetBufferLength() != info.pixel_bytes)
      fail("MalformedFile", "{}: GDCM would decode {} pixel bytes, PixelData holds {}", f.string(),
           img.GetBufferLength(), info.pixel_bytes);
    if (img.GetNumberOfDimensions() == 3 && d[2] > 1)
      fail("UnsupportedFormat", "{}: multi-frame image ({} frames) not supported", f.string(),
           d[2]);
    const gdcm::PixelFormat p = img.GetPixelFormat();
    if (p.GetSamplesPerPixel() != 1)
      fail("UnsupportedFormat", "{}: {} samples per pixel (only greyscale is supported)",
           f.string(), p.GetSamplesPerPixel());
    const double* dc = img.GetDirectionCosines();
    const dvec3 r(dc[0], dc[1], dc[2]), c(dc[3], dc[4], dc[5]);
    const double* sp = img.GetSpacing();
    const double* o = img.GetOrigin();
    for (int k = 0; k < 6; ++k)
      if (!std::isfinite(dc[k]))
        fail("MalformedFile", "{}: ImageOrientationPatient has the non-finite entry {}", f.string(),
             dc[k]);
    const double nlen = glm::length(glm::cross(r, c));
    if (!(nlen > 1e-6) || !std::isfinite(nlen))
      fail("MalformedFile", "{}: ImageOrientationPatient row and column are parallel or zero",
           f.string());
    for (int k = 0; k < 2; ++k)
      if (!(sp[k] > 0) || !std::isfinite(sp[k]))
        fail("MalformedFile", "{}: PixelSpacing {} is {} (must be positive and finite)", f.string(),
             k, sp[k]);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(o[k]))
        fail("MalformedFile", "{}: ImagePositionPatient has the non-finite entry {}", f.string(),
             o[k]);
    if (!std::isfinite(img.GetSlope()) || !std::isfinite(img.GetIntercept()))
      fail("MalformedFile", "{}: RescaleSlope {} / RescaleIntercept {} are not finite", f.string(),
           img.GetSlope(), img.GetIntercept());
    std::string uid;
    if (ds.FindDataElement(gdcm::Tag(0x0020, 0x000e))) {
      gdcm::Attribute<0x0020, 0x000e> a;
      a.SetFromDataSet(ds);
      uid = trim(std::string(a.GetValue()));
    }
    if (slices.empty()) {
      dims = {d[0], d[1]};
      row = r;
      col = c;
      sx = sp[0];
      sy = sp[1];
      sz = sp[2];
      pf = p;
      series_uid = uid;
      if (ds.FindDataElement(gdcm::Tag(0x0018, 0x1120))) {
        gdcm::Attribute<0x0018, 0x1120> a;
        a.SetFromDataSet(ds);
        tilt_tag = a.GetValue();
        have_tilt_tag = true;
      }
    } else {
      if (d[0] != dims[0] || d[1] != dims[1])
        fail("InconsistentSeries", "{}: {}x{} pixels, the series has {}x{}", f.string(), d[0], d[1],
             dims[0], dims[1]);
      if (glm::length(r - row) > 1e-4 || glm::length(c - col) > 1e-4)
        fail("InconsistentSeries", "{}: ImageOrientationPatient differs from the series",
             f.string());
      if (std::abs(sp[0] - sx) > 1e-6 || std::abs(sp[1] - sy) > 1e-6)
        fail("InconsistentSeries", "{}: PixelSpacing differs from the series", f.string());
      if (p.GetScalarType() != pf.GetScalarType())
        fail("InconsistentSeries", "{}: pixel type {} differs from the series ({})", f.string(),
             p.GetScalarTypeAsString(), pf.GetScalarTypeAsString());
      if (uid != series_uid)
        fail("MultipleSeries",
             "{}: SeriesInstanceUID '{}' differs from '{}' (one series per "
             "directory)",
             f.string(), uid, series_uid);
    }
    Slice s;
    s.file = f;
    s.position = dvec3(o[0], o[1], o[2]);
    s.slope = img.GetSlope();
    s.inter = img.GetIntercept();
    s.pixels.resize(img.GetBufferLength());
    if (!img.GetBuffer(s.pixels.data()))
      fail("MalformedFile", "{}: pixel data could not be decoded", f.string());
    slices.push_back(std::move(s));
  }

  Scalar type;
  switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8:
      type = Scalar::u8;
      break;
    case gdcm::PixelFormat::INT8:
      type = Scalar::i8;
      break;
    case gdcm::PixelFormat::UINT12:
    case gdcm::PixelFormat::UINT16:
      type = Scalar::u16;
      break;
    case gdcm::PixelFormat::INT12:
    case gdcm::PixelFormat::INT16:
      type = Scalar::i16;
      break;
    case gdcm::PixelFormat::UINT32:
      type = Scalar::u32;
      break;
    case gdcm::PixelFormat::INT32:
      type = Scalar::i32;
      break;
    case gdcm::PixelFormat::FLOAT32:
      type = Scalar::f32;
      break;
    case gdcm::PixelFormat::FLOAT64:
      type = Scalar::f64;
      break;
    default:
      fail("UnsupportedType", "{}: DICOM pixel type {} not supported", source,
           pf.GetScalarTypeAsString());
  }

  // Sort by position along the slice normal (row x col).
  const dvec3 normal = glm::normalize(glm::cross(row, col));
  for (auto& s : slices) s.key = glm::dot(s.position, normal);
  std::stable_sort(slices.begin(), slices.end(),
                   [](const Slice& a, const Slice& b) { return a.key < b.key; });
  for (std::size_t k = 1; k < slices.size(); ++k)
    if (std::abs(slices[k].key - slices[k - 1].key) < 1e-4)
      fail("InconsistentSeries", "{} and {}: two slices at the same position",
           slices[k - 1].file.string(), slices[k].file.string());

  const std::size_t nz = slices.size();
  const std::size_t n = checked_voxel_count({dims[0], dims[1], (long long)nz}, source);
  const std::size_t slice_voxels = std::size_t(dims[0]) * dims[1];
  const std::size_t slice_bytes = slice_voxels * scalar_size(type);
  std::vector<uint8_t> data(n * scalar_size(type));
  for (std::size_t k = 0; k < nz; ++k) {
    if (slices[k].pixels.size() != slice_bytes)
      fail(slices[k].pixels.size() < slice_bytes ? "TruncatedFile" : "MalformedFile",
           "{}: {} pixel bytes, need {}", slices[k].file.string(), slices[k].pixels.size(),
           slice_bytes);
    std::memcpy(data.data() + k * slice_bytes, slices[k].pixels.data(), slice_bytes);
    std::vector<char>().swap(slices[k].pixels);
  }

  Volume v;
  v.source = source;
  v.format = fmt::format("DICOM series ({} files)", nz);
  v.dims = {int(dims[0]), int(dims[1]), int(nz)};
  Samples s;
  s.type = type;
  s.data = data.data();
  s.count = n;
  s.scale_source = "RescaleSlope/RescaleIntercept";
  bool same_rescale = true;
  for (const auto& sl : slices)
    if (sl.slope != slices[0].slope || sl.inter != slices[0].inter) same_rescale = false;
  if (same_rescale) {
    s.slope = slices[0].slope;
    s.inter = slices[0].inter;
  } else {
    for (const auto& sl : slices) s.per_slice.emplace_back(sl.slope, sl.inter);
    s.slice_voxels = slice_voxels;
  }
  if (pf.GetBitsStored() < pf.GetBitsAllocated() && pf.GetPixelRepresentation() == 0 &&
      pf.GetBitsStored() < 32)
    s.mask = (1u << pf.GetBitsStored()) - 1u;
  encode_samples(v, s, options);

  // Geometry: x along the row direction, y along the column direction, z the mean stacking
  // vector (first to last slice position over nz - 1 steps).
  const bool sz_ok = sz > 0 && std::isfinite(sz);
  dvec3 stack = normal * (sz_ok ? sz : 1.0);
  if (nz > 1) {
    stack = (slices.back().position - slices.front().position) / double(nz - 1);
    for (std::size_t k = 1; k < nz; ++k)
      v.slice_steps.push_back(glm::length(slices[k].position - slices[k - 1].position));
    std::vector<double> sorted = v.slice_steps;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted.size() % 2
                              ? sorted[sorted.size() / 2]
                              : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
    const double lo = sorted.front(), hi = sorted.back();
    const double tol = std::max(0.01, 0.01 * median);
    v.spacing = dvec3(sx, sy, median);
    if (hi - lo > tol) {
      v.irregular_spacing = true;
      v.notes.push_back(fmt::format(
          "irregular slice spacing: steps {:.2f}..{:.2f} mm (median {:.4g} mm); the correction "
          "uses the mean step {:.4g} mm, slices are not resampled",
          lo, hi, median, glm::length(stack)));
    }
    const double cosang = std::clamp(glm::dot(stack, normal) / glm::length(stack), -1.0, 1.0);
    const double tilt = std::acos(std::abs(cosang)) * 180.0 / M_PI;
    if (tilt > 0.01) {
      v.gantry_tilt_deg = tilt;
      v.notes.push_back(fmt::format(
          "gantry tilt {:.2f} deg: stacking direction is not the slice normal; the shear is in "
          "the correction matrix{}",
          tilt,
          have_tilt_tag ? fmt::format(" (GantryDetectorTilt tag {:g} deg)", tilt_tag)
                        : std::string()));
    }
  } else {
    v.spacing = dvec3(sx, sy, sz_ok ? sz : 1.0);
    v.notes.push_back("single slice: z step taken from the slice spacing/thickness");
  }
  v.correction = make_correction(row * sx, col * sy, stack, slices.front().position);
  v.notes.push_back("object space: DICOM patient coordinates (LPS, mm)");
  if (!same_rescale) v.notes.push_back("RescaleSlope/Intercept differ between slices");
  v.validate();
  return v;
}

}  // namespace vpsim
