// Embedded polygons, host side (docs/geometry.md): mesh loading through Assimp, offscreen
// OpenGL (OSMesa) rasterisation aligned with vpsim's pixel centres and depth, and depth
// peeling of translucent geometry. Needs OSMesa: without it these tests fail (they do not skip).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sim/error.h"
#include "testbench/geometry/geometry.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

using geometry::Drawable;
using geometry::Layers;
using geometry::Mesh;

// A small oblique camera from the scene reader (the rays' own Model/View/Projection/Viewport).
Camera oblique_camera(int w = 64, int h = 48) {
  const std::string text = fmt::format(R"(
volume: {{phantom: {{kind: sphere, size: [16, 16, 16], bits: 8}}}}
camera: {{image: [{}, {}], azimuth: 30, elevation: 20, roll: 10}}
classification: {{table: {{points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}}}
)",
                                       w, h);
  return parse_scene(text, "<test>", ".").camera;
}

// A quad whose corners are given in image space (x_i, y_i, D), taken back to object space, as
// two triangles.
Mesh image_quad(const Camera& cam, const std::array<dvec3, 4>& corners) {
  const dmat4 inv = glm::inverse(cam.object_to_image());
  Mesh m;
  m.source = "<quad>";
  for (const dvec3& c : corners) m.vertices.push_back(dvec3(inv * dvec4(c, 1.0)));
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// The plane D(x_i, y_i) = d0 + gx·x_i + gy·y_i over the rectangle x0 < x_i < x1, y0 < y_i < y1.
struct Plane {
  double d0 = 0.2, gx = 0.004, gy = 0.003;
  double x0 = 10.25, x1 = 50.25, y0 = 8.25, y1 = 40.25;
  double at(double x, double y) const { return d0 + gx * x + gy * y; }
};

TEST(GeometryRaster, PlaneDepthAndEdgesMatchTheAnalyticProjection) {
  const Camera cam = oblique_camera();
  const Plane pl;
  const Mesh quad = image_quad(
      cam, {dvec3(pl.x0, pl.y0, pl.at(pl.x0, pl.y0)), dvec3(pl.x1, pl.y0, pl.at(pl.x1, pl.y0)),
            dvec3(pl.x1, pl.y1, pl.at(pl.x1, pl.y1)), dvec3(pl.x0, pl.y1, pl.at(pl.x0, pl.y1))});
  const Layers l = geometry::rasterise(cam, {Drawable{&quad, dmat4(1.0), {1, 0, 0}, 1.0}}, 4);
  ASSERT_TRUE(l.has_opaque);
  EXPECT_TRUE(l.translucent.empty());
  // The bound on |code − round(D·(2^24 − 1))|, derived before looking at the result (docs/
  // geometry.md, "Depth precision"), in units of 2^-24 (one code is 1/(2^24 − 1)):
  //  * vertex snapping: GL rasterisers snap window x, y to GL_SUBPIXEL_BITS (s) fraction bits
  //    and interpolate the vertices' depths over the snapped triangle; each vertex moves by at
  //    most 2^-(s+1) in x and y, so the depth plane moves by at most (|gx| + |gy|)·2^-(s+1) at
  //    the vertices and (barycentric weights in [0, 1]) inside: (0.007)·2^-9·2^24 = 229 codes
  //    for s = 8, 3665 for s = 4 (the least GL allows), taken from the context below.
  //  * float32 vertex coordinates: |z_ndc| <= 1 rounded once, window z = (z_ndc + 1)/2: 2^-25.
  //  * float32 interpolation: barycentrics from edge functions of magnitude <= w·h, each of
  //    ~4 rounded operations, over twice the triangle area (>= 1280 pixels²): 4·w·h·2^-24/1280
  //    per weight, three weights of depths <= 1, plus 3 roundings of the sum: 3·4·3072/1280 + 3
  //    = 31.8·2^-24.
  //  * the float32 depth texture: 2^-25; the code's rounding: 0.5 code.
  // Total with s = 8: 229 + 0.5 + 31.8 + 0.5 + 0.5 = 262.3 codes; the half-pixel fault moves
  // D by (gx + gy)/2 = 0.0035, 58720 codes.
  const int s = l.subpixel_bits;  // the context's GL_SUBPIXEL_BITS (llvmpipe: 8)
  ASSERT_GE(s, 4);                // the least the GL specification allows
  const double snap = (pl.gx + pl.gy) * std::ldexp(1.0, -(s + 1)) * std::ldexp(1.0, 24);
  const double interp = 3.0 * 4.0 * cam.width * cam.height / 1280.0 + 3.0;
  const double bound = snap + 0.5 + interp + 0.5 + 0.5;
  int covered = 0;
  double worst = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const std::size_t p = std::size_t(y) * cam.width + x;
      const bool inside = x > pl.x0 && x < pl.x1 && y > pl.y0 && y < pl.y1;
      ASSERT_EQ(bool(l.opaque.covered[p]), inside) << "pixel " << x << ", " << y;
      if (!inside) {
        EXPECT_EQ(l.opaque.codes[p], kMaxDepthCode);
        EXPECT_EQ(l.opaque.rgba[4 * p + 3], 0.0);
        continue;
      }
      ++covered;
      const double want = pl.at(x, y) * double(kMaxDepthCode);
      worst = std::max(worst, std::abs(double(l.opaque.codes[p]) - want));
      EXPECT_EQ(l.opaque.rgba[4 * p + 0], 1.0);
      EXPECT_EQ(l.opaque.rgba[4 * p + 3], 1.0);
    }
  EXPECT_EQ(covered, 40 * 32);  // x_i 11..50, y_i 9..40
  EXPECT_LE(worst, bound) << "worst depth error " << worst << " codes";
  std::printf("worst depth error %.2f codes (bound %.2f, GL_SUBPIXEL_BITS %d)\n", worst, bound, s);
}

