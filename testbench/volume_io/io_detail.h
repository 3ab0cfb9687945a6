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

// Inflates a zlib or gzip stream (auto-detected) that should hold exactly `expected` bytes.
std::vector<uint8_t> inflate_exact(const uint8_t* data, std::size_t size, std::size_t expected,
                                   const std::string& source, const std::string& what);

// Voxel -> object matrix from three axis vectors (already scaled by spacing) and an origin.
dmat4 make_correction(const dvec3& ax, const dvec3& ay, const dvec3& az, const dvec3& origin);

std::string lower(std::string s);
std::string trim(const std::string& s);
std::vector<std::string> split_ws(const std::string& s);
// Strict number parsing; false when the whole token is not a number.
bool parse_double(const std::string& s, double& out);
bool parse_ll(const std::string& s, long long& out);

// Parses whitespace-separated text numbers into a buffer of the given scalar type (native
// little-endian layout), for ASCII encodings. Throws TruncatedFile / MalformedFile.
std::vector<uint8_t> parse_ascii_samples(const char* begin, const char* end, std::size_t count,
                                         Scalar type, const std::string& source);

}  // namespace vpsim::io
