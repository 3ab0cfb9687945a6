// vpsim::Image — a rendered frame as the testbench handles it.
//
// RGBA in double (the golden renders in double; fixed-point tiers convert their output
// pixels exactly) plus one depth value per pixel. Pixel (x, y) is at image-space (x_i, y_i)
// with y_i = 0 at the bottom (OpenGL window convention); files are written top row first.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace vpsim {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<double> rgba;   // 4 per pixel, row y_i = 0 first
  std::vector<double> depth;  // 1 per pixel, in the viewport depth range
  // The depth buffers D0, D1 after the frame when the scene writes them (Scene::depth;
  // 1 per pixel, depth in [0, 1]; empty = not written).
  std::vector<double> depth_written[2];
  std::map<std::string, std::string> metadata;

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(4u * w * h, 0.0), depth(1u * w * h, 1.0) {}

  std::size_t pixel(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
  double& channel(int x, int y, int c) { return rgba[4 * pixel(x, y) + c]; }
  double channel(int x, int y, int c) const { return rgba[4 * pixel(x, y) + c]; }
};

}  // namespace vpsim
