// Transfer functions: piecewise-linear control points sampled into a VLI lookup table
// (256 or 4096 entries; 8-bit R, G, B as round(255·c), 12-bit alpha as round(4095·α)),
// or a table read from a text file.
#pragma once

#include <filesystem>
#include <vector>

#include "sim/scene.h"

namespace vpsim {

struct ControlPoint {
  double x;           // position in [0, 1] over the table (field value as a fraction)
  double r, g, b, a;  // each in [0, 1]
};

// Entry i samples the curve at x = i / (size − 1); outside the points the end values hold.
// Points must be sorted by x and lie in [0,1]; colours and alpha in [0,1].
ClassTable build_table(const std::vector<ControlPoint>& points, int size,
                       const std::string& where = "transfer function");

// Text table: one entry per line "r g b a" (r,g,b 0..255, a 0..4095); '#' starts a comment;
// exactly 256 or 4096 entries.
ClassTable read_table_file(const std::filesystem::path& file);

}  // namespace vpsim
