// load_volume dispatch, the headerless raw reader and describe_volume.
#include "testbench/volume_io/volume_io.h"

#include <algorithm>
#include <cmath>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

Volume load_volume(const fs::path& file_or_dir, const LoadOptions& options) {
  std::error_code ec;
  if (!fs::exists(file_or_dir, ec))
    fail("FileNotFound", "{}: no such file or directory", file_or_dir.string());
  if (fs::is_directory(file_or_dir, ec)) {
    // TIFF slices when the directory holds *.tif/*.tiff files and no *.dcm; else DICOM.
    if (directory_has_tiff(file_or_dir)) {
      bool dcm = false;
      for (const auto& e : fs::directory_iterator(file_or_dir, ec))
        if (lower(e.path().extension().string()) == ".dcm") dcm = true;
      if (dcm)
        fail("UnsupportedFormat",
             "{}: directory holds both TIFF (*.tif, *.tiff) and DICOM (*.dcm) files; give a "
             "directory of one kind",
             file_or_dir.string());
      return load_tiff(file_or_dir, options);
    }
    return load_dicom_series(file_or_dir, options);
  }
  const std::string name = lower(file_or_dir.filename().string());
  auto ends_with = [&](const std::string& suffix) {
    return name.size() >= suffix.size() &&
           name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends_with(".nrrd") || ends_with(".nhdr")) return load_nrrd(file_or_dir, options);
  if (ends_with(".nii") || ends_with(".nii.gz")) return load_nifti(file_or_dir, options);
  if (ends_with(".dcm")) return load_dicom_series(file_or_dir, options);
  if (ends_with(".vti")) return load_vti(file_or_dir, options);
  if (ends_with(".vtk")) return load_vtk_legacy(file_or_dir, options);
  if (ends_with(".slc")) return load_slc(file_or_dir, options);
  if (ends_with(".tif") || ends_with(".tiff")) return load_tiff(file_or_dir, options);
  if (ends_with(".npy")) return load_npy(file_or_dir, options);
  fail("UnsupportedFormat",
       "{}: unknown volume file extension (expected .nrrd .nhdr .nii .nii.gz .dcm .vti .vtk "
       ".slc .tif .tiff .npy, a directory of DICOM or TIFF slices, or a raw volume described in "
       "the scene)",
       file_or_dir.string());
}

