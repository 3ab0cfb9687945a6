// FunctionalPayload: the functional datapath driven sample by sample (the cycle model's
// payload) gives render_functional's digest for any traversal that keeps each ray's samples
// in slice order — whole frame or section by section.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

Scene payload_scene(const std::string& extra) {
  const std::string text = R"(name: payload
volume:
  phantom: {kind: shepp-logan, size: [40, 36, 32], bits: 8}
camera: {image: [56, 48], azimuth: 37, elevation: -21, zoom: 1.1}
classification:
  table:
    size: 4096
    points: [[0, 0, 0, 0, 0], [0.2, 0.3, 0.5, 1.0, 0.1], [1.0, 1.0, 0.9, 0.5, 0.8]]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
)" + extra;
  return parse_scene(text, "<payload test>", ".");
}

// Drives the payload over sections of `tile` × `tile` rays, slice by slice inside each.
uint64_t drive(const Scene& s, int tile) {
  FunctionalPayload pay(s, pipelines::DatapathConfig{});
  const int w = s.camera.width, h = s.camera.height, n = pay.slices();
  const bool btf = s.blend.mode == BlendMode::BackToFront;
  std::vector<char> done(static_cast<std::size_t>(w) * h, 0);
  for (int y0 = 0; y0 < h; y0 += tile)
    for (int x0 = 0; x0 < w; x0 += tile) {
      const int x1 = std::min(w, x0 + tile) - 1, y1 = std::min(h, y0 + tile) - 1;
      pay.begin_section(x0, y0, x1, y1);
      for (int k = 0; k < n; ++k) {
        const int zs = btf ? n - 1 - k : k;
        pay.prepare_slice(zs);
        for (int ys = y0; ys <= y1; ++ys)
          for (int xs = x0; xs <= x1; ++xs) {
            char& d = done[static_cast<std::size_t>(ys) * w + xs];
            if (d || !pay.inside(xs, ys, zs)) continue;
            if (pay.sample(xs, ys, zs)) d = 1;
          }
      }
    }
  return pay.result().digest;
}

TEST(FunctionalPayload, SameDigestAsTheRendererForAnySectioning) {
  for (const char* extra :
       {"blend: {mode: front_to_back}\n",
        "blend: {mode: front_to_back}\nearly_ray_termination: {enabled: true, threshold: 0.6}\n",
        "blend: {mode: back_to_front}\n"}) {
    const std::string e = extra;
    const Scene s = payload_scene(e);
    const uint64_t want = render_functional(s, pipelines::DatapathConfig{}).digest;
    for (int tile : {1000, 16, 7}) EXPECT_EQ(drive(s, tile), want) << e << " tile " << tile;
  }
  Scene cf = payload_scene(
      "blend: {mode: mip}\nz_sampling: 2.5\ncrop: {lo: [3, 2, 4], hi: [30, 30, 25]}\n");
  cf.classification.order = ClassifyOrder::ClassifyFirst;
  EXPECT_EQ(drive(cf, 9), render_functional(cf, pipelines::DatapathConfig{}).digest);
}

}  // namespace
}  // namespace vpsim
