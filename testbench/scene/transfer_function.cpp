#include "testbench/scene/transfer_function.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "sim/error.h"

namespace vpsim {

ClassTable build_table(const std::vector<ControlPoint>& points, int size,
                       const std::string& where) {
  if (size != 256 && size != 4096)
    fail("BadValue", "{}: table size {} (VLI tables have 256 or 4096 entries)", where, size);
  if (points.empty()) fail("BadValue", "{}: no control points", where);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    for (double c : {p.x, p.r, p.g, p.b, p.a})
      if (!(c >= 0.0 && c <= 1.0))
        fail("BadValue", "{}: control point {} has a value {} outside [0, 1]", where, i, c);
    if (i > 0 && p.x < points[i - 1].x)
      fail("BadValue", "{}: control points must be sorted by position (point {})", where, i);
  }
  ClassTable t;
  t.entries.resize(size);
  for (int i = 0; i < size; ++i) {
    const double x = static_cast<double>(i) / (size - 1);
    ControlPoint c = points.front();
    if (x >= points.back().x) {
      c = points.back();
    } else if (x > points.front().x) {
      std::size_t k = 1;
      while (points[k].x < x) ++k;  // points[k-1].x <= x <= points[k].x
      const auto& p0 = points[k - 1];
      const auto& p1 = points[k];
      const double f = p1.x > p0.x ? (x - p0.x) / (p1.x - p0.x) : 1.0;
      c = {x, p0.r + f * (p1.r - p0.r), p0.g + f * (p1.g - p0.g), p0.b + f * (p1.b - p0.b),
           p0.a + f * (p1.a - p0.a)};
    }
    t.entries[i] = {static_cast<uint8_t>(std::lround(255.0 * c.r)),
                    static_cast<uint8_t>(std::lround(255.0 * c.g)),
                    static_cast<uint8_t>(std::lround(255.0 * c.b)),
                    static_cast<uint16_t>(std::lround(4095.0 * c.a))};
  }
  return t;
}

ClassTable read_table_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) fail("MissingFile", "cannot open table file '{}'", file.string());
  ClassTable t;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ls(line);
    long r, g, b, a;
    if (!(ls >> r)) continue;  // blank line
    if (!(ls >> g >> b >> a))
      fail("MalformedFile", "{}:{}: expected 'r g b a'", file.string(), lineno);
    std::string extra;
    if (ls >> extra) fail("MalformedFile", "{}:{}: extra text '{}'", file.string(), lineno, extra);
    if (r < 0 || r > 255 || g < 0 || g > 255 || b < 0 || b > 255 || a < 0 || a > 4095)
      fail("MalformedFile", "{}:{}: entry out of range (r,g,b 0..255, a 0..4095)", file.string(),
           lineno);
    t.entries.push_back({static_cast<uint8_t>(r), static_cast<uint8_t>(g), static_cast<uint8_t>(b),
                         static_cast<uint16_t>(a)});
  }
  if (t.size() != 256 && t.size() != 4096)
    fail("MalformedFile", "{}: {} entries (a table has 256 or 4096)", file.string(), t.size());
  return t;
}

}  // namespace vpsim
