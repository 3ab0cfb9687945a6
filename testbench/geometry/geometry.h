// Embedded polygons (paper §4, Fig. 10; docs/geometry.md): meshes loaded with Assimp,
// rasterised offscreen with real OpenGL (Mesa OSMesa) through the scene's own Model, View,
// Projection and Viewport, read back as colour and depth layers (opaque: one layer;
// translucent: depth-peeled front to back), and the multi-pass driver that renders the volume
// between the layers with the chip's two depth buffers (Scene::depth).
//
// Host-side testbench code: the chip never uses it. Every refusal is a named vpsim::Error.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sim/image.h"
#include "sim/scene.h"

namespace vpsim::geometry {

// ---- Meshes --------------------------------------------------------------------------------

struct Mesh {
  std::string source;                              // the file, for messages
  std::vector<dvec3> vertices;                     // mesh coordinates
  std::vector<std::array<uint32_t, 3>> triangles;  // indices into vertices
};

// Loads an OBJ or PLY file with Assimp (every face triangulated; points and lines dropped).
// Refusals: FileNotFound (no such file), MalformedFile (Assimp cannot read it, or a face
// index outside the vertex list), EmptyMesh (no triangle), NonFiniteValue (a NaN or infinite
// vertex coordinate, naming the vertex).
Mesh load_mesh(const std::filesystem::path& file);

// ---- Rasterisation -------------------------------------------------------------------------

// The matrix OpenGL is given (object -> clip coordinates) so that, with glViewport(0, 0, w, h)
// and glDepthRange(0, 1), a vertex's window coordinates are vpsim's image coordinates + 0.5 in
// x and y and its window depth is vpsim's depth D (docs/geometry.md, "Pixel centres"):
//   GL = W_gl⁻¹ · T(½, ½, 0) · VP · P · V · M · mesh_model.
dmat4 gl_clip_matrix(const Camera& camera, const dmat4& mesh_model);

// D in [0, 1] -> the 24-bit depth code round(D·(2^24 − 1)) (half up; docs/datapath.md row 28).
uint32_t depth_code(double d);

// One layer of geometry as the volume passes see it: per pixel (row y_i = 0 first)
// premultiplied RGBA, the window depth (1 = nothing there) and its 24-bit code.
struct Layer {
  int width = 0;
  int height = 0;
  std::vector<double> rgba;      // 4 per pixel, premultiplied, [0, 1]
  std::vector<double> depth;     // window depth of the fragment; 1.0 where the layer is empty
  std::vector<uint32_t> codes;   // depth codes the depth buffers are given (see Layers)
  std::vector<uint8_t> covered;  // 1 where a fragment of this layer is
  std::size_t fragments = 0;     // covered pixels
};

// The geometry of a scene as layers. `opaque`: the nearest opaque fragment per pixel (codes:
// its depth; 0xFFFFFF where there is none). `translucent[k]`: the k-th nearest translucent
// fragment in front of the opaque one (strictly behind layer k − 1; peeling stops at the first
// empty layer or at max_layers); where a translucent layer is empty its code is the opaque
// layer's, so a pass bounded by it still ends at the opaque geometry, and its colour is 0.
struct Layers {
  Layer opaque;
  bool has_opaque = false;
  std::vector<Layer> translucent;
  std::size_t fragments_beyond = 0;  // pixels with a translucent fragment left after max_layers
  int subpixel_bits = 0;             // GL_SUBPIXEL_BITS of the context (docs/geometry.md)
};

struct Drawable {
  const Mesh* mesh = nullptr;
  dmat4 model{1.0};
  dvec3 colour{1.0, 1.0, 1.0};
  double opacity = 1.0;
};

// Rasterises with OpenGL (OSMesa, core profile 3.3, 32-bit float depth). Refusals:
// OpenGLUnavailable (no OSMesa context), OpenGLError (a GL call failed, naming it).
Layers rasterise(const Camera& camera, const std::vector<Drawable>& drawables, int max_layers);

// The layers of a scene: its meshes (files loaded, then rasterised) or its EXR layer files
// (Scene::geometry.layer_files, each read as one translucent layer: premultiplied RGBA and Z;
// a pixel whose Z is 1 or more is empty). ImageSizeMismatch when a file's size is not the
// image's; BadValue for a NaN or out-of-range value, naming the file and pixel.
Layers scene_layers(const Scene& scene);

// ---- The multi-pass driver (Fig. 10) --------------------------------------------------------

// One volume pass as a tier renders it.
struct PassRender {
  Image image;
  uint64_t samples = 0;
  std::optional<uint64_t> cycles;  // the cycle tier
  std::string digest;              // the bit-true tiers
};
using RenderPass = std::function<PassRender(const Scene& pass_scene, int pass)>;

struct PassStats {
  std::string bounds;  // "camera near .. layer 1", "layer 1 .. layer 2", ...
  uint64_t samples = 0;
  std::optional<uint64_t> cycles;
  std::string digest;
  std::size_t fragments = 0;  // of the layer blended behind this pass
};

struct MultiPassResult {
  Image image;  // the last pass's image; depth: the nearest geometry or volume depth
  std::vector<PassStats> passes;
  uint64_t samples = 0;
  std::optional<uint64_t> cycles;
};

// The number of passes: translucent layers + 1.
int pass_count(const Layers& layers);
// The scene of pass k (0-based) given the previous pass's image (nullptr for pass 0):
//   near bound: pass 0 none (D0 Always); pass k: D0 = layer k−1's codes, test Greater;
//   far bound: pass k < n: D1 = translucent layer k's codes, test Less, colour_back = its colour;
//   the last pass: D1 = the opaque layer (Less) with its colour behind, or no bound (Always);
//   colour_in = the previous pass's image (premultiplied RGBA).
Scene pass_scene(const Scene& scene, const Layers& layers, int k, const Image* previous);
// Runs every pass with `render`.
MultiPassResult render_passes(const Scene& scene, const Layers& layers, const RenderPass& render);

}  // namespace vpsim::geometry
