// Scene-file keys of embedded polygons (docs/scene.md, "Geometry"; docs/geometry.md) and the
// multi-pass driver's pass scenes (Fig. 10).
#include <gtest/gtest.h>

#include "sim/error.h"
#include "testbench/geometry/geometry.h"
#include "testbench/image_io/image_io.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

const std::string kBase = R"(
volume: {phantom: {kind: sphere, size: [8, 8, 8], bits: 8}}
camera: {image: [8, 6]}
classification: {table: {points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}
)";

struct Files {
  test::TempDir dir{"vpsim_geometry_scene"};
  Files() {
    dir.write("m.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
    dir.write("sub/l.exr", "not read by the scene reader");
  }
  Scene parse(const std::string& extra) const {
    return parse_scene(kBase + extra, (dir.path() / "s.yaml").string(), dir.path());
  }
};

void expect_code(const Files& f, const std::string& extra, const std::string& code,
                 const std::string& part) {
  try {
    f.parse(extra);
    ADD_FAILURE() << "no error, expected " << code << " for\n" << extra;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(GeometryScene, MeshesLayersAndMaxLayersAreRead) {
  const Files f;
  const Scene s = f.parse(R"(
geometry:
  - {mesh: m.obj, material: {colour: [1, 0.5, 0], opacity: 0.25}}
  - mesh: m.obj
    frame: voxel
    model: [[2, 0, 0, 1], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]
max_layers: 3
)");
  ASSERT_EQ(s.geometry.meshes.size(), 2u);
  EXPECT_EQ(s.geometry.meshes[0].file, (f.dir.path() / "m.obj").string());
  EXPECT_EQ(s.geometry.meshes[0].colour, dvec3(1, 0.5, 0));
  EXPECT_EQ(s.geometry.meshes[0].opacity, 0.25);
  EXPECT_EQ(s.geometry.meshes[1].opacity, 1.0);
  dmat4 m(2.0);
  m[3] = dvec4(1, 0, 0, 1);
  EXPECT_EQ(s.geometry.meshes[1].model, s.correction * m);  // voxel frame: after C
  EXPECT_EQ(s.geometry.max_layers, 3);
  const Scene l = f.parse("geometry_layers: [{exr: sub/l.exr}]\n");
  ASSERT_EQ(l.geometry.layer_files.size(), 1u);
  EXPECT_EQ(l.geometry.layer_files[0], (f.dir.path() / "sub/l.exr").string());
  EXPECT_FALSE(f.parse("").geometry.any());
}

TEST(GeometryScene, BadKeysAreRefusedByName) {
  const Files f;
  expect_code(f, "geometry: [{mesh: none.obj}]\n", "FileNotFound", "none.obj");
  expect_code(f, "geometry: [{mesh: m.stl}]\n", "UnsupportedFormat", "geometry[0].mesh");
  expect_code(f, "geometry: [{material: {opacity: 1}}]\n", "MissingKey", "mesh");
  expect_code(f, "geometry: [{mesh: m.obj, material: {opacity: 1.5}}]\n", "BadValue", "opacity");
  expect_code(f, "geometry: [{mesh: m.obj, material: {opacity: .nan}}]\n", "BadValue", "finite");
  expect_code(f, "geometry: [{mesh: m.obj, material: {colour: [1, 2, 0]}}]\n", "BadValue",
              "colour");
  expect_code(f, "geometry: [{mesh: m.obj, material: {shine: 1}}]\n", "UnknownKey", "shine");
  expect_code(f, "geometry: [{mesh: m.obj, colour: [1, 0, 0]}]\n", "UnknownKey", "colour");
  expect_code(f, "geometry: [{mesh: m.obj, frame: world}]\n", "BadValue", "frame");
  expect_code(f, "geometry: [{mesh: m.obj, model: [1, 2, 3]}]\n", "BadValue", "model");
  expect_code(f, "geometry: [{mesh: m.obj, model: [[0,0,0,0],[0,0,0,0],[0,0,0,0],[0,0,0,1]]}]\n",
              "SingularTransform", "model");
  expect_code(f, "geometry: []\n", "BadValue", "1 to 256");
  expect_code(f, "geometry: {mesh: m.obj}\n", "BadValue", "1 to 256");
  expect_code(f, "geometry_layers: [{exr: m.obj}]\n", "UnsupportedFormat", ".exr");
  expect_code(f, "geometry_layers: [{exr: l.exr}]\n", "FileNotFound", "l.exr");
  expect_code(f, "geometry: [{mesh: m.obj}]\ngeometry_layers: [{exr: sub/l.exr}]\n",
              "ConflictingKeys", "not both");
  expect_code(f, "geometry: [{mesh: m.obj}]\ndepth_buffers: {d1: {test: less}}\n",
              "ConflictingKeys", "may not give 'depth_buffers'");
  expect_code(f, "max_layers: 0\n", "BadValue", "max_layers");
  expect_code(f, "max_layers: 65\n", "BadValue", "max_layers");
}

// Two translucent layers and an opaque one give three passes bounded as Fig. 10 says.
TEST(GeometryPasses, BoundsColoursAndTheStartImageFollowFig10) {
  geometry::Layers l;
  auto layer = [](uint32_t code, double alpha) {
    geometry::Layer x;
    x.width = 2;
    x.height = 1;
    x.codes = {code, code};
    x.rgba = {alpha, 0, 0, alpha, alpha, 0, 0, alpha};
    x.depth = {code / double(kMaxDepthCode), code / double(kMaxDepthCode)};
    x.covered = {1, 1};
    x.fragments = 2;
    return x;
  };
  l.translucent = {layer(100, 0.25), layer(200, 0.5)};
  l.opaque = layer(300, 1.0);
  l.has_opaque = true;
  Scene base;
  base.camera.width = 2;
  base.camera.height = 1;
  ASSERT_EQ(geometry::pass_count(l), 3);
  const Scene p0 = geometry::pass_scene(base, l, 0, nullptr);
  EXPECT_EQ(p0.depth.buffer[0].test, DepthTest::Always);
  EXPECT_EQ(p0.depth.buffer[1].test, DepthTest::Less);
  EXPECT_EQ(p0.depth.buffer[1].codes, l.translucent[0].codes);
  EXPECT_EQ(p0.depth.colour_back, l.translucent[0].rgba);
  EXPECT_TRUE(p0.depth.colour_in.empty());
  Image prev(2, 1);
  prev.rgba = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};
  const Scene p1 = geometry::pass_scene(base, l, 1, &prev);
  EXPECT_EQ(p1.depth.buffer[0].test, DepthTest::Greater);
  EXPECT_EQ(p1.depth.buffer[0].codes, l.translucent[0].codes);
  EXPECT_EQ(p1.depth.buffer[1].codes, l.translucent[1].codes);
  EXPECT_EQ(p1.depth.colour_in, prev.rgba);
  EXPECT_EQ(p1.depth.combine, DepthCombine::And);
  const Scene p2 = geometry::pass_scene(base, l, 2, &prev);
  EXPECT_EQ(p2.depth.buffer[0].codes, l.translucent[1].codes);
  EXPECT_EQ(p2.depth.buffer[1].codes, l.opaque.codes);
  EXPECT_EQ(p2.depth.colour_back, l.opaque.rgba);
  EXPECT_FALSE(p2.geometry.any());
  l.has_opaque = false;  // no opaque geometry: the last pass runs to the far plane
  const Scene q2 = geometry::pass_scene(base, l, 2, &prev);
  EXPECT_EQ(q2.depth.buffer[1].test, DepthTest::Always);
  EXPECT_TRUE(q2.depth.colour_back.empty());
  // The driver hands each pass the previous pass's image and sums the samples.
  int calls = 0;
  const auto r = geometry::render_passes(base, l, [&](const Scene& s, int k) {
    EXPECT_EQ(k, calls++);
    EXPECT_EQ(s.depth.colour_in.empty(), k == 0);
    if (k > 0) {
      EXPECT_EQ(s.depth.colour_in[0], 0.01 * k);
    }
    geometry::PassRender p;
    p.image = Image(2, 1);
    p.image.rgba[0] = 0.01 * (k + 1);
    p.samples = 10;
    return p;
  });
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(r.samples, 30u);
  EXPECT_EQ(r.passes.size(), 3u);
  EXPECT_EQ(r.passes[1].bounds, "layer 1 .. layer 2");
  EXPECT_EQ(r.passes[2].bounds, "layer 2 .. the far plane");
  EXPECT_EQ(r.image.depth[0], 100 / double(kMaxDepthCode));  // the nearest fragment
}

// ---- EXR layers made elsewhere ---------------------------------------------------------------

Image layer_image(double z, double alpha) {
  Image img(8, 6);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) {
      const bool on = x >= 2 && x < 6;
      img.depth[img.pixel(x, y)] = on ? z : 1.0;
      for (int c = 0; c < 4; ++c) img.channel(x, y, c) = on ? (c == 3 ? alpha : alpha / 2) : 0.0;
    }
  return img;
}

TEST(GeometryLayers, ExrFilesAreReadAsTranslucentLayersFrontToBack) {
  const Files f;
  write_exr(layer_image(0.25, 0.5), f.dir.path() / "a.exr");
  write_exr(layer_image(0.75, 1.0), f.dir.path() / "b.exr");
  const Scene s = f.parse("geometry_layers: [{exr: a.exr}, {exr: b.exr}]\n");
  const geometry::Layers l = geometry::scene_layers(s);
  ASSERT_EQ(l.translucent.size(), 2u);
  EXPECT_FALSE(l.has_opaque);
  EXPECT_EQ(geometry::pass_count(l), 3);
  const std::size_t on = 3, off = 0;  // pixels (3, 0) and (0, 0)
  EXPECT_EQ(l.translucent[0].codes[on], geometry::depth_code(0.25));
  EXPECT_EQ(l.translucent[1].codes[on], geometry::depth_code(0.75));
  EXPECT_EQ(l.translucent[0].codes[off], kMaxDepthCode);
  EXPECT_EQ(l.translucent[0].rgba[4 * on + 3], 0.5);
  EXPECT_EQ(l.translucent[0].rgba[4 * on + 0], 0.25);
  EXPECT_EQ(l.translucent[0].fragments, 4u * 6u);
}

TEST(GeometryLayers, BadExrLayersAreRefusedByName) {
  const Files f;
  auto refused = [&](const Image& a, const Image& b, const std::string& code,
                     const std::string& part) {
    write_exr(a, f.dir.path() / "a.exr");
    write_exr(b, f.dir.path() / "b.exr");
    const Scene s = f.parse("geometry_layers: [{exr: a.exr}, {exr: b.exr}]\n");
    try {
      geometry::scene_layers(s);
      ADD_FAILURE() << "no error, expected " << code;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  const Image good = layer_image(0.25, 0.5), back = layer_image(0.75, 1.0);
  refused(good, Image(4, 4), "ImageSizeMismatch", "4x4");
  refused(good, layer_image(0.25, 1.0), "BadValue", "not behind layer 0");
  Image nan = back;
  nan.channel(3, 2, 1) = std::nan("");
  refused(good, nan, "BadValue", "pixel (3, 2) channel G");
  Image over = back;
  over.channel(3, 2, 0) = 0.5;
  over.channel(3, 2, 3) = 0.25;
  refused(good, over, "BadValue", "premultiplied");
  Image ghost = back;
  ghost.channel(0, 1, 3) = 0.5;
  refused(good, ghost, "BadValue", "is empty");
  Image negative = back;
  negative.depth[negative.pixel(4, 4)] = -0.5;
  refused(good, negative, "BadValue", "depth -0.5");
}

}  // namespace
}  // namespace vpsim