TEST(GeometryRaster, DepthCodeRoundsHalfUpAndClamps) {
  EXPECT_EQ(geometry::depth_code(0.0), 0u);
  EXPECT_EQ(geometry::depth_code(1.0), kMaxDepthCode);
  EXPECT_EQ(geometry::depth_code(0.5), 8388608u);  // 0.5·(2^24 − 1) = 8388607.5 -> up
  EXPECT_EQ(geometry::depth_code(2.0), kMaxDepthCode);
  EXPECT_EQ(geometry::depth_code(-1.0), 0u);
}

// Three overlapping translucent quads at constant depths, drawn in a shuffled order, and an
// opaque quad between the second and the third over the right part of the image.
TEST(GeometryRaster, PeelingGivesTheLayersFrontToBack) {
  const Camera cam = oblique_camera(32, 24);
  auto rect = [&](double x0, double x1, double y0, double y1, double d) {
    return image_quad(cam,
                      {dvec3(x0, y0, d), dvec3(x1, y0, d), dvec3(x1, y1, d), dvec3(x0, y1, d)});
  };
  const Mesh a = rect(2.5, 20.5, 2.5, 20.5, 0.3);  // nearest
  const Mesh b = rect(6.5, 26.5, 4.5, 22.5, 0.5);
  const Mesh c = rect(10.5, 30.5, 0.5, 18.5, 0.7);   // farthest
  const Mesh o = rect(16.5, 31.5, -1.5, 24.5, 0.6);  // opaque, x_i >= 17
  struct Q {
    const Mesh* m;
    dvec3 colour;
    double alpha;
    double depth;
    double x0, x1, y0, y1;
  };
  const std::vector<Q> qs = {{&b, {0, 1, 0}, 0.5, 0.5, 6.5, 26.5, 4.5, 22.5},
                             {&c, {0, 0, 1}, 0.25, 0.7, 10.5, 30.5, 0.5, 18.5},
                             {&a, {1, 0, 0}, 0.75, 0.3, 2.5, 20.5, 2.5, 20.5}};
  std::vector<Drawable> ds;
  for (const Q& q : qs) ds.push_back({q.m, dmat4(1.0), q.colour, q.alpha});
  ds.push_back({&o, dmat4(1.0), {1, 1, 1}, 1.0});
  const Layers l = geometry::rasterise(cam, ds, 8);
  ASSERT_EQ(l.translucent.size(), 3u);
  EXPECT_EQ(l.fragments_beyond, 0u);
  const double code_tol = 1.0;  // constant depth: one float32 rounding + the code's (< 1 code)
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const std::size_t p = std::size_t(y) * cam.width + x;
      const bool opaque = x > 16.5;
      ASSERT_EQ(bool(l.opaque.covered[p]), opaque);
      // The expected fragments: the quads covering the pixel, in front of the opaque one,
      // sorted by depth.
      std::vector<const Q*> want;
      for (const Q& q : qs)
        if (x > q.x0 && x < q.x1 && y > q.y0 && y < q.y1 && !(opaque && q.depth > 0.6))
          want.push_back(&q);
      std::sort(want.begin(), want.end(),
                [](const Q* u, const Q* v) { return u->depth < v->depth; });
      for (std::size_t k = 0; k < 3; ++k) {
        const geometry::Layer& lk = l.translucent[k];
        if (k < want.size()) {
          ASSERT_TRUE(lk.covered[p]) << "layer " << k << " pixel " << x << ", " << y;
          EXPECT_NEAR(double(lk.codes[p]), want[k]->depth * kMaxDepthCode, code_tol);
          for (int ch = 0; ch < 3; ++ch)
            EXPECT_EQ(lk.rgba[4 * p + ch], double(float(want[k]->colour[ch] * want[k]->alpha)));
          EXPECT_EQ(lk.rgba[4 * p + 3], double(float(want[k]->alpha)));
        } else {
          ASSERT_FALSE(lk.covered[p]) << "layer " << k << " pixel " << x << ", " << y;
          EXPECT_EQ(lk.codes[p], l.opaque.codes[p]);  // an empty layer ends at the opaque one
          EXPECT_EQ(lk.rgba[4 * p + 3], 0.0);
        }
      }
    }
  // max_layers 2: the third layer's fragments are counted, not kept.
  const Layers two = geometry::rasterise(cam, ds, 2);
  EXPECT_EQ(two.translucent.size(), 2u);
  EXPECT_EQ(two.fragments_beyond, l.translucent[2].fragments);
}

