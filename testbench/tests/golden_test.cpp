// Tests of the two golden renderers (testbench/golden): agreement between shear-image order
// and full image order, and analytic cases (uniform slab, single voxel under MIP, axis-aligned
// composition by hand, sphere silhouette), blending identities, early ray termination, errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <random>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include "sim/error.h"
#include "testbench/golden/golden.h"

namespace vpsim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Volume with codes round(f(x,y,z)·(2^bits−1)), f in [0,1].
std::shared_ptr<Volume> make_volume(std::array<int, 3> dims, int bits,
                                    const std::function<double(int, int, int)>& f) {
  auto v = std::make_shared<Volume>();
  v->dims = dims;
  v->word_bits = bits;
  v->value_bits = bits;
  v->native_type = bits == 8 ? "uint8" : "uint16";
  v->words.resize(v->voxel_count());
  const double maxc = std::ldexp(1.0, bits) - 1.0;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
        v->words[v->index(x, y, z)] =
            static_cast<uint16_t>(std::lround(std::clamp(f(x, y, z), 0.0, 1.0) * maxc));
  return v;
}

// Smooth "random-ish" volume: a sum of Gaussian blobs, 40×36×30.
std::shared_ptr<Volume> blobs(int bits) {
  struct G {
    double x, y, z, s, a;
  };
  const G g[] = {{12, 10, 9, 5.0, 0.8},
                 {27, 22, 18, 7.0, 0.7},
                 {20, 26, 10, 4.0, 0.6},
                 {30, 9, 21, 3.5, 0.9},
                 {15, 18, 22, 6.0, 0.5}};
  return make_volume({40, 36, 30}, bits, [&](int x, int y, int z) {
    double s = 0.0;
    for (const G& b : g) {
      const double r2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y) + (z - b.z) * (z - b.z);
      s += b.a * std::exp(-r2 / (2 * b.s * b.s));
    }
    return std::min(1.0, s);
  });
}

ClassTable smooth_table() {
  ClassTable t;
  t.entries.resize(256);
  for (int i = 0; i < 256; ++i) {
    const double v = i / 255.0;
    auto& e = t.entries[i];
    e.r = static_cast<uint8_t>(std::lround(255 * v));
    e.g = static_cast<uint8_t>(std::lround(255 * (1 - v) * (1 - v)));
    e.b = static_cast<uint8_t>(std::lround(127 + 120 * std::sin(9 * v)));
    e.a =
        v < 0.12 ? 0 : static_cast<uint16_t>(std::lround(4095 * std::pow((v - 0.12) / 0.88, 1.3)));
  }
  return t;
}

// Camera: rotation `rot` (object→world) about the object-space centre of the volume,
// orthographic, `ppu` pixels per object unit, depth range [0, 1].
void set_camera(Scene& s, const dmat3& rot, int w, int h, double ppu) {
  const auto& d = s.volume->dims;
  const dvec3 centre =
      dvec3(s.correction * dvec4((d[0] - 1) / 2.0, (d[1] - 1) / 2.0, (d[2] - 1) / 2.0, 1.0));
  s.camera.model = dmat4(rot) * glm::translate(dmat4(1.0), -centre);
  s.camera.view = dmat4(1.0);
  s.camera.projection =
      glm::ortho(-w / (2 * ppu), w / (2 * ppu), -h / (2 * ppu), h / (2 * ppu), -500.0, 500.0);
  dmat4 vp(1.0);  // NDC [-1,1] -> [-0.5, w-0.5], [-0.5, h-0.5], depth [0, 1]
  vp[0][0] = w / 2.0;
  vp[3][0] = w / 2.0 - 0.5;
  vp[1][1] = h / 2.0;
  vp[3][1] = h / 2.0 - 0.5;
  vp[2][2] = 0.5;
  vp[3][2] = 0.5;
  s.camera.viewport = vp;
  s.camera.width = w;
  s.camera.height = h;
}

dmat3 rotation(double deg, dvec3 axis) {
  return dmat3(glm::rotate(dmat4(1.0), deg * kPi / 180.0, glm::normalize(axis)));
}

// Rotation whose world -z (the ray direction) comes from object direction `dir` reversed:
// rays travel along +dir... i.e. object direction `dir` maps to world +z (towards viewer).
dmat3 look_along(dvec3 dir) {
  const dvec3 w = glm::normalize(dir);
  const dvec3 up = std::abs(w.y) < 0.9 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
  const dvec3 u = glm::normalize(glm::cross(up, w));
  const dvec3 v = glm::cross(w, u);
  dmat3 m;  // rows u, v, w: object -> world
  for (int c = 0; c < 3; ++c) {
    m[c][0] = u[c];
    m[c][1] = v[c];
    m[c][2] = w[c];
  }
  return m;
}

