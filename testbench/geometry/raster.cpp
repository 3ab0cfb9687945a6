// Offscreen rasterisation with OpenGL through Mesa's OSMesa (Debian libosmesa6-dev): a core
// profile 3.3 context, a framebuffer object with a float RGBA colour texture and a 32-bit float
// depth texture, the opaque layer in one pass and the translucent layers by depth peeling
// (docs/geometry.md).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <cmath>
#include <memory>

#include "sim/error.h"
#include "testbench/geometry/geometry.h"

namespace vpsim::geometry {

dmat4 gl_clip_matrix(const Camera& camera, const dmat4& mesh_model) {
  const double w = camera.width, h = camera.height;
  // GL's viewport transform for glViewport(0, 0, w, h), glDepthRange(0, 1):
  //   x_w = (x_ndc + 1)·w/2, y_w = (y_ndc + 1)·h/2, z_w = (z_ndc + 1)/2.
  dmat4 w_gl(1.0);
  w_gl[0][0] = w / 2;
  w_gl[3][0] = w / 2;
  w_gl[1][1] = h / 2;
  w_gl[3][1] = h / 2;
  w_gl[2][2] = 0.5;
  w_gl[3][2] = 0.5;
  dmat4 half(1.0);  // vpsim's pixel centres are at integers, GL's at +0.5
  half[3][0] = 0.5;
  half[3][1] = 0.5;
  return glm::inverse(w_gl) * half * camera.object_to_image() * mesh_model;
}

uint32_t depth_code(double d) {
  const double c = std::floor(d * double(kMaxDepthCode) + 0.5);
  if (!(c >= 0.0)) return 0;
  if (c >= double(kMaxDepthCode)) return kMaxDepthCode;
  return static_cast<uint32_t>(c);
}

namespace {

void check_gl(const char* what) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR)
    fail("OpenGLError", "OpenGL: {} failed (error 0x{:04x})", what, unsigned(e));
}

const char* kVertex = R"(#version 330 core
layout(location = 0) in vec4 clip;
invariant gl_Position;
void main() { gl_Position = clip; }
)";

// peel = 0: every fragment (the opaque layer, depth test LESS keeps the nearest).
// peel = 1: only fragments strictly behind the previous layer and strictly in front of the
// opaque layer; the depth test keeps the nearest of those. first = 1: no previous layer.
const char* kFragment = R"(#version 330 core
uniform vec4 colour;
uniform int peel;
uniform int first;
uniform sampler2D previous;
uniform sampler2D opaque;
out vec4 frag;
void main() {
  if (peel == 1) {
    ivec2 p = ivec2(gl_FragCoord.xy);
    if (first == 0 && gl_FragCoord.z <= texelFetch(previous, p, 0).r) discard;
    if (gl_FragCoord.z >= texelFetch(opaque, p, 0).r) discard;
  }
  frag = colour;
}
)";

GLuint compile(GLenum type, const char* text) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &text, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    fail("OpenGLError", "OpenGL: shader compilation failed: {}", log);
  }
  return s;
}

struct ContextDeleter {
  void operator()(osmesa_context* c) const { OSMesaDestroyContext(c); }
};