// ---- mesh files ----------------------------------------------------------------------------

TEST(GeometryMesh, ObjAndPlyLoadAsTriangles) {
  test::TempDir dir("vpsim_geometry_mesh");
  const auto obj = dir.write("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const Mesh m = geometry::load_mesh(obj);
  EXPECT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.triangles.size(), 2u);  // the quad triangulated
  const auto ply = dir.write("tri.ply",
                             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                             "property float y\nproperty float z\nelement face 1\n"
                             "property list uchar int vertex_indices\nend_header\n"
                             "0 0 0\n2 0 0\n0 3 0.5\n3 0 1 2\n");
  const Mesh t = geometry::load_mesh(ply);
  ASSERT_EQ(t.triangles.size(), 1u);
  EXPECT_EQ(t.vertices[t.triangles[0][2]], dvec3(0, 3, 0.5));
}

void expect_code(const std::string& code, const std::string& part, const std::function<void()>& f) {
  try {
    f();
    ADD_FAILURE() << "no error, expected " << code;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(GeometryMesh, BadFilesAreRefusedByName) {
  test::TempDir dir("vpsim_geometry_bad");
  expect_code("FileNotFound", "nowhere.obj",
              [&] { geometry::load_mesh(dir.path() / "nowhere.obj"); });
  const auto stl = dir.write("m.stl", "solid x\nendsolid x\n");
  expect_code("UnsupportedFormat", "OBJ", [&] { geometry::load_mesh(stl); });
  const auto bad = dir.write("bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\ngarbage\n");
  expect_code("MalformedFile", "bad.ply", [&] { geometry::load_mesh(bad); });
  const std::string head =
      "ply\nformat FORMAT 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  auto ply = [&](const std::string& format, const std::string& body) {
    std::string h = head;
    h.replace(h.find("FORMAT"), 6, format);
    return h + body;
  };
  // Assimp alone loops forever on the first, reads past the end on the second and fills the
  // third with zeros: the layout check refuses them first.
  const auto truncated_bin = dir.write("tb.ply", ply("binary_little_endian", "abc"));
  expect_code("MalformedFile", "shorter", [&] { geometry::load_mesh(truncated_bin); });
  const auto truncated_ascii = dir.write("ta.ply", ply("ascii", "0 0 0\n1 0\n"));
  expect_code("MalformedFile", "body ends", [&] { geometry::load_mesh(truncated_ascii); });
  const auto word = dir.write("w.ply", ply("ascii", "0 0 0\n1 0 0\n1 x 0\n3 0 1 2\n"));
  expect_code("MalformedFile", "'x'", [&] { geometry::load_mesh(word); });
  const auto ply_index = dir.write("pi.ply", ply("ascii", "0 0 0\n1 0 0\n1 1 0\n3 0 1 7\n"));
  expect_code("MalformedFile", "vertex 7", [&] { geometry::load_mesh(ply_index); });
  const auto ply_nan = dir.write("pn.ply", ply("ascii", "0 0 0\nnan 0 0\n1 1 0\n3 0 1 2\n"));
  expect_code("NonFiniteValue", "vertex 1", [&] { geometry::load_mesh(ply_nan); });
  const auto points = dir.write("points.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\n");
  expect_code("EmptyMesh", "no triangles", [&] { geometry::load_mesh(points); });
  const auto nan = dir.write("nan.obj", "v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n");
  expect_code("NonFiniteValue", "vertex 1", [&] { geometry::load_mesh(nan); });
  const auto index = dir.write("index.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n");
  expect_code("MalformedFile", "index.obj", [&] { geometry::load_mesh(index); });
}

}  // namespace
}  // namespace vpsim