Scene base_scene(std::shared_ptr<Volume> vol) {
  Scene s;
  s.name = "test";
  s.source = "<embedded>";
  s.volume = vol;
  s.fields = {Field{0, vol->word_bits, FieldFormat::UnsignedFraction}};
  s.classification.table = smooth_table();
  s.shading.lights = {Light{dvec3(0.3, 0.5, 1.0), 0.8}, Light{dvec3(-0.6, 0.2, 0.4), 0.4}};
  return s;
}

struct Diff {
  double max_rel = 0.0;
  std::size_t bad = 0;
};

// |a−b| / max(1, |a|, |b|) over every pixel, channel and depth.
Diff compare(const Image& a, const Image& b, double tol) {
  Diff d;
  auto one = [&](double x, double y) {
    const double e = std::abs(x - y) / std::max({1.0, std::abs(x), std::abs(y)});
    d.max_rel = std::max(d.max_rel, e);
    if (!(e <= tol)) ++d.bad;
  };
  for (std::size_t i = 0; i < a.rgba.size(); ++i) one(a.rgba[i], b.rgba[i]);
  for (std::size_t i = 0; i < a.depth.size(); ++i) one(a.depth[i], b.depth[i]);
  return d;
}

struct ViewCase {
  const char* name;
  dmat3 rot;
  dmat4 correction;
};

std::vector<ViewCase> agreement_views() {
  dmat4 aniso(1.0);
  aniso[2][2] = 3.0;
  dmat4 shear(1.0);  // x += 0.3 z, y += 0.2 z (gantry-tilt-like), z spacing 1.5
  shear[2][0] = 0.3;
  shear[2][1] = 0.2;
  shear[2][2] = 1.5;
  return {
      {"axis-aligned", dmat3(1.0), dmat4(1.0)},
      {"45-degree tie", rotation(45, {0, 1, 0}), dmat4(1.0)},
      {"diagonal (1,1,1)", look_along({1, 1, 1}), dmat4(1.0)},
      {"anisotropic C (1,1,3)", rotation(33, {1, 0.4, 0.2}), aniso},
      {"sheared C", rotation(-27, {0.3, 1, 0.5}), shear},
      {"oblique, z_v = x", rotation(71, {0.2, 1, 0.1}), dmat4(1.0)},
      {"oblique, z_v = y", rotation(-64, {1, 0.1, 0.3}), dmat4(1.0)},
  };
}

// ---------------------------------------------------------------------------------------
// The two renderers sample the same points; they differ only in how positions are computed
// (DDA from R⁻¹ vs ray/plane intersection through T⁻¹, ~1e-13 voxel apart) and in the order of
// the interpolations (z then x, y vs x, y, z): every difference is rounding, ~1e-14 relative,
// far below the 1e-9 bound of ARCHITECTURE §3.
TEST(Golden, ShearImageAgreesWithRaycast) {
  const BlendMode modes[] = {BlendMode::FrontToBack, BlendMode::BackToFront, BlendMode::Mip,
                             BlendMode::MinIp, BlendMode::SumAndCount, BlendMode::None,
                             BlendMode::Replace};
  const double zsf[] = {0.5, 1.0, 2.37, 8.0};
  double worst = 0.0;
  std::string worst_case;
  int n = 0;
  for (int bits : {8, 16}) {
    const auto vol = blobs(bits);
    for (const ViewCase& vc : agreement_views()) {
      for (int m = 0; m < 7; ++m)
        for (int cf = 0; cf < 2; ++cf) {
          const int i = n++;
          Scene s = base_scene(vol);
          s.correction = vc.correction;
          const dvec3 ext = dvec3(s.correction * dvec4(40, 36, 30, 0));
          set_camera(s, vc.rot, 48, 44, 44.0 / glm::length(ext));
          s.blend.mode = modes[m];
          s.blend.opacity_weighted = (i % 5) != 3;
          s.blend.extremum_channel = (i % 3 == 0) ? 0 : 3;
          s.classification.order =
              cf ? ClassifyOrder::ClassifyFirst : ClassifyOrder::InterpolateFirst;
          s.classification.opacity_weighted = (i % 4) < 2;
          s.shading.enabled = ((i / 4) % 2) == (cf ? 1 : 0);
          s.shading.bidirectional = (i % 3) != 1;
          s.z_sampling = zsf[i % 4];
          s.ert.enabled = s.blend.mode != BlendMode::BackToFront && ((i / 2) % 2 == 0);
          s.ert.threshold = 0.9;
          s.depth_output = (i % 3 == 2) ? DepthOutput::Termination : DepthOutput::FirstNonZero;
          s.crop.enabled = (i % 7) == 5;
          s.crop.lo = dvec3(3, 4, 2);
          s.crop.hi = dvec3(30, 33, 25);
          GoldenStats sa, sb;
          const Image a = render_golden(s, &sa);
          const Image b = render_raycast(s, &sb);
          const Diff d = compare(a, b, 1e-9);
          const std::string what = fmt::format(
              "{}-bit, {}, mode {}, {}, shading {}, zs {}, ert {}", bits, vc.name, m,
              s.classification.order == ClassifyOrder::ClassifyFirst ? "classify-first"
                                                                     : "interpolate-first",
              s.shading.enabled, s.z_sampling, s.ert.enabled);
          EXPECT_EQ(d.bad, 0u) << what << ": max relative difference " << d.max_rel;
          EXPECT_EQ(sa.samples, sb.samples) << what;
          EXPECT_EQ(sa.samples_skipped_ert, sb.samples_skipped_ert) << what;
          EXPECT_GT(sa.samples, 1000u) << what;
          if (d.max_rel > worst) {
            worst = d.max_rel;
            worst_case = what;
          }
        }
    }
  }
  // Each z sampling factor with both orders and shading on at a fixed oblique view as well.
  {
    const auto vol = blobs(8);
    for (double zs : zsf)
      for (int cf = 0; cf < 2; ++cf) {
        Scene s = base_scene(vol);
        set_camera(s, rotation(38, {0.6, 1, 0.2}), 48, 44, 0.75);
        s.z_sampling = zs;
        s.classification.order =
            cf ? ClassifyOrder::ClassifyFirst : ClassifyOrder::InterpolateFirst;
        s.shading.enabled = true;
        s.ert.enabled = true;
        s.ert.threshold = 0.8;
        const Diff d = compare(render_golden(s), render_raycast(s), 1e-9);
        EXPECT_EQ(d.bad, 0u) << "zs " << zs << " cf " << cf << ": " << d.max_rel;
        if (d.max_rel > worst) {
          worst = d.max_rel;
          worst_case = fmt::format("zs sweep {}, cf {}", zs, cf);
        }
      }
  }
  std::printf("largest renderer disagreement: %.3g relative (%s)\n", worst, worst_case.c_str());
}

