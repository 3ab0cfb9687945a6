// PixelFormat — how the pixel writer stores a pixel in the image buffers of board memory, and
// how the host reads it back (VLI: 32- or 64-bit colour pixels of up to four fields, 24-bit
// depth in 32-bit words; buffers of 2x2 stamps).
//
//   output_bits 8        32-bit pixel: R bits 0-7, G 8-15, B 16-23, A 24-31
//   output_bits 12, 16   64-bit pixel: R bits 0-15, G 16-31, B 32-47, A 48-63 (codes as they are)
//   sum-and-count        64-bit pixel: the alpha sum in bits 0-31, the sample count in 32-63
//                        (sum_bits and count_bits at most 32)
//   depth                32-bit word, the depth_bits code in its low bits
// Little-endian: byte 0 of a pixel holds bits 0-7. A stamp holds its four pixels in the order
// (0,0), (1,0), (0,1), (1,1). Pixels of a stamp beyond the image's right or bottom edge are
// written as zero and ignored by the read-back.
#pragma once

#include <cstdint>
#include <cstring>

#include "pipelines/datapath.h"
#include "sim/error.h"

namespace vpsim::sequencer {

struct PixelFormat {
  int bytes = 4;   // 4 or 8
  int fields = 4;  // channels stored
  int bits = 8;    // bits per field
  static PixelFormat of(const pipelines::DatapathConfig& dp, bool sum_and_count) {
    PixelFormat f;
    if (dp.exact_output)
      fail("BadDatapath",
           "exact_output has no image-buffer format: the chip writes output codes "
           "(exact_output is an attribution switch of the functional tier)");
    if (sum_and_count) {
      if (dp.sum_bits > 32 || dp.count_bits > 32)
        fail("BadDatapath",
             "sum_bits {} / count_bits {}: the chip's 64-bit sum-and-count pixel holds a 32-bit "
             "sum and a 32-bit count",
             dp.sum_bits, dp.count_bits);
      f.bytes = 8, f.fields = 2, f.bits = 32;
    } else if (dp.output_bits > 8) {
      f.bytes = 8, f.fields = 4, f.bits = 16;
    }
    return f;
  }
  void pack(const std::uint64_t code[4], std::uint8_t* out) const {
    std::uint64_t v = 0;
    for (int k = 0; k < fields; ++k) v |= code[k] << (k * bits);
    for (int b = 0; b < bytes; ++b) out[b] = static_cast<std::uint8_t>(v >> (8 * b));
  }
  void unpack(const std::uint8_t* in, std::uint64_t code[4]) const {
    std::uint64_t v = 0;
    for (int b = 0; b < bytes; ++b) v |= std::uint64_t(in[b]) << (8 * b);
    const std::uint64_t mask = bits == 64 ? ~0ull : (std::uint64_t{1} << bits) - 1;
    for (int k = 0; k < 4; ++k) code[k] = k < fields ? (v >> (k * bits)) & mask : 0;
  }
};

inline void pack_depth(std::uint32_t code, std::uint8_t* out) {
  for (int b = 0; b < 4; ++b) out[b] = static_cast<std::uint8_t>(code >> (8 * b));
}
inline std::uint32_t unpack_depth(const std::uint8_t* in, int depth_bits) {
  std::uint32_t v = 0;
  for (int b = 0; b < 4; ++b) v |= std::uint32_t(in[b]) << (8 * b);
  return v & ((std::uint32_t{1} << depth_bits) - 1);
}

}  // namespace vpsim::sequencer
