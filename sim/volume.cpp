#include "sim/volume.h"

#include <algorithm>

#include "sim/error.h"

namespace vpsim {

std::array<uint16_t, 2> Volume::code_range() const {
  if (words.empty()) return {0, 0};
  auto [lo, hi] = std::minmax_element(words.begin(), words.end());
  return {*lo, *hi};
}

void Volume::validate() const {
  for (int a = 0; a < 3; ++a)
    if (dims[a] <= 0)
      fail("InvalidVolume", "volume '{}': dimension {} is {} (must be positive)", source, "xyz"[a],
           dims[a]);
  if (word_bits != 8 && word_bits != 16)
    fail("InvalidVolume", "volume '{}': voxel word of {} bits (8 or 16 supported)", source,
         word_bits);
  if (value_bits < 1 || value_bits > word_bits)
    fail("InvalidVolume", "volume '{}': {} value bits in a {}-bit word", source, value_bits,
         word_bits);
  if (words.size() != voxel_count())
    fail("InvalidVolume", "volume '{}': {} voxels stored, dims say {}", source, words.size(),
         voxel_count());
  const uint32_t limit = (1u << value_bits) - 1u;
  uint16_t largest = 0;  // a reduction first (it vectorises), the offending code only if any
  for (uint16_t w : words) largest = std::max(largest, w);
  if (largest > limit)
    for (uint16_t w : words)
      if (w > limit)
        fail("InvalidVolume", "volume '{}': code {} exceeds {} value bits", source, w, value_bits);
  if (!all_finite(correction))
    fail("NonFiniteMatrix", "volume '{}': correction matrix has a non-finite entry", source);
}

}  // namespace vpsim
