// The exact axis view of the crop, blend-mode and face-filter tests: a 32³ phantom seen along an
// axis, one sample per voxel, pixel centres on voxel centres and half-voxels, so every sample
// position is exact in the DDA registers (exact_registers asserts it) and both bit-true tiers
// interpolate, classify and filter the values the golden does: a hard decision (a filter, the
// last sample, a face) cannot differ between them (docs/datapath.md, "Crop and cut planes").
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pipelines/dda.h"
#include "sequencer/host/datapath_setup.h"
#include "sim/scene.h"

namespace vpsim::test {

inline std::vector<std::string> exact_view(const std::vector<std::string>& more) {
  std::vector<std::string> o = {"volume.phantom.size=[32,32,32]",
                                "camera.image=[48,48]",
                                "early_ray_termination.enabled=false",
                                "camera.azimuth=0",
                                "camera.elevation=0",
                                "camera.extent=24"};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

// Whether every DDA register of the scene's view holds its double exactly.
inline ::testing::AssertionResult exact_registers(const Scene& s) {
  const sequencer::DatapathSetup d = sequencer::make_datapath_setup(s, {});
  const ViewSetup& v = d.view;
  for (double x : {v.origin_xv, v.origin_yv, v.origin_zv, v.dxv_xs, v.dxv_ys, v.dxv_zs, v.dyv_xs,
                   v.dyv_ys, v.dyv_zs, v.dzv_zs})
    if (std::ldexp(double(pipelines::register_code(x, d.pf)), -d.pf) != x)
      return ::testing::AssertionFailure() << "a DDA register rounds " << x;
  return ::testing::AssertionSuccess();
}

}  // namespace vpsim::test