// ---------------------------------------------------------------------------------------
// Eq. 1: DW·R = M_p; Eq. 7 R⁻¹; depth0 and Eq. 8; permutation choice and ties.
TEST(Golden, ViewFactorisation) {
  const auto vol = blobs(8);
  for (const ViewCase& vc : agreement_views()) {
    Scene s = base_scene(vol);
    s.correction = vc.correction;
    set_camera(s, vc.rot, 48, 44, 0.7);
    s.z_sampling = 2.37;
    const golden::ViewSetup v = golden::make_view_setup(s);
    const dmat4 prod = v.dw * v.r;
    const dmat4 rr = v.r * v.r_inv;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        // Entries are O(1)–O(100); the products are a few roundings away: 1e-12 absolute.
        EXPECT_NEAR(prod[c][r], v.mp[c][r], 1e-12 * (1 + std::abs(v.mp[c][r]))) << vc.name;
        EXPECT_NEAR(rr[c][r], c == r ? 1.0 : 0.0, 1e-12) << vc.name;
      }
    // R's third row is (0, 0, z_sampling, 0): slices of constant z_v.
    EXPECT_EQ(v.r[0][2], 0.0);
    EXPECT_EQ(v.r[1][2], 0.0);
    EXPECT_EQ(v.r[2][2], 2.37);
    // depth0 is D at image (0, 0) on z_v = 0: T·P⁻¹·(x_v, y_v, 0) with (x_v, y_v) = R⁻¹(0,0,0).
    const dvec4 p0 = v.mp * dvec4(v.r_inv[3][0], v.r_inv[3][1], 0.0, 1.0);
    EXPECT_NEAR(p0.x, 0.0, 1e-12);
    EXPECT_NEAR(p0.y, 0.0, 1e-12);
    EXPECT_NEAR(p0.z, v.depth0, 1e-12);
    // The ray travels +z_v.
    EXPECT_GT((v.permute * dvec4(v.ray_dir_voxel, 0.0))[2], 0.0);
  }
  Scene s = base_scene(vol);
  set_camera(s, dmat3(1.0), 48, 44, 1.0);  // looking down -z: z_v = z flipped
  auto v = golden::make_view_setup(s);
  EXPECT_EQ(v.axis[2], 2);
  EXPECT_TRUE(v.flip_z);
  // Exact ties: rotations whose entries are the same number h = sqrt(1/2) (or sqrt(1/3)) up to
  // sign, so the components of d are exactly equal in magnitude.
  const double h = std::sqrt(0.5);
  dmat3 tie_xz(1.0);  // rows: object -> world; world +z (towards viewer) = (h, 0, h)
  tie_xz[0][0] = h;
  tie_xz[2][0] = -h;
  tie_xz[0][2] = h;
  tie_xz[2][2] = h;
  set_camera(s, tie_xz, 48, 44, 1.0);  // |d_x| = |d_z|: z
  v = golden::make_view_setup(s);
  EXPECT_EQ(std::abs(v.ray_dir_voxel.x), std::abs(v.ray_dir_voxel.z));
  EXPECT_EQ(v.axis[2], 2);
  dmat3 tie_xy(1.0);  // world +z = (h, h, 0): |d_x| = |d_y|: y
  tie_xy[0][0] = h;
  tie_xy[1][0] = -h;
  tie_xy[0][1] = 0.0;
  tie_xy[1][1] = 0.0;
  tie_xy[2][1] = -1.0;
  tie_xy[0][2] = h;
  tie_xy[1][2] = h;
  tie_xy[2][2] = 0.0;
  set_camera(s, tie_xy, 48, 44, 1.0);
  v = golden::make_view_setup(s);
  EXPECT_EQ(std::abs(v.ray_dir_voxel.x), std::abs(v.ray_dir_voxel.y));
  EXPECT_EQ(v.axis[2], 1);
  EXPECT_EQ(v.axis[0], 2);  // z_v = y -> x_v = z, y_v = x
  EXPECT_EQ(v.axis[1], 0);
  set_camera(s, look_along({1, 0.2, 0.1}), 48, 44, 1.0);  // z_v = x -> x_v = y, y_v = z
  v = golden::make_view_setup(s);
  EXPECT_EQ(v.axis[2], 0);
  EXPECT_EQ(v.axis[0], 1);
  EXPECT_EQ(v.axis[1], 2);
}

