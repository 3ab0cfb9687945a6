// NIfTI-1 reader (.nii, .nii.gz) through niftilib: sform when sform_code > 0, else qform when
// qform_code > 0, else pixdim; scl_slope / scl_inter applied.
#include <nifti1_io.h>
#include <zlib.h>

#include <array>
#include <cmath>
#include <cstring>
#include <memory>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

const char* xform_name(int code) {
  switch (code) {
    case NIFTI_XFORM_SCANNER_ANAT:
      return "scanner anatomical";
    case NIFTI_XFORM_ALIGNED_ANAT:
      return "aligned anatomical";
    case NIFTI_XFORM_TALAIRACH:
      return "Talairach";
    case NIFTI_XFORM_MNI_152:
      return "MNI-152";
    default:
      return "unknown";
  }
}

dmat4 to_dmat4(const mat44& m) {
  dmat4 out(1.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[c][r] = static_cast<double>(m.m[r][c]);
  return out;
}

dmat4 uniform_scale(double k) {
  dmat4 m(1.0);
  for (int a = 0; a < 3; ++a) m[a][a] = k;
  return m;
}

// niftilib accepts a short or cut-off gzip stream without complaint: check the image file
// holds the whole voxel block first.
void check_data_present(const nifti_image& nim, const std::string& source) {
  const std::string iname = nim.iname ? nim.iname : source;
  if (nim.iname_offset < 0)
    fail("MalformedFile", "{}: vox_offset {} is negative", source, nim.iname_offset);
  if (nim.nbyper <= 0 || nim.nvox == 0)
    fail("MalformedFile", "{}: {} voxels of {} bytes", source, nim.nvox, nim.nbyper);
  const std::size_t need =
      static_cast<std::size_t>(nim.iname_offset) +
      static_cast<std::size_t>(nim.nvox) * static_cast<std::size_t>(nim.nbyper);
  const std::string low = lower(iname);
  if (low.size() > 3 && low.compare(low.size() - 3, 3, ".gz") == 0) {
    gzFile g = gzopen(iname.c_str(), "rb");
    if (!g) fail("FileNotFound", "{}: cannot open", iname);
    std::vector<char> chunk(1 << 20);
    std::size_t total = 0;
    int got = 0;
    // Stops once `need` bytes are there: a gzip bomb after the voxels is not inflated.
    while (total < need && (got = gzread(g, chunk.data(), static_cast<unsigned>(chunk.size()))) > 0)
      total += static_cast<std::size_t>(got);
    int err = Z_OK;
    const char* m = gzerror(g, &err);
    const std::string msg = m ? m : "error";  // owned by g: copy before closing
    gzclose(g);
    if (got < 0 || err != Z_OK)
      fail(total < need ? "TruncatedFile" : "MalformedFile",
           "{}: gzip stream is damaged after {} bytes ({}); {} needed", iname, total, msg, need);
    if (total < need)
      fail("TruncatedFile", "{}: {} bytes after decompression, need {}", iname, total, need);
  } else {
    std::error_code ec;
    const auto size = std::filesystem::file_size(iname, ec);
    if (ec) fail("FileNotFound", "{}: cannot read the image file", iname);
    if (size < need) fail("TruncatedFile", "{}: {} bytes, need {}", iname, size, need);
  }
}

// Fields read from the header as stored, before niftilib: it replaces non-finite pixdims by 0
// and negative ones by their magnitude, and sizes its extension buffers from vox_offset
// (gzread reads plain files as well).
struct StoredHeader {
  std::array<float, 3> pixdim{};
  float vox_offset = 0;
  bool single_file = false;  // magic "n+1": data (and extensions) in this file
};

StoredHeader stored_header(const std::string& source) {
  gzFile g = gzopen(source.c_str(), "rb");
  if (!g) fail("FileNotFound", "{}: cannot open", source);
  unsigned char h[348];
  const int got = gzread(g, h, sizeof h);
  gzclose(g);
  if (got != int(sizeof h)) fail("TruncatedFile", "{}: header shorter than 348 bytes", source);
  int32_t size;
  std::memcpy(&size, h, 4);
  const bool swap = size != 348;
  auto f32 = [&](std::size_t at) {
    uint32_t w;
    std::memcpy(&w, h + at, 4);
    if (swap) w = __builtin_bswap32(w);
    float f;
    std::memcpy(&f, &w, 4);
    return f;
  };
  StoredHeader out;
  for (int a = 0; a < 3; ++a) out.pixdim[a] = f32(80 + 4 * a);
  out.vox_offset = f32(108);
  out.single_file = std::memcmp(h + 344, "n+1", 4) == 0;
  return out;
}

}  // namespace

