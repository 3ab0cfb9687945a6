// PositionDda — the sampleStepper's fixed-point position and depth registers (Fig. 6).
//
// The host rounds each R⁻¹ increment (dx_v/dx_s, dx_v/dy_s, dx_v/dz_s, ... , dz_v/dz_s) and
// each origin once to F fraction bits (round half even: error ≤ 2^-(F+1) each). The stepper
// only adds, exactly, so the position after stepping (x_s, y_s, z_s) times is
//   x_v = X⁰ + z_s·Δz + y_s·Δy + x_s·Δx       (all codes, exact integer arithmetic)
// and its distance to the exact position is at most (1 + x_s + y_s + z_s) · 2^-(F+1):
// 2048 slices, 4096 rows and 4096 columns at F = 20 give ≤ 0.0049 voxel (≤ 1/16 needs
// F ≥ 14). The same holds for depth with its own F (depth_frac).
#pragma once

#include <cmath>
#include <cstdint>

namespace vpsim::pipelines {

// Host rounding of a register value to f fraction bits (round half even).
inline int64_t register_code(double x, int f) {
  return static_cast<int64_t>(std::nearbyint(std::ldexp(x, f)));
}

struct DdaAxis {
  int64_t origin = 0, dx = 0, dy = 0, dz = 0;  // codes, F fraction bits

  static DdaAxis make(double origin, double dx, double dy, double dz, int f) {
    return {register_code(origin, f), register_code(dx, f), register_code(dy, f),
            register_code(dz, f)};
  }
  int64_t at(int64_t xs, int64_t ys, int64_t zs) const {
    return origin + zs * dz + ys * dy + xs * dx;
  }
};

// Drift bound after (xs, ys, zs) steps, in units of the coordinate.
inline double dda_drift_bound(int64_t xs, int64_t ys, int64_t zs, int f) {
  return static_cast<double>(1 + xs + ys + zs) * std::ldexp(1.0, -(f + 1));
}

}  // namespace vpsim::pipelines
