// Image comparison: error metrics, heat-ramp error image, readable report.
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "sim/error.h"
#include "testbench/image_io/image_check.h"
#include "testbench/image_io/image_io.h"

namespace vpsim {
namespace {

// |a − b| with equal values (also equal infinities) and NaN pairs at 0, one NaN at +inf.
double abs_diff(double a, double b) {
  if (a == b) return 0;
  const bool na = std::isnan(a), nb = std::isnan(b);
  if (na && nb) return 0;
  if (na || nb) return std::numeric_limits<double>::infinity();
  return std::fabs(a - b);
}

void check_pair(const Image& a, const Image& b) {
  image_io_detail::check_buffers(a, "ImageSizeMismatch", "image A");
  image_io_detail::check_buffers(b, "ImageSizeMismatch", "image B");
  if (a.width != b.width || a.height != b.height)
    fail("ImageSizeMismatch", "image sizes differ: A is {}x{}, B is {}x{}", a.width, a.height,
         b.width, b.height);
}

bool both_have_depth(const Image& a, const Image& b) {
  return !a.depth.empty() && !b.depth.empty();
}

}  // namespace

// ---- Metrics -----------------------------------------------------------------------------

CompareResult compare_images(const Image& a, const Image& b, double pixel_threshold) {
  check_pair(a, b);
  CompareResult r;
  r.width = a.width;
  r.height = a.height;
  r.pixels = static_cast<std::size_t>(a.width) * a.height;
  r.pixel_threshold = pixel_threshold;
  r.depth_compared = both_have_depth(a, b);

  double sum_abs = 0, sum_sq = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      bool differs = false;
      for (int c = 0; c < 4; ++c) {
        const double d = abs_diff(a.channel(x, y, c), b.channel(x, y, c));
        sum_abs += d;
        sum_sq += d * d;
        differs = differs || d > pixel_threshold;
        r.channel_max_abs[c] = std::max(r.channel_max_abs[c], d);
        if (d > r.max_abs) {
          r.max_abs = d;
          r.max_x = x;
          r.max_y = y;
          r.max_channel = c;
        }
      }
      if (differs) ++r.differing_pixels;
      if (r.depth_compared) {
        const std::size_t p = a.pixel(x, y);
        r.max_abs_depth = std::max(r.max_abs_depth, abs_diff(a.depth[p], b.depth[p]));
      }
    }
  }
  const double values = 4.0 * static_cast<double>(r.pixels);
  if (values > 0) {
    r.mae = sum_abs / values;
    r.rmse = std::sqrt(sum_sq / values);
  }
  r.psnr = r.rmse == 0 ? std::numeric_limits<double>::infinity() : -20.0 * std::log10(r.rmse);
  return r;
}

// ---- Error image -------------------------------------------------------------------------

Image error_image(const Image& a, const Image& b, double gain) {
  check_pair(a, b);
  Image e(a.width, a.height);
  const bool depth = both_have_depth(a, b);
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      double m = 0;
      for (int c = 0; c < 4; ++c) m = std::max(m, abs_diff(a.channel(x, y, c), b.channel(x, y, c)));
      // NaN-safe clamp of gain × max |Δ| into [0, 1].
      const double g = gain * m;
      const double t = g > 0 ? std::min(1.0, g) : 0.0;
      e.channel(x, y, 0) = std::clamp(3.0 * t, 0.0, 1.0);
      e.channel(x, y, 1) = std::clamp(3.0 * t - 1.0, 0.0, 1.0);
      e.channel(x, y, 2) = std::clamp(3.0 * t - 2.0, 0.0, 1.0);
      e.channel(x, y, 3) = 1.0;
      const std::size_t p = e.pixel(x, y);
      e.depth[p] = depth ? abs_diff(a.depth[p], b.depth[p]) : 0.0;
    }
  }
  e.metadata["vpsim.error.gain"] = fmt::format("{}", gain);
  e.metadata["vpsim.error.mapping"] = "t=min(1,gain*max|dRGBA|): black>red>yellow>white; Z=|dZ|";
  return e;
}

// ---- Report ------------------------------------------------------------------------------

std::string format_compare(const CompareResult& r) {
  static constexpr const char* kNames = "RGBA";
  std::string s;
  s += fmt::format("size              {}x{} ({} pixels)\n", r.width, r.height, r.pixels);
  s += fmt::format("MAE               {:.6g}\n", r.mae);
  s += fmt::format("RMSE              {:.6g}\n", r.rmse);
  if (std::isinf(r.psnr))
    s += "PSNR              inf\n";
  else
    s += fmt::format("PSNR              {:.2f} dB\n", r.psnr);
  if (r.max_channel >= 0)
    s += fmt::format("max |d| RGBA      {:.6g} at ({}, {}) channel {}\n", r.max_abs, r.max_x,
                     r.max_y, kNames[r.max_channel]);
  else
    s += fmt::format("max |d| RGBA      0\n");
  s += fmt::format("max |d| per chan  R {:.6g}  G {:.6g}  B {:.6g}  A {:.6g}\n",
                   r.channel_max_abs[0], r.channel_max_abs[1], r.channel_max_abs[2],
                   r.channel_max_abs[3]);
  if (r.depth_compared)
    s += fmt::format("max |d| depth     {:.6g}\n", r.max_abs_depth);
  else
    s += "max |d| depth     (not compared: depth missing)\n";
  const double share =
      r.pixels > 0 ? 100.0 * static_cast<double>(r.differing_pixels) / r.pixels : 0.0;
  s += fmt::format("differing pixels  {} ({:.4g}%) with any |d| > {:.6g}\n", r.differing_pixels,
                   share, r.pixel_threshold);
  return s;
}

}  // namespace vpsim
