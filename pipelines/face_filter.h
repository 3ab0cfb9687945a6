// Face filter (VLI sample filter "front or back facing") — the sign of the dot product of the
// sample's gradient with the ray direction, both in one voxel frame as the chip holds them: the
// interpolated differences D (row 10 of docs/datapath.md, S with interp_extra_frac fraction
// bits, the shading field's V(u+1) - V(u-1) or forward difference along each unpermuted axis,
// in permuted order) and the ray (rx, ry, rz): the DDA's per-slice increments (dxz, dyz, dzz,
// S44.position_frac; z_s grows away from the viewer), dzz negated when z_v is flipped
// (DatapathSetup::face_passes). s = D·r, exact in 128 bits (|D| < 2^36, |r| < 2^44).
// Front: s > 0 (the value grows away from the viewer: the surface of a denser region is seen
// from outside); back: s < 0; s = 0 (a zero gradient, or one across the ray) passes neither.
// The dot product of a gradient (covariant) with a direction (contravariant) is the same in
// every linear frame, so this is the world-space test the golden makes (docs/datapath.md,
// "Face filter").
#pragma once

#include <cstdint>

#include "sim/scene.h"

namespace vpsim::pipelines {

inline bool face_passes(FaceFilter f, const std::int32_t* d, std::int64_t rx, std::int64_t ry,
                        std::int64_t rz) {
  if (f == FaceFilter::Off) return true;
  const __int128 s = static_cast<__int128>(d[0]) * rx + static_cast<__int128>(d[1]) * ry +
                     static_cast<__int128>(d[2]) * rz;
  return f == FaceFilter::Front ? s > 0 : s < 0;
}

}  // namespace vpsim::pipelines
