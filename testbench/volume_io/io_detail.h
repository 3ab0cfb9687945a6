// Internals shared by the volume readers: scalar types, file reading, decompression, and the
// one place where native samples become chip codes (encode_samples).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "testbench/volume_io/volume_io.h"

namespace vpsim::io {

enum class Scalar { u8, i8, u16, i16, u32, i32, f32, f64 };

// Accepts the canonical names (uint8 int8 uint16 int16 uint32 int32 float32 float64).
bool parse_scalar(const std::string& name, Scalar& out);
std::string scalar_name(Scalar t);
std::size_t scalar_size(Scalar t);
bool scalar_is_float(Scalar t);

// Native samples as stored in a file, plus how to turn them into values.
struct Samples {
  Scalar type = Scalar::u8;
  bool big_endian = false;
  const uint8_t* data = nullptr;  // count * scalar_size(type) bytes
  std::size_t count = 0;
  uint32_t mask = 0;  // integer types: stored bits & mask before anything else (0 = none)
  // value = stored * slope + inter; per_slice (one pair per z-slice) overrides when non-empty.
  double slope = 1.0;
  double inter = 0.0;
  std::vector<std::pair<double, double>> per_slice;
  std::size_t slice_voxels = 0;  // voxels per z-slice, needed with per_slice
  std::string scale_source;      // names the slope/intercept in the mapping description
  int value_bits = 0;            // 0 = derive
};

// Fills words, word_bits, value_bits, native_type, native_min/max and mapping of `v`
// (dims and source must already be set). Throws vpsim::Error.
void encode_samples(Volume& v, const Samples& s, const LoadOptions& options);

// Whole file into memory; FileNotFound / ReadError naming the file.
std::vector<uint8_t> read_file(const std::filesystem::path& file);

// Checks dims are positive and their product is at most 2^31 voxels; returns the product.
std::size_t checked_voxel_count(const std::array<long long, 3>& dims, const std::string& source);

// The most bytes `compressed` bytes of zlib/gzip data can inflate to (see io_common.cpp).
std::size_t max_inflated_size(std::size_t compressed);

// Inflates a zlib or gzip stream (auto-detected) that should hold exactly `expected` bytes.
// An `expected` beyond max_inflated_size(size) is TooLarge before anything is allocated.
std::vector<uint8_t> inflate_exact(const uint8_t* data, std::size_t size, std::size_t expected,
                                   const std::string& source, const std::string& what);

// Voxel -> object matrix from three axis vectors (already scaled by spacing) and an origin.
dmat4 make_correction(const dvec3& ax, const dvec3& ay, const dvec3& az, const dvec3& origin);

// At most `max` characters of s for an error message ("..." appended when cut).
std::string excerpt(const std::string& s, std::size_t max = 40);

std::string lower(std::string s);
std::string trim(const std::string& s);
std::vector<std::string> split_ws(const std::string& s);
// Strict number parsing; false when the whole token is not a number.
bool parse_double(const std::string& s, double& out);
bool parse_ll(const std::string& s, long long& out);

// Parses whitespace-separated text numbers into a buffer of the given scalar type (native
// little-endian layout), for ASCII encodings. Nothing is converted silently: a token that is
// not a number is MalformedFile, a non-integer for an integer type BadValue, a value outside
// the type's range ValueOutOfRange, NaN/infinity NonFiniteValue (each naming the value, its
// index and the type). Text too short for `count` values (each needs at least 2 bytes with
// its separator) is TruncatedFile before anything is allocated.
std::vector<uint8_t> parse_ascii_samples(const char* begin, const char* end, std::size_t count,
                                         Scalar type, const std::string& source);

// True when the directory holds a regular *.tif/*.tiff file (not hidden).
bool directory_has_tiff(const std::filesystem::path& dir);

// What check_dicom_stream found in a DICOM file (top-level data set).
struct DicomStreamInfo {
  std::string transfer_syntax;
  unsigned rows = 0, columns = 0, bits_allocated = 0, bits_stored = 0;
  unsigned samples_per_pixel = 1, pixel_representation = 0;
  bool have_rows = false, have_columns = false, have_pixels = false;
  long long frames = 1;
  uint64_t pixel_length = 0;         // the PixelData element's length (native pixel data)
  std::size_t pixel_bytes = 0;       // Rows x Columns x BitsAllocated/8 (what the reader takes)
  bool no_preamble = false;          // no 128-byte preamble and 'DICM' (ACR-NEMA style)
  const char* compressed = nullptr;  // name of the compressed transfer syntax, else null
  bool encapsulated = false;         // PixelData is encapsulated (items and fragments)
  bool deflated = false;  // deflated data set (walked inflated; offsets are in the inflated set)
  std::size_t fragments = 0, offset_table_entries = 0;
  uint64_t fragment_bytes = 0;
  std::string sop_class;   // SOPClassUID (0008,0016), else MediaStorageSOPClassUID (0002,0002)
  bool non_image = false;  // with allow_non_image: no PixelData, or a DICOMDIR (then unchecked)
};

// Walks a whole DICOM file (preamble, meta group, every element and nested sequence) and checks
// what GDCM would otherwise trust: element lengths within the file, valid VRs, the meta group
// length, a known transfer syntax (uncompressed, deflated, RLE, JPEG, JPEG-LS, JPEG 2000),
// SamplesPerPixel 1, BitsAllocated 8/16/32, one frame, native PixelData length = Rows x Columns x
// BitsAllocated/8; encapsulated PixelData: Basic Offset Table item, fragment items inside the
// file, sequence delimiter. A file without preamble and 'DICM' is walked as a data set from
// byte 0 (implicit VR little endian, or explicit when the first element has a VR).
// TruncatedFile / MalformedFile / UnsupportedFormat naming the element and byte offset.
// With allow_non_image, a well-formed object without PixelData (or a DICOMDIR, SOP class
// 1.2.840.10008.1.3.10) is returned with non_image set instead of refused; its image-pixel
// module is not checked.
DicomStreamInfo check_dicom_stream(const std::vector<uint8_t>& buf, const std::string& source,
                                   bool allow_non_image = false);

// The DICOMDIR (Media Storage Directory) SOP class.
inline constexpr const char* kDicomDirSopClass = "1.2.840.10008.1.3.10";

}  // namespace vpsim::io
