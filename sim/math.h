// Double-precision linear algebra used on the host side and by the golden reference (GLM).
// GLM matrices are column-major like OpenGL: m[col][row].
#pragma once

#include <glm/glm.hpp>

#include <array>
#include <cmath>
#include <string>

namespace vpsim {

using dvec3 = glm::dvec3;
using dvec4 = glm::dvec4;
using dmat3 = glm::dmat3;
using dmat4 = glm::dmat4;

// True when every entry is finite.
inline bool all_finite(const dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

// Builds a matrix from 16 numbers given row by row (the way a person writes a matrix).
inline dmat4 mat4_from_rows(const std::array<double, 16>& v) {
  dmat4 m(0.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = v[r * 4 + c];
  return m;
}

// Formats a 4x4 matrix row by row, one row per line, with the given indent.
std::string format_mat4(const dmat4& m, const std::string& indent = "  ");

}  // namespace vpsim