Volume load_nifti(const fs::path& file, const LoadOptions& options) {
  const std::string source = file.string();
  std::error_code ec;
  if (!fs::exists(file, ec)) fail("FileNotFound", "{}: no such file", source);
  const StoredHeader stored = stored_header(source);
  const std::array<float, 3>& pixdim = stored.pixdim;
  if (stored.single_file) {
    // The data starts at vox_offset inside this file: an offset the file cannot reach is
    // refused before niftilib sizes its extension buffers from it.
    std::error_code fec;
    const auto fsize = fs::file_size(file, fec);
    const std::string low = lower(source);
    const bool gz = low.size() > 3 && low.compare(low.size() - 3, 3, ".gz") == 0;
    const double reach = fec ? 0.0 : double(gz ? max_inflated_size(fsize) : fsize);
    if (!std::isfinite(stored.vox_offset) || stored.vox_offset < 0 ||
        double(stored.vox_offset) > reach)
      fail("MalformedFile", "{}: vox_offset {} is outside the {}-byte file{}", source,
           stored.vox_offset, fsize, gz ? " (inflated at most 1032:1)" : "");
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(pixdim[a]))
      fail("MalformedFile", "{}: pixdim[{}] is {} (must be finite)", source, a + 1, pixdim[a]);
  nifti_set_debug_level(0);
  std::unique_ptr<nifti_image, void (*)(nifti_image*)> nim(nifti_image_read(source.c_str(), 0),
                                                           nifti_image_free);
  if (!nim) fail("MalformedFile", "{}: not a readable NIfTI-1 header", source);
  for (int k = 4; k <= nim->dim[0] && k <= 7; ++k)
    if (nim->dim[k] > 1)
      fail("UnsupportedFormat", "{}: {}-D image (dim[{}] = {}); only 3-D volumes are supported",
           source, nim->dim[0], k, nim->dim[k]);
  const std::array<long long, 3> d{nim->nx, nim->ny, nim->dim[0] >= 3 ? nim->nz : 1};
  const std::size_t n = checked_voxel_count(d, source);
  Scalar type;
  switch (nim->datatype) {
    case DT_UINT8:
      type = Scalar::u8;
      break;
    case DT_INT8:
      type = Scalar::i8;
      break;
    case DT_UINT16:
      type = Scalar::u16;
      break;
    case DT_INT16:
      type = Scalar::i16;
      break;
    case DT_UINT32:
      type = Scalar::u32;
      break;
    case DT_INT32:
      type = Scalar::i32;
      break;
    case DT_FLOAT32:
      type = Scalar::f32;
      break;
    case DT_FLOAT64:
      type = Scalar::f64;
      break;
    default:
      fail("UnsupportedType", "{}: NIfTI datatype {} ({}) not supported", source, nim->datatype,
           nifti_datatype_string(nim->datatype));
  }
  check_data_present(*nim, source);
  if (nifti_image_load(nim.get()) != 0 || !nim->data)
    fail("TruncatedFile", "{}: voxel data could not be read (truncated or corrupt)", source);

  Volume v;
  v.source = source;
  v.format = nim->nifti_type == NIFTI_FTYPE_ANALYZE ? "ANALYZE 7.5" : "NIfTI-1";
  v.dims = {int(d[0]), int(d[1]), int(d[2])};
  Samples s;
  s.type = type;
  s.big_endian = false;  // niftilib swaps to host order
  s.data = static_cast<const uint8_t*>(nim->data);
  s.count = n;
  if (nim->scl_slope != 0.0f && std::isfinite(nim->scl_slope) && std::isfinite(nim->scl_inter)) {
    s.slope = nim->scl_slope;
    s.inter = nim->scl_inter;
    s.scale_source = "scl_slope/scl_inter";
  }
  encode_samples(v, s, options);

  if (nim->sform_code > 0) {
    v.correction = to_dmat4(nim->sto_xyz);
    v.notes.push_back(fmt::format("voxel -> object from the sform (code {}, {})", nim->sform_code,
                                  xform_name(nim->sform_code)));
  } else if (nim->qform_code > 0) {
    v.correction = to_dmat4(nim->qto_xyz);
    v.notes.push_back(fmt::format("voxel -> object from the qform (code {}, {})", nim->qform_code,
                                  xform_name(nim->qform_code)));
  } else {
    dvec3 sp;
    for (int a = 0; a < 3; ++a) {
      const double p = pixdim[a];
      if (!std::isfinite(p) || p < 0)
        fail("MalformedFile", "{}: pixdim[{}] is {} (must be positive and finite)", source, a + 1,
             p);
      if (p == 0) v.notes.push_back(fmt::format("pixdim[{}] is 0: spacing 1 assumed", a + 1));
      sp[a] = p > 0 ? p : 1.0;
    }
    v.correction = make_correction({sp.x, 0, 0}, {0, sp.y, 0}, {0, 0, sp.z}, {0, 0, 0});
    v.notes.push_back("no sform or qform: voxel -> object from pixdim only");
  }
  for (int a = 0; a < 3; ++a) v.spacing[a] = glm::length(dvec3(v.correction[a]));
  if (nim->xyz_units == NIFTI_UNITS_METER) {
    v.notes.push_back("xyz units are metres: converted to mm");
    v.correction = uniform_scale(1000.0) * v.correction;
    v.spacing *= 1000.0;
  } else if (nim->xyz_units == NIFTI_UNITS_MICRON) {
    v.notes.push_back("xyz units are microns: converted to mm");
    v.correction = uniform_scale(0.001) * v.correction;
    v.spacing *= 0.001;
  }
  v.validate();
  return v;
}

}  // namespace vpsim