// ---------------------------------------------------------------------------------------
// A uniform volume 64×64×9 (code 200 everywhere, table alpha 1000/4095 everywhere) is a slab.
// C = diag(1, 1, 2), view tilted 20° about x, z_sampling 2: slices every 0.5 voxel in z =
// 1.0 object unit in z; rays are at 20° to the slab normal, so samples on a ray are
// Δ = 1/cos 20° object units apart; Δ₀ = smallest voxel spacing = 1. A ray with n samples
// crosses L = n·Δ of slab, and front-to-back compositing of n samples of corrected alpha
// α' = 1 − (1 − α)^(Δ/Δ₀) gives A = 1 − (1 − α)^(L/Δ₀). The sample count per ray comes from a
// sum-and-count render of the same scene (G channel).
TEST(Golden, UniformSlabOpacity) {
  const auto vol = make_volume({64, 64, 9}, 8, [](int, int, int) { return 200 / 255.0; });
  Scene s = base_scene(vol);
  for (auto& e : s.classification.table.entries) e = {100, 150, 200, 1000};
  s.correction = dmat4(1.0);
  s.correction[2][2] = 2.0;
  set_camera(s, rotation(20, {1, 0, 0}), 80, 80, 1.0);
  s.z_sampling = 2.0;
  const golden::ViewSetup v = golden::make_view_setup(s);
  const double delta = 1.0 / std::cos(20 * kPi / 180);
  EXPECT_EQ(v.axis[2], 2);
  EXPECT_EQ(v.slices, 17);  // z_v = 0, 0.5, ..., 8
  EXPECT_NEAR(v.sample_spacing, delta, 1e-14);
  EXPECT_EQ(v.reference_spacing, 1.0);

  const Image img = render_golden(s);
  Scene sc = s;
  sc.blend.mode = BlendMode::SumAndCount;
  const Image cnt = render_golden(sc);
  const double alpha = 1000.0 / 4095.0;
  int full = 0, hit = 0;
  double worst = 0.0;
  for (int i = 0; i < 80 * 80; ++i) {
    const double n = cnt.rgba[4 * i + 1];
    if (n == 0) {
      EXPECT_EQ(img.rgba[4 * i + 3], 0.0);
      continue;
    }
    ++hit;
    if (n == 17) ++full;
    const double expect = 1.0 - std::pow(1.0 - alpha, n * delta / 1.0);
    // ≤ 17 compositing steps and one pow: a few tens of ulps of 1; 1e-12 is rounding only.
    EXPECT_NEAR(img.rgba[4 * i + 3], expect, 1e-12) << "pixel " << i << " n " << n;
    worst = std::max(worst, std::abs(img.rgba[4 * i + 3] - expect));
    // Sum-and-count: R = Σα (uncorrected) = n·α.
    EXPECT_NEAR(cnt.rgba[4 * i + 0], n * alpha, 1e-12);
  }
  EXPECT_GT(full, 1000);  // most rays cross the whole slab
  EXPECT_GT(hit, full);
  std::printf("slab: %d full rays, max |A - 1 + (1-a)^(L/D0)| = %.3g\n", full, worst);
}

