// Error of a functional image against a reference, and per-stage attribution.
#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/error.h"
#include "testbench/functional/functional.h"

namespace vpsim {

using pipelines::DatapathConfig;

ErrorStats compare_images(const Image& test, const Image& ref, int bits, bool sum_and_count,
                          Image* error_image, double gain) {
  if (test.width != ref.width || test.height != ref.height)
    fail("SizeMismatch", "compare: {}x{} against {}x{}", test.width, test.height, ref.width,
         ref.height);
  ErrorStats e;
  e.lsb = sum_and_count ? 4095.0 : static_cast<double>((int64_t{1} << bits) - 1);
  double sum = 0.0, sum2 = 0.0;
  const std::size_t n = static_cast<std::size_t>(test.width) * test.height;
  if (error_image) *error_image = Image(test.width, test.height);
  for (std::size_t i = 0; i < n; ++i) {
    double pm = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double scale = (sum_and_count && k == 1) ? 1.0 : e.lsb;
      const double d = std::abs(test.rgba[4 * i + k] - ref.rgba[4 * i + k]) * scale;
      sum += d;
      sum2 += d * d;
      pm = std::max(pm, d);
      if (d > e.max_lsb) {
        e.max_lsb = d;
        e.max_x = static_cast<int>(i % test.width);
        e.max_y = static_cast<int>(i / test.width);
        e.max_channel = k;
      }
    }
    if (error_image) {
      const double g = std::min(1.0, pm * gain / e.lsb);
      for (int k = 0; k < 3; ++k) error_image->rgba[4 * i + k] = g;
      error_image->rgba[4 * i + 3] = 1.0;
      error_image->depth[i] = std::abs(test.depth[i] - ref.depth[i]);
    }
  }
  const double count = 4.0 * static_cast<double>(n);
  e.mae = n ? sum / count : 0.0;
  e.rmse = n ? std::sqrt(sum2 / count) : 0.0;
  const double peak = e.lsb;
  e.psnr =
      e.rmse > 0.0 ? 20.0 * std::log10(peak / e.rmse) : std::numeric_limits<double>::infinity();
  return e;
}

std::vector<std::string> attribution_stages() {
  return {"positions", "interpolation", "classification", "opacity", "shading", "colour", "output"};
}

DatapathConfig exact_stage(const DatapathConfig& base, const std::string& stage) {
  DatapathConfig c = base;
  if (stage == "positions") {
    c.position_frac = 40;
    c.depth_frac = 40;
  } else if (stage == "interpolation") {
    c.weight_bits = std::min(24, c.position_frac);
    c.interp_extra_frac = 12;
  } else if (stage == "classification") {
    c.exact_classification = true;
  } else if (stage == "opacity") {
    c.exact_opacity = true;
  } else if (stage == "shading") {
    c.exact_shading = true;
  } else if (stage == "colour") {
    c.color_frac = 30;
  } else if (stage == "output") {
    c.exact_output = true;
  } else {
    fail("BadStage", "unknown datapath stage '{}'", stage);
  }
  return c;
}

namespace {

const char* stage_description(const std::string& s) {
  if (s == "positions") return "DDA positions and depth with 40 fraction bits";
  if (s == "interpolation") return "weights at position precision, 12 extra value bits";
  if (s == "classification") return "table as piecewise-linear function of the exact value";
  if (s == "opacity") return "1-(1-a)^e in double instead of the table";
  if (s == "shading") return "Phong in double at the normal of the fixed gradient";
  if (s == "colour") return "colour, alpha and accumulators with 30 fraction bits";
  if (s == "output") return "output pixels unrounded";
  return "";
}

}  // namespace

std::vector<StageShare> attribute_error(const Scene& scene, const DatapathConfig& base,
                                        const Image& reference, const ErrorStats& full) {
  std::vector<StageShare> out;
  const bool sum = scene.blend.mode == BlendMode::SumAndCount;
  for (const std::string& s : attribution_stages()) {
    const FunctionalResult r = render_functional(scene, exact_stage(base, s));
    StageShare sh;
    sh.stage = s;
    sh.description = stage_description(s);
    sh.error = compare_images(r.image, reference, base.output_bits, sum);
    const double f2 = full.rmse * full.rmse;
    sh.share = f2 > 0.0 ? (f2 - sh.error.rmse * sh.error.rmse) / f2 : 0.0;
    out.push_back(sh);
  }
  return out;
}

}  // namespace vpsim
