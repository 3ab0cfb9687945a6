// End to end: embedded polygons rendered with the volume by the multi-pass sequence of
// Fig. 10 (docs/geometry.md) in the golden and the functional tier, against (1) the analytic
// opacity in front of an opaque plane and (2) a one-pass golden that sorts the polygon
// fragments and the volume's samples by depth and composites them front to back. The
// reference here never calls the multi-pass code (geometry::pass_scene / render_passes) nor a
// tier: it samples the volume itself at the voxel centres the rays pass through.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "testbench/functional/functional.h"
#include "testbench/geometry/geometry.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

using geometry::Drawable;
using geometry::Layers;
using geometry::Mesh;

constexpr int kN = 16;  // volume N³, image N²: voxel (i, j, k) is pixel (i, j), sample k

// The camera puts voxel (i, j, k) at image (i, j) and depth D = 0.1 + 0.05·k, so the rays run
// along voxel z through voxel centres and every sample is a voxel value (no interpolation).
std::string scene_text(const std::string& raw, const std::string& table) {
  return fmt::format(R"(
volume: {{raw: {{files: [{}], dims: [{}, {}, {}], type: uint8}}}}
correction: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]
camera:
  image: [{}, {}]
  model: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]
  view: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]
  projection: [[0.125,0,0,-0.9375],[0,0.125,0,-0.9375],[0,0,0.1,-0.8],[0,0,0,1]]
classification: {{table: {{size: 256, points: {}}}}}
)",
                     raw, kN, kN, kN, kN, kN, table);
}

double sample_depth(int k) {
  return 0.1 + 0.05 * k;
}

// A quad over the image at image-space depth D(x, y) = d0 + gx·x + gy·y (corners outside the
// image by `margin` unless a rectangle is given), as two triangles in object space.
Mesh plane_quad(const Camera& cam, double d0, double gx, double gy, double x0 = -4, double x1 = 20,
                double y0 = -4, double y1 = 20) {
  const dmat4 inv = glm::inverse(cam.object_to_image());
  Mesh m;
  m.source = "<quad>";
  for (auto [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}})
    m.vertices.push_back(dvec3(inv * dvec4(x, y, d0 + gx * x + gy * y, 1.0)));
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

geometry::RenderPass functional_pass() {
  return [](const Scene& s, int) {
    geometry::PassRender r;
    FunctionalResult f = render_functional(s, pipelines::DatapathConfig{}, FunctionalOptions{});
    r.image = std::move(f.image);
    r.samples = f.stats.samples;
    return r;
  };
}

geometry::RenderPass golden_pass() {
  return [](const Scene& s, int) {
    geometry::PassRender r;
    GoldenStats st;
    r.image = render_golden(s, &st);
    r.samples = st.samples;
    return r;
  };
}

// ---- the opaque plane --------------------------------------------------------------------