// ---------------------------------------------------------------------------------------
// One bright voxel (code 255 at (10, 9, 8) in 21×19×17 zeros), table R = entry index / 255
// (so R equals the field value), MIP of R. The field value of a sample at voxel position u is
// the trilinear weight of the bright voxel, Π max(0, 1 − |u_a − v_a|), so the image maximum is
// that weight at the nearest sample, computed here by intersecting the rays of nearby pixels
// with the nearby slices.
double predicted_peak(const Scene& s, dvec3 vox) {
  const dmat4 t = s.voxel_to_image();
  const dmat4 ti = glm::inverse(t);
  const dvec3 d = dvec3(ti * dvec4(0, 0, 1, 0));
  const dvec3 ad = glm::abs(d);
  const int a = (ad.z >= std::max(ad.x, ad.y)) ? 2 : (ad.y >= ad.x ? 1 : 0);
  const int n = s.volume->dims[a];
  const bool flip = d[a] < 0;
  const dvec4 pv = t * dvec4(vox, 1.0);
  const double zv_vox = flip ? n - 1 - vox[a] : vox[a];
  double best = 0.0;
  for (int yi = int(std::floor(pv.y)) - 3; yi <= int(std::floor(pv.y)) + 4; ++yi)
    for (int xi = int(std::floor(pv.x)) - 3; xi <= int(std::floor(pv.x)) + 4; ++xi) {
      const dvec3 o = dvec3(ti * dvec4(xi, yi, 0, 1));
      const int k0 = int(std::floor(zv_vox * s.z_sampling));
      for (int k = k0 - 2; k <= k0 + 3; ++k) {
        const double zv = k / s.z_sampling;
        const double ua = flip ? n - 1 - zv : zv;
        const dvec3 u = o + d * ((ua - o[a]) / d[a]);
        double w = 1.0;
        for (int c = 0; c < 3; ++c) w *= std::max(0.0, 1.0 - std::abs(u[c] - vox[c]));
        best = std::max(best, w);
      }
    }
  return best;
}

TEST(Golden, SingleVoxelMip) {
  const dvec3 vox(10, 9, 8);
  const auto vol = make_volume({21, 19, 17}, 8, [&](int x, int y, int z) {
    return (x == 10 && y == 9 && z == 8) ? 1.0 : 0.0;
  });
  Scene s = base_scene(vol);
  for (int i = 0; i < 256; ++i)
    s.classification.table.entries[i] = {static_cast<uint8_t>(i), 0, 0,
                                         static_cast<uint16_t>(16 * i)};
  s.blend.mode = BlendMode::Mip;
  s.blend.extremum_channel = 0;
  // Not opacity-weighted: the output is the kept sample's own red (weighted MIP gives it times
  // its alpha, docs/golden.md), so the peak is the interpolation weight itself.
  s.blend.opacity_weighted = false;
  // Axis-aligned, one pixel per voxel, pixel (10, 9) on the voxel column, z_sampling 1: a
  // sample lands exactly on the voxel and the maximum is exactly 1.
  set_camera(s, dmat3(1.0), 21, 19, 1.0);
  s.z_sampling = 1.0;
  for (auto render : {render_golden, render_raycast}) {
    const Image img = render(s, nullptr, 1);
    EXPECT_EQ(img.channel(10, 9, 0), 1.0);
    double mx = 0.0;
    for (int i = 0; i < 21 * 19; ++i) mx = std::max(mx, img.rgba[4 * i]);
    EXPECT_EQ(mx, 1.0);
  }
  // Oblique views at odd scales and sampling factors: the maximum equals the predicted
  // nearest-sample weight. Both are products of three weights in [0, 1] and a table
  // interpolation between entries i/255; rounding ~1e-15, so 1e-12.
  struct Case {
    dmat3 rot;
    double ppu, zs;
  };
  const Case cases[] = {{rotation(23, {0.3, 1, 0.2}), 1.37, 2.37},
                        {rotation(61, {1, 0.5, -0.2}), 0.83, 1.0},
                        {look_along({1, 1, 1}), 2.1, 0.5}};
  for (const Case& c : cases) {
    set_camera(s, c.rot, 40, 40, c.ppu);
    s.z_sampling = c.zs;
    const double expect = predicted_peak(s, vox);
    EXPECT_GT(expect, 0.1);
    const Image img = render_golden(s);
    double mx = 0.0;
    for (int i = 0; i < 40 * 40; ++i) mx = std::max(mx, img.rgba[4 * i]);
    EXPECT_NEAR(mx, expect, 1e-12);
    std::printf("single voxel: predicted peak %.15f, rendered %.15f\n", expect, mx);
  }
}

