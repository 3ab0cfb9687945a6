#include "testbench/scene/camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace vpsim {

Bounds volume_bounds(const std::array<int, 3>& dims, const dmat4& correction) {
  Bounds b;
  dvec3 corners[8];
  for (int i = 0; i < 8; ++i) {
    const dvec4 v((i & 1) ? dims[0] - 1 : 0, (i & 2) ? dims[1] - 1 : 0, (i & 4) ? dims[2] - 1 : 0,
                  1.0);
    corners[i] = dvec3(correction * v);
  }
  dvec3 lo = corners[0], hi = corners[0];
  for (const auto& c : corners) {
    lo = glm::min(lo, c);
    hi = glm::max(hi, c);
  }
  b.center = 0.5 * (lo + hi);
  b.radius = 0.0;
  for (const auto& c : corners) b.radius = std::max(b.radius, glm::length(c - b.center));
  if (b.radius <= 0.0) b.radius = 1.0;
  return b;
}

dmat4 orbit_model(const OrbitView& o, const Bounds& b) {
  const double d2r = M_PI / 180.0;
  dmat4 m = glm::rotate(dmat4(1.0), o.roll_deg * d2r, dvec3(0, 0, 1));
  m = glm::rotate(m, o.elevation_deg * d2r, dvec3(1, 0, 0));
  m = glm::rotate(m, o.azimuth_deg * d2r, dvec3(0, 1, 0));
  return glm::translate(m, -b.center);
}

dmat4 ortho_projection(double extent, int width, int height, double radius, double distance) {
  const double aspect = static_cast<double>(width) / height;
  const double hw = extent * std::max(1.0, aspect);
  const double hh = extent * std::max(1.0, 1.0 / aspect);
  // Eye looks down -z; near/far are distances along -z and bracket the bounding sphere.
  return glm::ortho(-hw, hw, -hh, hh, distance - radius, distance + radius);
}

dmat4 viewport_matrix(int width, int height, double depth_near, double depth_far) {
  dmat4 vp(1.0);
  vp[0][0] = width / 2.0;
  vp[3][0] = width / 2.0 - 0.5;
  vp[1][1] = height / 2.0;
  vp[3][1] = height / 2.0 - 0.5;
  vp[2][2] = (depth_far - depth_near) / 2.0;
  vp[3][2] = (depth_far + depth_near) / 2.0;
  return vp;
}

}  // namespace vpsim
