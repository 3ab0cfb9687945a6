// vpsim::Volume — a scalar volume as the host holds it before it is loaded into board memory.
//
// Voxels are kept as the integer codes the chip will see (8- or 16-bit words, x fastest, then
// y, then z), together with the mapping back to the file's native values. Integer files keep
// their values (unsigned types as they are; signed types in offset binary, code = value −
// type minimum, mapping printed); float files are quantised to a named width with the mapping
// printed. Nothing is rescaled silently: `mapping.description` says what was done.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/math.h"

namespace vpsim {

// native value = code * scale + offset
struct ValueMapping {
  double scale = 1.0;
  double offset = 0.0;
  std::string description = "identity";
  double to_native(double code) const { return code * scale + offset; }
};

struct Volume {
  std::array<int, 3> dims{0, 0, 0};  // x, y, z; x fastest in `words`
  int word_bits = 8;                 // 8 or 16: size of a voxel word in memory
  int value_bits = 8;                // significant bits of a code (<= word_bits)
  std::vector<uint16_t> words;       // one code per voxel

  std::string native_type = "uint8";  // type in the file: uint8, int16, float32, ...
  double native_min = 0.0;            // smallest native value present
  double native_max = 0.0;            // largest native value present
  ValueMapping mapping;               // code -> native value

  dvec3 spacing{1.0, 1.0, 1.0};  // object units (mm) per voxel step, from the file
  dmat4 correction{1.0};         // voxel -> object: spacing, origin, shear (gantry tilt)

  // What the reader noticed: gantry tilt, irregular slice spacing, border, etc.
  double gantry_tilt_deg = 0.0;     // 0 when none
  bool irregular_spacing = false;   // slice steps differ (DICOM series)
  std::vector<double> slice_steps;  // measured slice-to-slice steps when known (mm)
  std::vector<std::string> notes;   // human-readable remarks, printed by `vpsim info`
  std::string source;               // file or directory it came from
  std::string format;               // reader that produced it

  std::size_t voxel_count() const { return static_cast<std::size_t>(dims[0]) * dims[1] * dims[2]; }
  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * dims[1] + y) * dims[0] + x;
  }
  uint16_t at(int x, int y, int z) const { return words[index(x, y, z)]; }

  // Smallest and largest code present.
  std::array<uint16_t, 2> code_range() const;

  // Checks internal consistency (dims positive, word size, codes fit value_bits, finite
  // correction matrix); throws vpsim::Error naming the problem.
  void validate() const;
};

}  // namespace vpsim