// ---------------------------------------------------------------------------------------
// Axis-aligned view, one pixel per voxel, z_sampling 1: pixel (x, y) is the voxel column
// (x, y); the ray looks down -z, so it meets z = 29, 28, ..., 0 in that order, each sample on
// a voxel. With Δ = Δ₀ = 1 the opacity correction is the identity, and the table is read at
// its entries, so the image is the plain front-to-back composition of table[code] down each
// column. Rounding only (30 steps): 1e-12.
TEST(Golden, AxisAlignedMatchesHandComposition) {
  const auto vol = blobs(8);
  Scene s = base_scene(vol);
  set_camera(s, dmat3(1.0), 40, 36, 1.0);
  const dmat4 t = s.voxel_to_image();
  const auto& tab = s.classification.table.entries;
  for (bool weighted : {true, false}) {
    s.blend.opacity_weighted = weighted;
    const Image img = render_golden(s);
    double worst = 0.0;
    for (int y = 0; y < 36; ++y)
      for (int x = 0; x < 40; ++x) {
        double c[4] = {0, 0, 0, 0}, depth = 1.0;
        bool have = false;
        for (int z = 29; z >= 0; --z) {
          const auto& e = tab[vol->at(x, y, z)];
          const double a = e.a / 4095.0;
          const double rgb[3] = {e.r / 255.0, e.g / 255.0, e.b / 255.0};
          const double tr = 1.0 - c[3];
          for (int k = 0; k < 3; ++k) c[k] += (weighted ? tr * a : tr) * rgb[k];
          c[3] += tr * a;
          if (!have && a > 0) {
            depth = (t * dvec4(x, y, z, 1)).z;
            have = true;
          }
        }
        for (int k = 0; k < 4; ++k) {
          EXPECT_NEAR(img.channel(x, y, k), c[k], 1e-12) << x << "," << y << " ch " << k;
          worst = std::max(worst, std::abs(img.channel(x, y, k) - c[k]));
        }
        EXPECT_NEAR(img.depth[img.pixel(x, y)], depth, 1e-12);
      }
    std::printf("axis-aligned hand composition: max difference %.3g\n", worst);
  }
}

// ---------------------------------------------------------------------------------------
// Sphere phantom: 40³ voxels, code = 255·clamp(0.5 + (r − |p − c|)/2) (a linear ramp of
// distance, 2 voxels wide, value 0.5 on the sphere of radius r = 12), table alpha 0 up to
// entry 127 and 1 from entry 128: an opaque ball of radius r ± δ. At s = 1.5 pixels per voxel
// its silhouette is a disc of radius ρ = (r ± δ)·s pixels, for every view direction.
//   δ bounds the iso-surface displacement: code quantisation 1/255 in value = 2/255 voxel
//   (0.008); the table's transition between entries 127 and 128 (0.008); trilinear
//   interpolation of the ramp, whose Hessian is at most 1/(r−1) per voxel, error ≤ 3/8 · 1/11
//   in distance... ≤ 0.034 voxel; rays whose chord through the ball is shorter than the sample
//   spacing (≤ √3 voxel at z_sampling 1) can miss it: r − ρ/s ≤ 3/(8r) = 0.031. Sum < 0.09;
//   δ = 0.1.
//   Pixel centres inside a disc of radius ρ: the unit squares around them cover the disc of
//   radius ρ − √2/2 and lie inside the disc of radius ρ + √2/2, so
//   π(ρ − √2/2)² ≤ count ≤ π(ρ + √2/2)², i.e. the count is πρ² within 2π·ρ·(√2/2) + π/2
//   (the perimeter times half a pixel diagonal).
// Hence count ∈ [π((r−δ)s − √2/2)², π((r+δ)s + √2/2)²] for all 20 random views.
TEST(Golden, SphereSilhouetteArea) {
  const double r = 12.0, sc = 1.5, delta = 0.1;
  const auto vol = make_volume({40, 40, 40}, 8, [&](int x, int y, int z) {
    const double d =
        std::sqrt((x - 19.5) * (x - 19.5) + (y - 19.5) * (y - 19.5) + (z - 19.5) * (z - 19.5));
    return 0.5 + (r - d) / 2.0;
  });
  Scene s = base_scene(vol);
  for (int i = 0; i < 256; ++i)
    s.classification.table.entries[i] = {255, 255, 255, uint16_t(i <= 127 ? 0 : 4095)};
  const double lo = kPi * std::pow((r - delta) * sc - std::sqrt(0.5), 2);
  const double hi = kPi * std::pow((r + delta) * sc + std::sqrt(0.5), 2);
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> nd;
  int mn = 1 << 30, mx = 0;
  for (int k = 0; k < 20; ++k) {
    const glm::dquat q = glm::normalize(glm::dquat(nd(rng), nd(rng), nd(rng), nd(rng)));
    set_camera(s, glm::mat3_cast(q), 64, 64, sc);
    const Image img = render_golden(s);
    int count = 0;
    for (int i = 0; i < 64 * 64; ++i) count += img.rgba[4 * i + 3] > 0.5;
    EXPECT_GE(count, lo) << "view " << k;
    EXPECT_LE(count, hi) << "view " << k;
    mn = std::min(mn, count);
    mx = std::max(mx, count);
  }
  std::printf("sphere silhouette: %d..%d pixels, bound [%.1f, %.1f], pi (r s)^2 = %.1f\n", mn, mx,
              lo, hi, kPi * r * r * sc * sc);
}

