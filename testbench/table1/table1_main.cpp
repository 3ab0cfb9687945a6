// vpsim-table1: the interpolation multiplications per colour component per sample of the
// paper's Table 1 (shear-image order 4, shear-warp 3, full image order 7), counted by the
// instrumented renderers as they render each scene (docs/exploration.md, "Table 1"):
//
//   shear-image order  the cycle-accurate chip's own units: chip.zinterp.lerps (z, per
//                      channel and footprint cell) + chip.sample_stepper.lerps (x-y bilinear)
//   shear-warp         render_shear_warp (VP500-like, bilinear in the voxel slice)
//   full image order   render_raycast_counting_lerps (trilinear per sample)
//
// Per component per sample = lerps / channels / samples. --sweep adds how the shear-image
// figure moves with image size, z sampling and view angle on the first scene.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "sequencer/chip.h"
#include "sim/error.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

struct ChipCount {
  double per_sample = 0.0, z = 0.0, xy = 0.0;  // multiplies per component per sample
  std::uint64_t samples = 0, z_positions = 0;  // processed samples, z-interpolated cells
};

ChipCount count_chip(const Scene& s) {
  sequencer::Chip chip(s, sequencer::ChipConfig{}, pipelines::DatapathConfig{});
  chip.run();
  const auto& st = chip.stats();
  auto v = [&](const char* n) { return double(st.value(chip.frame_stats(), n)); };
  const double zl = v("chip.zinterp.lerps"), xyl = v("chip.sample_stepper.lerps");
  ChipCount c;
  c.samples = std::uint64_t(v("chip.samples.processed"));
  c.z_positions = std::uint64_t(v("chip.zinterp.voxels"));
  c.per_sample = st.formula_value(chip.frame_stats(), "chip.interp_multiplies_per_sample");
  // The two parts, in the proportion of their counters (both count every channel).
  c.z = zl + xyl > 0 ? c.per_sample * zl / (zl + xyl) : 0.0;
  c.xy = c.per_sample - c.z;
  return c;
}

double per_sample(const GoldenStats& g) {
  return double(g.lerps) / double(g.lerp_channels) / double(g.samples);
}

void table(const std::vector<std::string>& files, const std::vector<std::string>& p) {
  // Every scene is read before the first line is printed: a bad one prints no table.
  std::vector<Scene> scenes;
  for (const std::string& f : files) scenes.push_back(f == "default" ? default_scene(p) : load_scene(f, p));
  std::printf("| scene | method (counted by) | samples | multiplies per component per sample | paper |\n");
  std::printf("|---|---|---|---|---|\n");
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string& f = files[i];
    const Scene& s = scenes[i];
    const ChipCount c = count_chip(s);
    std::printf("| %s | shear-image order (chip: z-interpolator + sample stepper, z sampling %g) "
                "| %llu | %.4f (z %.4f + x-y %.4f) | 4 |\n",
                s.name.c_str(), s.z_sampling, static_cast<unsigned long long>(c.samples),
                c.per_sample, c.z, c.xy);
    // Shear-warp samples on the voxel slices: the scene at z sampling 1.
    std::vector<std::string> p1 = p;
    p1.push_back("z_sampling=1");
    const Scene s1 = f == "default" ? default_scene(p1) : load_scene(f, p1);
    ShearWarpStats sw;
    render_shear_warp(s1, &sw);
    std::printf("| %s | shear-warp (render_shear_warp, VP500-like, z sampling 1) | %llu | %.4f "
                "| 3 |\n",
                s.name.c_str(), static_cast<unsigned long long>(sw.golden.samples),
                per_sample(sw.golden));
    GoldenStats rc;
    render_raycast_counting_lerps(s, &rc);
    std::printf("| %s | full image order (render_raycast_counting_lerps, trilinear, z sampling "
                "%g) | %llu | %.4f | 7 |\n",
                s.name.c_str(), s.z_sampling, static_cast<unsigned long long>(rc.samples),
                per_sample(rc));
  }
}

void sweep(const std::string& file, const std::vector<std::string>& p) {
  auto scene = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), p.begin(), p.end());
    return file == "default" ? default_scene(extra) : load_scene(file, extra);
  };
  const Scene base = scene({});
  std::printf("\nShear-image order on %s (chip counters): multiplies per component per sample "
              "(z-interpolated cells per sample in brackets)\n\n",
              base.name.c_str());
  const double zs[] = {0.5, 1.0, 1.3, 1.5, 2.0};
  std::printf("| image |");
  for (double z : zs) std::printf(" z_sampling %g |", z);
  std::printf("\n|---|");
  for (std::size_t i = 0; i < std::size(zs); ++i) std::printf("---|");
  std::printf("\n");
  const int w0 = base.camera.width;
  for (int w : {w0 / 2, (3 * w0) / 4, w0, (3 * w0) / 2}) {
    std::printf("| %d² |", w);
    for (double z : zs) {
      try {
        const ChipCount c = count_chip(scene({fmt::format("camera.image=[{},{}]", w, w),
                                              fmt::format("z_sampling={}", z)}));
        std::printf(" %.3f (%.3f) |", c.per_sample, double(c.z_positions) / double(c.samples));
      } catch (const Error& e) {
        std::printf(" refused [%s] |", e.code().c_str());
      }
    }
    std::printf("\n");
  }
  std::printf("\nAgainst the view's azimuth (elevation 0, z_sampling 1.5, %d²)\n\n", w0);
  std::printf("| azimuth | multiplies per component per sample | z | x-y |\n|---|---|---|---|\n");
  for (int az : {0, 15, 30, 45}) {
    const ChipCount c = count_chip(
        scene({fmt::format("camera.azimuth={}", az), "camera.elevation=0", "z_sampling=1.5"}));
    std::printf("| %d° | %.3f | %.3f | %.3f |\n", az, c.per_sample, c.z, c.xy);
  }
}

}  // namespace
}  // namespace vpsim

int main(int argc, char** argv) {
  CLI::App app{"Table 1 of the paper: interpolation multiplies per component per sample, counted"};
  std::vector<std::string> files{"default"};
  std::vector<std::string> overrides;
  bool do_sweep = false;
  app.add_option("scenes", files, "scene files (default: the embedded default scene)");
  app.add_option("-p", overrides, "scene override key=value (repeatable)");
  app.add_flag("--sweep", do_sweep,
               "also the shear-image figure against image size, z sampling and azimuth on "
               "the first scene");
  CLI11_PARSE(app, argc, argv);
  try {
    vpsim::table(files, overrides);
    if (do_sweep) vpsim::sweep(files.front(), overrides);
  } catch (const vpsim::Error& e) {
    std::fprintf(stderr, "vpsim-table1: error [%s]: %s\n", e.code().c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vpsim-table1: error [Internal]: %s\n", e.what());
    return 1;
  }
  return 0;
}
