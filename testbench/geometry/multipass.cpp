// The layers of a scene (meshes or EXR files) and the multi-pass sequence of the paper's
// Fig. 10 over them (docs/geometry.md, "Passes").
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "sim/error.h"
#include "testbench/geometry/geometry.h"
#include "testbench/image_io/image_io.h"

namespace vpsim::geometry {

namespace {

// One EXR file as a translucent layer: premultiplied RGBA in [0, 1], Z the window depth
// (Z >= 1: nothing there).
Layer exr_layer(const std::string& file, int w, int h) {
  const Image img = read_exr(file);
  if (img.width != w || img.height != h)
    fail("ImageSizeMismatch", "geometry layer '{}' is {}x{}; the scene's image is {}x{}", file,
         img.width, img.height, w, h);
  Layer l;
  l.width = w;
  l.height = h;
  const std::size_t n = std::size_t(w) * h;
  l.rgba = img.rgba;
  l.depth.resize(n);
  l.codes.resize(n);
  l.covered.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    const int x = int(p % w), y = int(p / w);
    const double z = img.depth[p];
    if (!(z >= 0.0))
      fail("BadValue",
           "geometry layer '{}': pixel ({}, {}) has depth {} (Z must be in [0, 1], 1 = empty)",
           file, x, y, z);
    double a = l.rgba[4 * p + 3];
    for (int c = 0; c < 4; ++c) {
      const double v = l.rgba[4 * p + c];
      if (!(v >= 0.0 && v <= 1.0))
        fail("BadValue", "geometry layer '{}': pixel ({}, {}) channel {} = {} is outside [0, 1]",
             file, x, y, "RGBA"[c], v);
      if (c < 3 && v > a)
        fail("BadValue",
             "geometry layer '{}': pixel ({}, {}) channel {} = {} exceeds alpha {} (colour must "
             "be premultiplied)",
             file, x, y, "RGB"[c], v, a);
    }
    l.covered[p] = z < 1.0;
    l.fragments += l.covered[p];
    l.depth[p] = l.covered[p] ? z : 1.0;
    l.codes[p] = l.covered[p] ? depth_code(z) : kMaxDepthCode;
    if (!l.covered[p] && a != 0.0)
      fail("BadValue", "geometry layer '{}': pixel ({}, {}) is empty (Z = {}) but has alpha {}",
           file, x, y, z, a);
  }
  return l;
}

}  // namespace

Layers scene_layers(const Scene& scene) {
  const Geometry& g = scene.geometry;
  const int w = scene.camera.width, h = scene.camera.height;
  Layers out;
  if (!g.layer_files.empty()) {
    out.opaque.width = w;
    out.opaque.height = h;
    const std::size_t n = std::size_t(w) * h;
    out.opaque.rgba.assign(4 * n, 0.0);
    out.opaque.depth.assign(n, 1.0);
    out.opaque.codes.assign(n, kMaxDepthCode);
    out.opaque.covered.assign(n, 0);
    for (std::size_t k = 0; k < g.layer_files.size(); ++k) {
      Layer l = exr_layer(g.layer_files[k], w, h);
      if (k > 0) {
        const Layer& prev = out.translucent.back();
        for (std::size_t p = 0; p < n; ++p)
          if (l.covered[p] && (!prev.covered[p] || l.depth[p] <= prev.depth[p]))
            fail("BadValue",
                 "geometry layer '{}': pixel ({}, {}) at depth {} is not behind layer {} (depth "
                 "{}); layers are listed front to back",
                 g.layer_files[k], p % w, p / w, l.depth[p], k - 1, prev.depth[p]);
      }
      out.translucent.push_back(std::move(l));
    }
    return out;
  }
  std::vector<Mesh> meshes;
  meshes.reserve(g.meshes.size());
  for (const GeometryMesh& m : g.meshes) meshes.push_back(load_mesh(m.file));
  std::vector<Drawable> ds;
  for (std::size_t i = 0; i < meshes.size(); ++i)
    ds.push_back({&meshes[i], g.meshes[i].model, g.meshes[i].colour, g.meshes[i].opacity});
  return rasterise(scene.camera, ds, g.max_layers);
}

int pass_count(const Layers& layers) {
  return static_cast<int>(layers.translucent.size()) + 1;
}

Scene pass_scene(const Scene& scene, const Layers& layers, int k, const Image* previous) {
  const int n = pass_count(layers) - 1;
  if (k < 0 || k > n) fail("OutOfRange", "pass {} of {} passes", k, n + 1);
  Scene s = scene;
  s.geometry = {};
  DepthBuffers& d = s.depth;
  d = {};
  DepthBuffer& near = d.buffer[0];
  DepthBuffer& far = d.buffer[1];
  if (k > 0) {
    near.test = DepthTest::Greater;
    near.codes = layers.translucent[k - 1].codes;
  }
  const Layer* back = k < n ? &layers.translucent[k] : layers.has_opaque ? &layers.opaque : nullptr;
  if (back) {
    far.test = DepthTest::Less;
    far.codes = back->codes;
    d.colour_back = back->rgba;
  }
  d.combine = DepthCombine::And;
  if (previous) d.colour_in = previous->rgba;
  return s;
}

MultiPassResult render_passes(const Scene& scene, const Layers& layers, const RenderPass& render) {
  MultiPassResult out;
  const int passes = pass_count(layers);
  const int n = passes - 1;
  for (int k = 0; k < passes; ++k) {
    const Scene s = pass_scene(scene, layers, k, k > 0 ? &out.image : nullptr);
    PassRender r = render(s, k);
    PassStats st;
    const std::string near = k == 0 ? "the camera" : fmt::format("layer {}", k);
    const std::string far = k < n               ? fmt::format("layer {}", k + 1)
                            : layers.has_opaque ? std::string("the opaque layer")
                                                : std::string("the far plane");
    st.bounds = near + " .. " + far;
    st.samples = r.samples;
    st.cycles = r.cycles;
    st.digest = r.digest;
    st.fragments =
        k < n ? layers.translucent[k].fragments : (layers.has_opaque ? layers.opaque.fragments : 0);
    out.samples += r.samples;
    if (r.cycles) out.cycles = out.cycles.value_or(0) + *r.cycles;
    out.passes.push_back(st);
    // The image's depth: the nearest volume depth of any pass or geometry fragment.
    if (k == 0) {
      out.image = std::move(r.image);
    } else {
      std::vector<double> depth = std::move(out.image.depth);
      out.image = std::move(r.image);
      for (std::size_t p = 0; p < depth.size(); ++p)
        out.image.depth[p] = std::min(out.image.depth[p], depth[p]);
    }
  }
  auto nearest = [&](const Layer& l) {
    for (std::size_t p = 0; p < l.depth.size(); ++p)
      if (l.covered[p] && l.rgba[4 * p + 3] > 0.0)
        out.image.depth[p] = std::min(out.image.depth[p], l.depth[p]);
  };
  for (const Layer& l : layers.translucent) nearest(l);
  if (layers.has_opaque) nearest(layers.opaque);
  return out;
}

}  // namespace vpsim::geometry
