#include "pipelines/compositor.h"

#include <algorithm>
#include <cmath>

namespace vpsim::pipelines {

CompositorConfig CompositorConfig::make(const Scene& s, const DatapathConfig& c) {
  CompositorConfig k;
  k.mode = s.blend.mode;
  k.weighted = s.blend.opacity_weighted;
  k.ext = s.blend.extremum_channel;
  k.ert = s.ert.enabled && s.blend.mode == BlendMode::FrontToBack;
  k.ert_bits = c.ert_threshold_bits;
  k.ert_code = static_cast<int64_t>(
      std::nearbyint(std::clamp(s.ert.threshold, 0.0, 1.0) * ((1 << c.ert_threshold_bits) - 1)));
  k.depth_mode = s.depth_output;
  k.f = c.color_frac;
  k.depth_frac = c.depth_frac;
  k.depth_bits = c.depth_bits;
  k.sum_max = (int64_t{1} << c.sum_bits) - 1;
  k.count_max = (int64_t{1} << c.count_bits) - 1;
  return k;
}

}  // namespace vpsim::pipelines