// A uniform volume (every voxel 200, alpha a, colour green) and an opaque red plane tilted
// through it: in front of the plane the ray's accumulated opacity is 1 − (1 − a)^(d/Δ), d the
// depth from the first sample to the plane and Δ the sample step in depth (0.05); the plane's
// red is blended behind with weight 1 − A, so A = 1 − red.
TEST(GeometryPasses, OpaquePlaneInAUniformVolumeStopsTheRays) {
  test::TempDir dir("vpsim_geometry_plane");
  dir.write("u.raw", std::string(kN * kN * kN, char(200)));
  const Scene scene = parse_scene(scene_text("u.raw", "[[0, 0, 1, 0, 0.3], [1, 0, 1, 0, 0.3]]"),
                                  (dir.path() / "s.yaml").string(), dir.path());
  const double alpha = scene.classification.table.entries[200].a / 4095.0;  // exact input
  const Mesh plane = plane_quad(scene.camera, 0.3, 0.02, 0.01);             // D in 0.3 .. 0.75
  const Layers layers =
      geometry::rasterise(scene.camera, {Drawable{&plane, dmat4(1.0), {1, 0, 0}, 1.0}}, 8);
  ASSERT_EQ(layers.opaque.fragments, std::size_t(kN * kN));
  const auto result = geometry::render_passes(scene, layers, functional_pass());
  ASSERT_EQ(result.passes.size(), 1u);
  // The bound, derived before the result was seen:
  //  * sampling: the samples in front of the plane are those with D_k < D_p, n = ⌈d/Δ⌉ of
  //    them (d/Δ <= n < d/Δ + 1), so the discrete 1 − (1 − a)^n exceeds the formula by at most
  //    a·(1 − a)^(d/Δ) and never falls below it;
  //  * fixed point (docs/datapath.md rows 24, 29): per sample, the U1.16 products of the
  //    colour and of (1 − A) each round once (2^-17, RHE), the alpha's conversion and the
  //    opacity table once each (2^-17): 4·2^-17 per sample for A, at most 16 samples; the
  //    red of the plane behind, one product (2^-17); the 8-bit output, ½ LSB = 1/510.
  //  * an A error of e moves 1 − red by e (red = 1 − A exactly when the plane's red is 1).
  const double fixed = 16 * 4 * std::ldexp(1.0, -17) + std::ldexp(1.0, -17) + 0.5 / 255.0;
  const double delta = 0.05;
  double worst = 0;
  for (int y = 0; y < kN; ++y)
    for (int x = 0; x < kN; ++x) {
      const double dp = layers.opaque.depth[std::size_t(y) * kN + x];
      const double d = dp - sample_depth(0);
      const double formula = 1.0 - std::pow(1.0 - alpha, d / delta);
      const double measured = 1.0 - result.image.channel(x, y, 0);
      const double lo = formula - fixed;
      const double hi = formula + alpha * std::pow(1.0 - alpha, d / delta) + fixed;
      EXPECT_GE(measured, lo) << "pixel " << x << ", " << y << " d/Δ " << d / delta;
      EXPECT_LE(measured, hi) << "pixel " << x << ", " << y << " d/Δ " << d / delta;
      EXPECT_NEAR(result.image.channel(x, y, 3), 1.0, 0.5 / 255.0);  // the plane is opaque
      worst = std::max(worst, std::abs(measured - formula));
    }
  std::printf("opaque plane: worst |A - formula| %.5f (alpha %.5f)\n", worst, alpha);
}

// ---- translucent layers against the sorting golden -----------------------------------------

struct Fragment {
  double depth;                // the sort key (see sorting_golden)
  std::array<double, 4> rgba;  // premultiplied
};

// One pass, per pixel: the geometry fragments of every layer and the volume's samples (voxel
// values at the voxel centres the ray passes, classified by the scene's table, weighted by
// their alpha) sorted by depth code; a sample at the code of a fragment is dropped (the rule of
// docs/geometry.md, "Passes"); composited front to back, C += (1 − A)·c, A += (1 − A)·a.
// The sort key follows the tier's documented depth comparison: the bit-true tiers compare
// 24-bit codes (the sample's code = round(D·(2^24 − 1)), docs/datapath.md row 28); the golden
// compares the sample's exact D with the entry's code / (2^24 − 1) (docs/golden.md, "Depth
// buffers"). Ties (equal keys) drop the sample.
enum class Keys { Codes, ExactDepth };
Image sorting_golden(const Scene& scene, const std::string& raw, const Layers& layers, Keys keys) {
  Image out(kN, kN);
  for (int y = 0; y < kN; ++y)
    for (int x = 0; x < kN; ++x) {
      const std::size_t p = std::size_t(y) * kN + x;
      std::vector<Fragment> fs;
      auto add_layer = [&](const geometry::Layer& l) {
        if (l.covered[p])
          fs.push_back(
              {keys == Keys::Codes ? double(l.codes[p]) : l.codes[p] / double(kMaxDepthCode),
               {l.rgba[4 * p], l.rgba[4 * p + 1], l.rgba[4 * p + 2], l.rgba[4 * p + 3]}});
      };
      for (const auto& l : layers.translucent) add_layer(l);
      if (layers.has_opaque) add_layer(layers.opaque);
      std::vector<Fragment> all = fs;
      for (int k = 0; k < kN; ++k) {
        const double key =
            keys == Keys::Codes ? double(geometry::depth_code(sample_depth(k))) : sample_depth(k);
        if (std::any_of(fs.begin(), fs.end(), [&](const Fragment& f) { return f.depth == key; }))
          continue;
        const auto& e = scene.classification.table.entries[uint8_t(raw[(k * kN + y) * kN + x])];
        const double a = e.a / 4095.0;
        all.push_back({key, {a * e.r / 255.0, a * e.g / 255.0, a * e.b / 255.0, a}});
      }
      std::stable_sort(all.begin(), all.end(),
                       [](const Fragment& u, const Fragment& v) { return u.depth < v.depth; });
      std::array<double, 4> c{0, 0, 0, 0};
      for (const Fragment& f : all)
        for (int ch = 0; ch < 4; ++ch) c[ch] += (1.0 - c[3]) * f.rgba[ch];  // A (ch 3) last
      for (int ch = 0; ch < 4; ++ch) out.channel(x, y, ch) = c[ch];
    }
  return out;
}