// ---------------------------------------------------------------------------------------
// Front-to-back and back-to-front composite the same samples: C = Σ α_i c_i Π_{j<i}(1 − α_j)
// either way; ≤ 200 samples per ray, each step rounding ~1e-16: 1e-12.
TEST(Golden, FrontToBackEqualsBackToFront) {
  const auto vol = blobs(8);
  for (int cf = 0; cf < 2; ++cf)
    for (bool weighted : {true, false}) {
      Scene s = base_scene(vol);
      set_camera(s, rotation(37, {0.4, 1, 0.3}), 48, 44, 0.8);
      s.z_sampling = 2.37;
      s.shading.enabled = true;
      s.blend.opacity_weighted = weighted;
      s.classification.order = cf ? ClassifyOrder::ClassifyFirst : ClassifyOrder::InterpolateFirst;
      const Image f = render_golden(s);
      s.blend.mode = BlendMode::BackToFront;
      const Image b = render_golden(s);
      const Diff d = compare(f, b, 1e-12);
      EXPECT_EQ(d.bad, 0u) << d.max_rel;
      const Diff d2 = compare(b, render_raycast(s), 1e-9);
      EXPECT_EQ(d2.bad, 0u) << d2.max_rel;
    }
}

// ---------------------------------------------------------------------------------------
// ERT at threshold t: a ray whose full composition reaches A ≥ t stops at the first sample
// with A ≥ t (so its A is ≥ t and ≤ the full A); rays that never reach t are untouched; the
// samples after the stop are counted as skipped, processed + skipped = all inside samples.
TEST(Golden, EarlyRayTermination) {
  const auto vol = blobs(8);
  Scene s = base_scene(vol);
  set_camera(s, rotation(52, {1, 0.7, 0.1}), 48, 44, 0.8);
  s.z_sampling = 2.0;
  s.depth_output = DepthOutput::Termination;
  GoldenStats full, ert, ray;
  const Image a = render_golden(s, &full);
  s.ert.enabled = true;
  s.ert.threshold = 0.6;
  const Image b = render_golden(s, &ert);
  const Image c = render_raycast(s, &ray);
  int stopped = 0;
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    const double af = a.rgba[4 * i + 3], ae = b.rgba[4 * i + 3];
    if (af >= 0.6) {
      EXPECT_GE(ae, 0.6);
      EXPECT_LE(ae, af + 1e-15);
      EXPECT_LE(b.depth[i], a.depth[i] + 1e-15);  // stops no later than the last sample
      stopped += b.depth[i] < a.depth[i];
    } else {
      for (int k = 0; k < 4; ++k) EXPECT_EQ(a.rgba[4 * i + k], b.rgba[4 * i + k]);
      EXPECT_EQ(a.depth[i], b.depth[i]);
    }
  }
  EXPECT_GT(stopped, 50);
  EXPECT_GT(ert.samples_skipped_ert, 0u);
  EXPECT_GT(ert.rays_terminated, 0u);
  EXPECT_EQ(full.samples_skipped_ert, 0u);
  EXPECT_EQ(ert.samples + ert.samples_skipped_ert, full.samples);
  EXPECT_EQ(ray.samples, ert.samples);
  EXPECT_EQ(ray.samples_skipped_ert, ert.samples_skipped_ert);
  EXPECT_EQ(ray.rays_terminated, ert.rays_terminated);
  EXPECT_EQ(b.metadata.at("mode"), "golden");
  EXPECT_EQ(c.metadata.at("mode"), "raycast");
  EXPECT_EQ(b.metadata.at("samples"), std::to_string(ert.samples));
  std::printf("ERT: %llu samples processed, %llu skipped, %llu rays stopped\n",
              (unsigned long long)ert.samples, (unsigned long long)ert.samples_skipped_ert,
              (unsigned long long)ert.rays_terminated);
}

