// Camera helpers: build M, V, P and VP from orbit angles, look-at, zoom and image size.
//
// Conventions (docs/scene.md): object space = Correction · voxel; parallel projection;
// the Viewport maps NDC [-1,1] onto [-0.5, w-0.5] × [-0.5, h-0.5] so pixel centres lie on
// integer image coordinates (sample space x_s = x_i, y_s = y_i), and depth onto the depth range.
#pragma once

#include <array>
#include <optional>

#include "sim/math.h"

namespace vpsim {

struct OrbitView {
  double azimuth_deg = 0.0;    // about world y (vertical), applied first
  double elevation_deg = 0.0;  // about world x
  double roll_deg = 0.0;       // about the viewing axis, applied last
};

struct LookAt {
  dvec3 eye{0, 0, 1};
  dvec3 center{0, 0, 0};
  dvec3 up{0, 1, 0};
};

// Bounding sphere of the volume's voxel-centre box in object space.
struct Bounds {
  dvec3 center{0.0};
  double radius = 1.0;
};
Bounds volume_bounds(const std::array<int, 3>& dims, const dmat4& correction);

// Model matrix that rotates the object about `b.center` and moves that centre to the origin.
dmat4 orbit_model(const OrbitView& o, const Bounds& b);

// Orthographic projection whose smaller image side spans 2·extent object units, with near/far
// covering the bounding sphere at eye-space distance `distance` (0 for an orbit view).
dmat4 ortho_projection(double extent, int width, int height, double radius, double distance);

// Viewport with pixel centres at integer coordinates, depth range [near, far].
dmat4 viewport_matrix(int width, int height, double depth_near, double depth_far);

}  // namespace vpsim