struct LayeredCase {
  test::TempDir dir{"vpsim_geometry_layers"};
  std::string raw;
  Scene scene;
  std::vector<Mesh> meshes;
  Layers layers;
  LayeredCase() {
    std::mt19937 rng(11);
    raw.resize(kN * kN * kN);
    for (char& c : raw) c = char(rng() & 0xff);
    dir.write("r.raw", raw);
    scene = parse_scene(
        scene_text("r.raw", "[[0, 0, 0.5, 1, 0.05], [0.5, 1, 1, 0, 0.3], [1, 1, 0, 0, 0.15]]"),
        (dir.path() / "s.yaml").string(), dir.path());
    const Camera& cam = scene.camera;
    meshes.push_back(plane_quad(cam, 0.2, 0.01, 0.005, 1.5, 13.5, 0.5, 15.5));      // front
    meshes.push_back(plane_quad(cam, 0.62, -0.012, 0.004, 3.5, 15.5, -1.0, 11.5));  // crosses
    meshes.push_back(plane_quad(cam, 0.4, 0.003, 0.012, -1.0, 9.5, 4.5, 17.0));     // crosses
    meshes.push_back(plane_quad(cam, 0.7, 0.0, 0.0, 8.5, 17.0, -1.0, 17.0));        // opaque
    const std::vector<Drawable> ds = {{&meshes[0], dmat4(1.0), {1, 0.2, 0.2}, 0.5},
                                      {&meshes[1], dmat4(1.0), {0.2, 1, 0.2}, 0.35},
                                      {&meshes[2], dmat4(1.0), {0.2, 0.2, 1}, 0.6},
                                      {&meshes[3], dmat4(1.0), {1, 1, 1}, 1.0}};
    layers = geometry::rasterise(cam, ds, 8);
  }
};

double max_abs_diff(const Image& a, const Image& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, std::abs(a.rgba[i] - b.rgba[i]));
  return m;
}

TEST(GeometryPasses, TranslucentLayersEqualTheSortingGoldenInTheGoldenTier) {
  const LayeredCase c;
  ASSERT_GE(c.layers.translucent.size(), 3u);  // the three translucent quads overlap
  const Image want = sorting_golden(c.scene, c.raw, c.layers, Keys::ExactDepth);
  const auto got = geometry::render_passes(c.scene, c.layers, golden_pass());
  // Double precision on both sides, the same samples and fragments in the same order: the
  // sums differ only by association (at most ~20 terms of magnitude <= 1, 1e-15 each).
  EXPECT_LE(max_abs_diff(got.image, want), 1e-12);
}

TEST(GeometryPasses, TranslucentLayersEqualTheSortingGoldenInTheFunctionalTier) {
  const LayeredCase c;
  const int passes = geometry::pass_count(c.layers);
  const Image want = sorting_golden(c.scene, c.raw, c.layers, Keys::Codes);
  const auto got = geometry::render_passes(c.scene, c.layers, functional_pass());
  ASSERT_EQ(int(got.passes.size()), passes);
  // The bound, derived before the result was seen (docs/datapath.md rows 24, 29): an error e in
  // A moves every later contribution by at most e (they sum to at most 1), so the colour's
  // error is at most the sum of the C and A errors made along the ray.
  //  * per pass: the 8-bit output of C and of A, ½ LSB each (the next pass starts from that
  //    image), and the start colour's conversion to U1.16 (2^-17 each);
  //  * per sample (16 at most) and per fragment (the layer behind each pass): the U1.16
  //    products of the colour and of (1 − A) (2^-17 each, RHE), the alpha's conversion and
  //    the opacity table (2^-17 each): 4·2^-17 for C and as much for A.
  const double u = std::ldexp(1.0, -17);
  const double bound = passes * (2 * 0.5 / 255.0 + 2 * u) + (16 + passes) * 8 * u;
  const double err = max_abs_diff(got.image, want);
  std::printf("functional multi-pass vs sorting golden: max |d| %.5f (bound %.5f, %d passes)\n",
              err, bound, passes);
  EXPECT_LE(err, bound);
}

}  // namespace
}  // namespace vpsim