// ---------------------------------------------------------------------------------------
std::string error_code(const Scene& s) {
  try {
    render_golden(s);
  } catch (const Error& e) {
    std::string c2;
    try {
      render_raycast(s);
    } catch (const Error& e2) {
      c2 = e2.code();
    }
    EXPECT_EQ(c2, e.code());
    return e.code();
  }
  return "none";
}

TEST(Golden, BadScenesAreRefused) {
  const auto vol = blobs(8);
  Scene ok = base_scene(vol);
  set_camera(ok, rotation(30, {1, 1, 0}), 32, 32, 0.7);
  EXPECT_EQ(error_code(ok), "none");

  Scene s = ok;
  s.camera.model[1][2] = std::nan("");
  EXPECT_EQ(error_code(s), "NonFiniteMatrix");
  s = ok;
  s.correction[0][0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_code(s), "NonFiniteMatrix");
  s = ok;
  s.camera.model = glm::scale(s.camera.model, dvec3(1.0, 0.0, 1.0));
  EXPECT_EQ(error_code(s), "SingularTransform");
  s = ok;
  s.camera.projection = glm::perspective(0.8, 1.0, 1.0, 100.0);
  EXPECT_EQ(error_code(s), "PerspectiveUnsupported");
  s = ok;
  s.camera.width = 0;
  EXPECT_EQ(error_code(s), "EmptyViewport");
  s = ok;
  s.camera.height = -3;
  EXPECT_EQ(error_code(s), "EmptyViewport");
  for (double zs : {0.49, 8.01, 0.0, std::nan("")}) {
    s = ok;
    s.z_sampling = zs;
    EXPECT_EQ(error_code(s), "BadSamplingFactor") << zs;
  }
  s = ok;
  s.blend.mode = BlendMode::BackToFront;
  s.ert.enabled = true;
  EXPECT_EQ(error_code(s), "ErtNeedsFrontToBack");
  s = ok;
  s.volume = nullptr;
  EXPECT_EQ(error_code(s), "NoVolume");
  s = ok;
  s.classification.field = 3;
  EXPECT_EQ(error_code(s), "BadField");
  s = ok;
  s.classification.table.entries.clear();
  EXPECT_EQ(error_code(s), "EmptyTable");
  s = ok;
  s.shading.enabled = true;
  s.shading.lights[0].direction = dvec3(0.0);
  EXPECT_EQ(error_code(s), "BadLight");
}

// ---------------------------------------------------------------------------------------
// Speed of the shear-image golden on a 256³ procedural volume to a 512² image, shaded.
// Not a timed test: run with --gtest_also_run_disabled_tests --gtest_filter=*Speed*.
TEST(Golden, DISABLED_Speed) {
  const int n = 256;
  const auto vol = make_volume({n, n, n}, 8, [&](int x, int y, int z) {
    const double u = x / (n - 1.0), v = y / (n - 1.0), w = z / (n - 1.0);
    return 0.5 + 0.25 * std::sin(11 * u + 3 * v) * std::cos(7 * v - 5 * w) +
           0.2 * std::sin(13 * w + 2 * u);
  });
  Scene s = base_scene(vol);
  s.shading.enabled = true;
  set_camera(s, rotation(31, {0.3, 1, 0.2}), 512, 512, 512.0 / (n * 1.45));
  auto run = [&](const char* what) {
    GoldenStats st;
    const std::clock_t c0 = std::clock();
    render_golden(s, &st);
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    std::printf(
        "shear-image golden, %s: %llu samples, wall %.3f s, cpu %.3f s = %.2f M samples/cpu-s\n",
        what, (unsigned long long)st.samples, st.seconds, cpu, st.samples / cpu / 1e6);
  };
  run("dense, shaded, opacity correction on");
  s.opacity_correction.enabled = false;
  run("dense, shaded, opacity correction off");
  s.shading.enabled = false;
  run("dense, unshaded, opacity correction off");
  s.shading.enabled = true;
  s.opacity_correction.enabled = true;
  s.classification.order = ClassifyOrder::ClassifyFirst;
  run("dense, shaded, classify-first");
  // Blobs in air (about 70% of the samples transparent): shading is skipped where alpha = 0.
  s.classification.order = ClassifyOrder::InterpolateFirst;
  s.volume = make_volume({n, n, n}, 8, [&](int x, int y, int z) {
    double v = 0.0;
    for (int k = 0; k < 6; ++k) {
      const double cx = n * (0.25 + 0.1 * k), cy = n * (0.7 - 0.08 * k), cz = n * (0.3 + 0.07 * k);
      const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz);
      v += 0.6 * std::exp(-r2 / (2.0 * (n / 9.0) * (n / 9.0)));
    }
    return v;
  });
  run("blobs in air, shaded, opacity correction on");
}

}  // namespace
}  // namespace vpsim