// One GL context and the objects the passes share.
class Rasteriser {
 public:
  Rasteriser(int w, int h) : w_(w), h_(h) {
    const int attrs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
    ctx_.reset(OSMesaCreateContextAttribs(attrs, nullptr));
    if (!ctx_)
      fail("OpenGLUnavailable",
           "OSMesa could not create an OpenGL 3.3 core context (Mesa's libosmesa6 is needed; "
           "scripts/setup.sh installs it)");
    if (!OSMesaMakeCurrent(ctx_.get(), dummy_, GL_UNSIGNED_BYTE, 1, 1))
      fail("OpenGLUnavailable", "OSMesa could not make its context current");
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    glGetIntegerv(GL_SUBPIXEL_BITS, &subpixel_bits_);
    GLint max_dims[2] = {0, 0};
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_dims);
    const int limit = std::min<int>(max_size, std::min(max_dims[0], max_dims[1]));
    if (w > limit || h > limit)
      fail("TooLarge", "geometry layers of {}x{} pixels: this OpenGL renders at most {}x{}", w, h,
           limit, limit);
    const GLuint vs = compile(GL_VERTEX_SHADER, kVertex);
    const GLuint fs = compile(GL_FRAGMENT_SHADER, kFragment);
    prog_ = glCreateProgram();
    glAttachShader(prog_, vs);
    glAttachShader(prog_, fs);
    glLinkProgram(prog_);
    GLint ok = 0;
    glGetProgramiv(prog_, GL_LINK_STATUS, &ok);
    if (!ok) fail("OpenGLError", "OpenGL: shader program link failed");
    glUseProgram(prog_);
    glUniform1i(glGetUniformLocation(prog_, "previous"), 0);
    glUniform1i(glGetUniformLocation(prog_, "opaque"), 1);
    colour_loc_ = glGetUniformLocation(prog_, "colour");
    peel_loc_ = glGetUniformLocation(prog_, "peel");
    first_loc_ = glGetUniformLocation(prog_, "first");
    glGenTextures(1, &colour_);
    glBindTexture(GL_TEXTURE_2D, colour_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
    glGenTextures(3, depth_);
    for (GLuint t : depth_) {
      glBindTexture(GL_TEXTURE_2D, t);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, w, h, 0, GL_DEPTH_COMPONENT, GL_FLOAT,
                   nullptr);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_NONE);
    }
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colour_, 0);
    glGenVertexArrays(1, &vao_);
    glBindVertexArray(vao_);
    glGenBuffers(1, &vbo_);
    glViewport(0, 0, w, h);
    glDepthRange(0.0, 1.0);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    check_gl("context set-up");
  }

  // Clip coordinates of every triangle corner of the drawables, with their colours.
  struct Batch {
    std::vector<float> clip;                        // 4 per corner
    std::vector<std::array<float, 4>> colours;      // premultiplied, one per drawable
    std::vector<std::pair<GLint, GLsizei>> ranges;  // first corner, corners
  };
  static Batch batch(const Camera& cam, const std::vector<const Drawable*>& ds) {
    Batch b;
    for (const Drawable* d : ds) {
      const dmat4 m = gl_clip_matrix(cam, d->model);
      const GLint first = GLint(b.clip.size() / 4);
      for (const auto& t : d->mesh->triangles)
        for (uint32_t i : t) {
          const dvec4 c = m * dvec4(d->mesh->vertices[i], 1.0);
          for (int k = 0; k < 4; ++k) b.clip.push_back(static_cast<float>(c[k]));
        }
      b.ranges.emplace_back(first, GLsizei(b.clip.size() / 4) - first);
      const double a = d->opacity;
      b.colours.push_back(
          {float(d->colour.r * a), float(d->colour.g * a), float(d->colour.b * a), float(a)});
    }
    return b;
  }

  // Draws `b` into depth texture `target` (cleared to 1) and reads the layer back.
  Layer draw(const Batch& b, int target, bool peel, bool first, int previous) {
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth_[target], 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      fail("OpenGLError", "OpenGL: the layer framebuffer is incomplete");
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, depth_[previous]);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, depth_[kOpaque]);
    glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUniform1i(peel_loc_, peel ? 1 : 0);
    glUniform1i(first_loc_, first ? 1 : 0);
    if (!b.clip.empty()) {
      glBindBuffer(GL_ARRAY_BUFFER, vbo_);
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(b.clip.size() * sizeof(float)), b.clip.data(),
                   GL_STATIC_DRAW);
      glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
      glEnableVertexAttribArray(0);
      for (std::size_t i = 0; i < b.ranges.size(); ++i) {
        glUniform4fv(colour_loc_, 1, b.colours[i].data());
        glDrawArrays(GL_TRIANGLES, b.ranges[i].first, b.ranges[i].second);
      }
    }
    check_gl("drawing a layer");
    Layer l;
    l.width = w_;
    l.height = h_;
    const std::size_t n = std::size_t(w_) * h_;
    std::vector<float> rgba(4 * n), depth(n);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w_, h_, GL_RGBA, GL_FLOAT, rgba.data());
    glReadPixels(0, 0, w_, h_, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
    check_gl("reading a layer back");
    l.rgba.assign(rgba.begin(), rgba.end());
    l.depth.assign(depth.begin(), depth.end());
    l.codes.resize(n);
    l.covered.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      l.covered[p] = depth[p] < 1.0f;
      l.fragments += l.covered[p];
      l.codes[p] = l.covered[p] ? depth_code(l.depth[p]) : kMaxDepthCode;
    }
    return l;
  }

  int subpixel_bits() const { return subpixel_bits_; }
  static constexpr int kOpaque = 2;  // depth_[2] holds the opaque layer

 private:
  int w_, h_;
  std::unique_ptr<osmesa_context, ContextDeleter> ctx_;
  unsigned char dummy_[4] = {};
  GLuint prog_ = 0, colour_ = 0, fbo_ = 0, vao_ = 0, vbo_ = 0;
  GLuint depth_[3] = {};
  GLint subpixel_bits_ = 0;
  GLint colour_loc_ = -1, peel_loc_ = -1, first_loc_ = -1;
};

}  // namespace

Layers rasterise(const Camera& camera, const std::vector<Drawable>& drawables, int max_layers) {
  if (camera.width < 1 || camera.height < 1)
    fail("BadValue", "geometry layers of {}x{} pixels: the image needs at least 1x1", camera.width,
         camera.height);
  if (max_layers < 1 || max_layers > 64)
    fail("BadValue", "max_layers = {}: 1..64 translucent layers", max_layers);
  std::vector<const Drawable*> opaque, translucent;
  for (const Drawable& d : drawables) {
    if (!(d.opacity >= 0.0 && d.opacity <= 1.0))
      fail("BadValue", "geometry opacity {} is outside [0, 1]", d.opacity);
    (d.opacity >= 1.0 ? opaque : translucent).push_back(&d);
  }
  Rasteriser gl(camera.width, camera.height);
  Layers out;
  out.opaque = gl.draw(Rasteriser::batch(camera, opaque), Rasteriser::kOpaque, false, true, 0);
  out.has_opaque = !opaque.empty();
  out.subpixel_bits = gl.subpixel_bits();
  if (translucent.empty()) return out;
  const Rasteriser::Batch b = Rasteriser::batch(camera, translucent);
  for (int k = 0; k <= max_layers; ++k) {
    Layer l = gl.draw(b, k % 2, true, k == 0, (k + 1) % 2);
    if (l.fragments == 0) break;
    if (k == max_layers) {
      out.fragments_beyond = l.fragments;  // counted (this peel and those behind it are dropped)
      break;
    }
    for (std::size_t p = 0; p < l.codes.size(); ++p)
      if (!l.covered[p]) l.codes[p] = out.opaque.codes[p];
    out.translucent.push_back(std::move(l));
  }
  return out;
}

}  // namespace vpsim::geometry
