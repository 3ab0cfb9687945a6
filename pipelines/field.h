// FieldExtractor and GradientEstimator — the first two units of the voxel path.
//
// FieldExtractor: port in = one voxel word (8 or 16 bits); out = the 16-bit internal value of
// one field. The field is `bits` (4..16) bits at bit `position`; an unsigned-fraction field
// (value code / (2^n - 1)) is widened by repeating its bits from the top or narrowed by
// rounding (VLI rule, pipelines/datapath.h ufrac_to_16), so the internal value V means
// V / 65535; an unsigned-integer field is zero-extended (V means V). Combinational.
//
// GradientEstimator: central difference of the internal values of the two neighbours along
// one axis, D = V(u + 1) - V(u - 1), a signed 17-bit exact difference (the factor 1/2 and the
// value scale 1/65535 are folded into the gradient-correction matrix); neighbours outside the
// volume are clamped to the edge (D = V(1) - V(0) at the lower border).
#pragma once

#include <cstdint>

#include "pipelines/datapath.h"

namespace vpsim::pipelines {

struct FieldExtractor {
  int position = 0;
  int bits = 8;
  bool fraction = true;

  uint32_t operator()(uint32_t word) const {
    const uint32_t code = (word >> position) & ((1u << bits) - 1u);
    return fraction ? ufrac_to_16(code, bits) : code;
  }
};

// D = up - down, both 16-bit internal values: signed 17 bits, exact.
inline int32_t central_difference(uint32_t up, uint32_t down) {
  return static_cast<int32_t>(up) - static_cast<int32_t>(down);
}

}  // namespace vpsim::pipelines
