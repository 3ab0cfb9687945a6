// Volume readers: NRRD, NIfTI-1, DICOM series, headerless raw, VTK XML ImageData (.vti),
// legacy VTK STRUCTURED_POINTS (.vtk), VolVis SLC, TIFF stacks and NumPy .npy. Each produces a
// vpsim::Volume holding the codes the chip sees plus the mapping back to the file's values and the
// voxel -> object Correction matrix (see sim/volume.h and docs/volumes.md).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/math.h"
#include "sim/volume.h"

namespace vpsim {

// A headerless raw volume, described in a scene file.
struct RawSpec {
  std::array<int, 3> dims{0, 0, 0};
  std::string type;  // uint8 int8 uint16 int16 uint32 int32 float32 float64
  bool big_endian = false;
  std::size_t header_bytes = 0;  // skipped at the start of each file
  dvec3 spacing{1.0, 1.0, 1.0};
  std::vector<std::string> files;  // one file holding all slices, or one file per z-slice in order
  int value_bits = 0;              // 0 = derive (e.g. 12 when a 16-bit file only holds 0..4095)
  uint32_t mask = 0;               // 0 = none; otherwise code = value & mask (e.g. 0x7fff)
};

struct LoadOptions {
  int float_bits = 16;  // width a float (or scaled non-integer) volume is quantised to (8..16)
};

// Reads a volume file, or a directory holding a DICOM series or TIFF slices (*.tif, *.tiff),
// choosing the reader by extension: .nrrd .nhdr .nii .nii.gz .dcm .vti .vtk .slc .tif .tiff
// .npy. Throws vpsim::Error.
Volume load_volume(const std::filesystem::path& file_or_dir, const LoadOptions& options = {});

// Reads a headerless raw volume. Throws vpsim::Error.
Volume load_raw(const RawSpec& spec, const LoadOptions& options = {});

// The text `vpsim info` prints: source, format, dims, types, ranges, mapping, spacing,
// Correction matrix, gantry tilt, irregular spacing and notes.
std::string describe_volume(const Volume& volume);

// Individual readers (load_volume dispatches to these).
Volume load_nrrd(const std::filesystem::path& file, const LoadOptions& options = {});
Volume load_nifti(const std::filesystem::path& file, const LoadOptions& options = {});
Volume load_dicom_series(const std::filesystem::path& dir_or_file, const LoadOptions& options = {});
Volume load_vti(const std::filesystem::path& file, const LoadOptions& options = {});
Volume load_vtk_legacy(const std::filesystem::path& file, const LoadOptions& options = {});
Volume load_slc(const std::filesystem::path& file, const LoadOptions& options = {});
// A multi-page TIFF file (one page per z-slice) or a directory of single-page TIFF slices.
Volume load_tiff(const std::filesystem::path& file_or_dir, const LoadOptions& options = {});
Volume load_npy(const std::filesystem::path& file, const LoadOptions& options = {});

}  // namespace vpsim
