#include "sim/math.h"

#include <fmt/format.h>

namespace vpsim {

std::string format_mat4(const dmat4& m, const std::string& indent) {
  std::string out;
  for (int r = 0; r < 4; ++r) {
    out += indent + "[";
    for (int c = 0; c < 4; ++c) out += fmt::format("{}{:12.6g}", c ? " " : "", m[c][r]);
    out += "]\n";
  }
  return out;
}

}  // namespace vpsim