Volume load_raw(const RawSpec& spec, const LoadOptions& options) {
  const std::string source = spec.files.empty() ? std::string("(raw)")
                             : spec.files.size() == 1
                                 ? spec.files.front()
                                 : fmt::format("{} .. {} ({} files)", spec.files.front(),
                                               spec.files.back(), spec.files.size());
  Scalar type;
  if (!parse_scalar(spec.type, type))
    fail("UnsupportedType",
         "{}: raw type '{}' unknown (uint8 int8 uint16 int16 uint32 int32 float32 float64)", source,
         spec.type);
  if (spec.files.empty()) fail("BadArgument", "raw volume: no files given");
  const std::size_t n = checked_voxel_count({spec.dims[0], spec.dims[1], spec.dims[2]}, source);
  for (int a = 0; a < 3; ++a)
    if (!(spec.spacing[a] > 0) || !std::isfinite(spec.spacing[a]))
      fail("BadArgument", "{}: spacing {} is {} (must be positive)", source, "xyz"[a],
           spec.spacing[a]);
  if (spec.value_bits < 0 || spec.value_bits > 16)
    fail("BadArgument", "{}: value_bits {} (0 = derive, else 1..16)", source, spec.value_bits);
  const std::size_t sz = scalar_size(type);
  const std::size_t slice = static_cast<std::size_t>(spec.dims[0]) * spec.dims[1];
  Volume v;
  v.dims = spec.dims;
  v.source = source;
  v.format = fmt::format("raw {} {}-endian{}", spec.type, spec.big_endian ? "big" : "little",
                         spec.files.size() > 1 ? ", one file per slice" : "");
  // header_bytes comes from a scene file: refuse a value whose sum with the data wraps.
  if (spec.header_bytes > (std::size_t(1) << 48))
    fail("BadArgument", "{}: header_bytes {} is impossibly large", source, spec.header_bytes);
  std::vector<uint8_t> data;
  if (spec.files.size() == 1) {
    const std::size_t need = spec.header_bytes + n * sz;
    // The size is checked before the file is read, so nothing is read for a claim it cannot meet.
    std::error_code ec;
    const auto fsize = fs::file_size(spec.files.front(), ec);
    if (!ec && fsize < need)
      fail("TruncatedFile", "{}: {} bytes, need {} ({} header + {} voxels x {} bytes)",
           spec.files.front(), fsize, need, spec.header_bytes, n, sz);
    data = read_file(spec.files.front());
    if (data.size() < need)
      fail("TruncatedFile", "{}: {} bytes, need {} ({} header + {} voxels x {} bytes)",
           spec.files.front(), data.size(), need, spec.header_bytes, n, sz);
    if (data.size() > need)
      v.notes.push_back(fmt::format("{} trailing bytes ignored", data.size() - need));
    data.erase(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(spec.header_bytes));
    data.resize(n * sz);
  } else {
    if (spec.files.size() != static_cast<std::size_t>(spec.dims[2]))
      fail("BadArgument", "{}: {} files for {} slices (give one file, or one per z-slice)", source,
           spec.files.size(), spec.dims[2]);
    data.reserve(n * sz);
    std::size_t trailing = 0;
    for (const auto& f : spec.files) {
      std::vector<uint8_t> d = read_file(f);
      const std::size_t need = spec.header_bytes + slice * sz;
      if (d.size() < need)
        fail("TruncatedFile", "{}: {} bytes, need {} ({} header + {} voxels x {} bytes)", f,
             d.size(), need, spec.header_bytes, slice, sz);
      trailing += d.size() - need;
      data.insert(data.end(), d.begin() + static_cast<std::ptrdiff_t>(spec.header_bytes),
                  d.begin() + static_cast<std::ptrdiff_t>(need));
    }
    if (trailing) v.notes.push_back(fmt::format("{} trailing bytes ignored in total", trailing));
  }
  Samples s;
  s.type = type;
  s.big_endian = spec.big_endian;
  s.data = data.data();
  s.count = n;
  s.mask = spec.mask;
  s.value_bits = spec.value_bits;
  encode_samples(v, s, options);
  if (spec.mask)
    v.notes.push_back(fmt::format("mask 0x{:x} applied to the stored bits", spec.mask));
  v.spacing = spec.spacing;
  v.correction = make_correction({spec.spacing.x, 0, 0}, {0, spec.spacing.y, 0},
                                 {0, 0, spec.spacing.z}, {0, 0, 0});
  v.validate();
  return v;
}

std::string describe_volume(const Volume& v) {
  std::string out;
  auto line = [&](const char* key, const std::string& value) {
    out += fmt::format("{:<14}{}\n", key, value);
  };
  line("source:", v.source);
  line("format:", v.format);
  line("dims:",
       fmt::format("{} x {} x {} ({} voxels)", v.dims[0], v.dims[1], v.dims[2], v.voxel_count()));
  line("native type:", v.native_type);
  line("native range:", fmt::format("{:.9g} .. {:.9g}", v.native_min, v.native_max));
  const auto cr = v.code_range();
  line("codes:", fmt::format("{} .. {} in {}-bit words, {} value bits", cr[0], cr[1], v.word_bits,
                             v.value_bits));
  line("mapping:",
       fmt::format("{} [value = code * {:.9g} {} {:.9g}]", v.mapping.description, v.mapping.scale,
                   v.mapping.offset < 0 ? '-' : '+', std::abs(v.mapping.offset)));
  line("spacing:",
       fmt::format("{:.7g} x {:.7g} x {:.7g} mm", v.spacing.x, v.spacing.y, v.spacing.z));
  out += "correction (voxel -> object, mm):\n";
  out += format_mat4(v.correction, "  ");
  if (v.gantry_tilt_deg != 0.0) line("gantry tilt:", fmt::format("{:.2f} deg", v.gantry_tilt_deg));
  if (v.irregular_spacing && !v.slice_steps.empty()) {
    auto [lo, hi] = std::minmax_element(v.slice_steps.begin(), v.slice_steps.end());
    line("irregular:", fmt::format("slice steps {:.2f}..{:.2f} mm over {} steps", *lo, *hi,
                                   v.slice_steps.size()));
  }
  if (!v.notes.empty()) {
    out += "notes:\n";
    for (const auto& n : v.notes) out += "  - " + n + "\n";
  }
  return out;
}

}  // namespace vpsim
