// The host API (testbench/vli, docs/host-api.md): status codes, calls vpsim does not support
// yet, the context -> YAML -> context round trip over many parameter combinations and over
// every regression scene, and renders equal to `vpsim render` bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "testbench/image_io/image_io.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"
#include "testbench/vli/vli.h"

namespace vpsim::vli {
namespace {

namespace fs = std::filesystem;

Volume phantom(const std::string& kind, int n, int bits) {
  Volume v;
  const Result r = Volume::phantom(kind, {n, n, n}, bits, v);
  EXPECT_TRUE(r.ok()) << r.message;
  return v;
}

// context -> YAML -> context; the differences of the two scenes (empty = identity).
std::vector<std::string> round_trip(const Volume& v, const Context& c,
                                    std::string* text = nullptr) {
  std::string yaml;
  Result r = to_yaml(v, c, yaml);
  EXPECT_TRUE(r.ok()) << r.code << ": " << r.message;
  Volume v2 = v;
  Context c2;
  r = context_from_yaml(yaml, v2, c2, "<round trip>");
  if (!r.ok()) return {"read back: " + r.code + ": " + r.message};
  if (text) *text = yaml;
  return scene_differences(combine(v, c), combine(v2, c2));
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " ";
  return s;
}

// ---- status codes -------------------------------------------------------------------------

TEST(VliStatus, EveryStatusHasItsOwnName) {
  std::set<std::string> names;
  for (int s = 0; s <= static_cast<int>(Status::Internal); ++s)
    names.insert(status_name(static_cast<Status>(s)));
  EXPECT_EQ(names.size(), static_cast<std::size_t>(Status::Internal) + 1);
  EXPECT_STREQ(status_name(Status::NotSupported), "NotSupported");
  EXPECT_EQ(status_of_code("CantSubsample"), Status::CantSubsample);
  EXPECT_EQ(status_of_code("BadSamplingFactor"), Status::BadArgument);
  EXPECT_EQ(status_of_code("NoSuchCodeAnywhere"), Status::Internal);
}

// Every refusal code raised in the sources (fail("<Code>", ...), Error("<Code>", ...)) maps to a
// status: a new code without a mapping fails here, naming it.
TEST(VliStatus, EveryCodeInTheSourcesIsMapped) {
  const std::regex code_re(R"re((?:fail|Error)\("([A-Za-z]+)")re");
  std::set<std::string> codes;
  for (const char* dir : {"sim", "rtl_models", "memory", "pipelines", "sequencer", "testbench"})
    for (const auto& e : fs::recursive_directory_iterator(test::source_root() / dir)) {
      const std::string ext = e.path().extension().string();
      if (ext != ".cpp" && ext != ".h") continue;
      std::ifstream in(e.path());
      std::stringstream ss;
      ss << in.rdbuf();
      const std::string text = ss.str();
      for (std::sregex_iterator it(text.begin(), text.end(), code_re), end; it != end; ++it)
        codes.insert((*it)[1]);
    }
  EXPECT_GT(codes.size(), 50u);  // the scan found the sources
  for (const std::string& c : codes) EXPECT_TRUE(is_known_code(c)) << "unmapped code " << c;
}

// ---- crop and cut planes ------------------------------------------------------------------

TEST(VliCutCrop, PresetsAndPlanesReachTheSceneAndBadOnesAreRefusedByName) {
  Context c;
  Crop k;
  k.preset = Crop::Preset::InvertedCross;
  k.hi = {4, 5, 6};
  ASSERT_TRUE(c.set_crop(k).ok());
  EXPECT_TRUE(c.scene().crop.enabled);
  EXPECT_EQ(c.scene().crop.pair, CropOp::And);
  EXPECT_EQ(c.scene().crop.combine, CropOp::Or);
  EXPECT_TRUE(c.scene().crop.invert_output);
  k.lo = {5, 0, 0};
  EXPECT_EQ(c.set_crop(k).code, "BadCropBox");
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(c.add_cut_plane({{1, 0, 0, -3}, 2, 1, true}).ok());
  EXPECT_EQ(c.add_cut_plane({}).code, "TooManyCutPlanes");
  ASSERT_TRUE(c.clear_cut_planes().ok());
  EXPECT_EQ(c.add_cut_plane({{0, 0, 0, 1}, 1, 0, true}).code, "BadCutPlane");
  EXPECT_EQ(c.add_cut_plane({{0, 0, 1, 1}, 1, 300, true}).code, "BadCutPlane");
  EXPECT_EQ(c.add_cut_plane({{0, 0, 1, std::nan("")}, 1, 0, true}).code, "BadCutPlane");
  EXPECT_TRUE(c.scene().cut_planes.empty());
}

// ---- not supported yet --------------------------------------------------------------------

TEST(VliNotSupported, CallsAreAcceptedAnsweredAndChangeNothing) {
  const Volume v = phantom("sphere", 16, 8);
  Context c;
  Camera cam;
  ASSERT_TRUE(Camera::orbit(v, 32, 32, 10, 20, 0, 1, cam).ok());
  ASSERT_TRUE(c.set_camera(cam).ok());
  Volume from_memory;
  ASSERT_TRUE(
      Volume::from_words({2, 2, 2}, 8, std::vector<uint16_t>(8, 1), {1, 1, 1}, 0, from_memory)
          .ok());
  std::string yaml;
  EXPECT_EQ(to_yaml(from_memory, c, yaml, /*with_volume=*/true).status, Status::NotSupported);
  EXPECT_TRUE(yaml.empty());
  // A scene with embedded polygons: refused, not rendered without them.
  Volume gv;
  Context gc;
  ASSERT_TRUE(load_scene(test::source_root() / "testbench/geometry/scenes/phantom_quads/scene.yaml",
                         gv, gc, {})
                  .ok());
  RenderOutput out;
  const Result r = render(gv, gc, {}, out);
  EXPECT_EQ(r.status, Status::NotSupported);
  EXPECT_NE(r.message.find("embedded polygons"), std::string::npos) << r.message;
  EXPECT_EQ(out.width, 0);
  EXPECT_EQ(to_yaml(gv, gc, yaml).status, Status::NotSupported);
}

// ---- refusals from the scene layer --------------------------------------------------------

TEST(VliErrors, SceneRefusalsComeBackAsNamedStatuses) {
  const Volume v = phantom("sphere", 16, 8);
  Context c;
  Camera cam;
  ASSERT_TRUE(Camera::orbit(v, 32, 32, 0, 0, 0, 1, cam).ok());
  ASSERT_TRUE(c.set_camera(cam).ok());
  ASSERT_TRUE(check_scene(v, c).ok());
  Context z = c;
  ASSERT_TRUE(z.set_z_sampling(9.0).ok());  // checked when bound to the volume
  Result r = check_scene(v, z);
  EXPECT_EQ(r.status, Status::BadArgument);
  EXPECT_EQ(r.code, "BadSamplingFactor");
  EXPECT_NE(r.message.find("z_sampling = 9"), std::string::npos) << r.message;
  Context e = c;
  ASSERT_TRUE(e.set_blend(BlendMode::Mip).ok());
  ASSERT_TRUE(e.set_early_ray_termination(true, 0.9).ok());
  EXPECT_EQ(check_scene(v, e).code, "ErtNeedsFrontToBack");
  // An image 4x coarser than the volume: the host view setup's refusal.
  const Volume big = phantom("sphere", 64, 8);
  Camera coarse;
  ASSERT_TRUE(Camera::orbit(big, 12, 12, 0, 0, 0, 1, coarse).ok());
  Context s = c;
  ASSERT_TRUE(s.set_camera(coarse).ok());
  RenderOutput out;
  r = render(big, s, {}, out);
  EXPECT_EQ(r.status, Status::CantSubsample) << r.code << ": " << r.message;
  Volume bad;
  r = Volume::from_words({2, 2, 2}, 8, std::vector<uint16_t>(7, 0), {1, 1, 1}, 0, bad);
  EXPECT_EQ(r.code, "SizeMismatch");
  EXPECT_FALSE(bad.valid());
  r = Volume::load("no/such/volume.nrrd", bad);
  EXPECT_EQ(r.status, Status::BadFile) << r.code;
  Context t;
  EXPECT_EQ(t.set_lookup_table(2, LookupTable{}, 0).status, Status::ClassifierError);
  LookupTable lut;
  ASSERT_TRUE(LookupTable::from_points({{0, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}, 256, lut).ok());
  EXPECT_EQ(t.set_lookup_table(2, lut, 0).status, Status::BadArgument);  // table 1 not set
}

// The active sub-volume (VLIVolume::SetActiveSubVolume: size and origin) and its refusals.
TEST(VliVolume, ActiveSubVolumeIsSizeAndOriginInsideTheVolume) {
  Volume v;
  ASSERT_TRUE(Volume::phantom("shepp-logan", {16, 16, 16}, 8, v).ok());
  EXPECT_EQ(v.set_active_sub_volume({4, 4, 4}, {13, 0, 0}).code, "BadArgument");  // 13 + 4 > 16
  EXPECT_EQ(v.set_active_sub_volume({0, 4, 4}, {0, 0, 0}).code, "BadArgument");   // empty
  EXPECT_EQ(v.set_active_sub_volume({4, 4, 4}, {0, 16, 0}).code, "BadArgument");  // origin outside
  EXPECT_FALSE(v.active_sub_volume().enabled);
  ASSERT_TRUE(v.set_active_sub_volume({5, 6, 7}, {1, 2, 3}).ok());
  EXPECT_EQ(v.active_sub_volume().lo, (std::array<int, 3>{1, 2, 3}));
  EXPECT_EQ(v.active_sub_volume().hi, (std::array<int, 3>{5, 7, 9}));
}

// ---- round trip ---------------------------------------------------------------------------

// A context with every parameter drawn from its accepted range (docs/scene.md, Ranges), on a
// 16-bit volume whose word holds up to four fields.
struct RandomContext {
  std::mt19937_64 rng;
  int made = 0;  // contexts made: the last blend mode cycles with it (not drawn from rng, so
                 // the other fields' sequence is the one the combinations were checked with)
  explicit RandomContext(uint64_t seed) : rng(seed) {}
  double uni(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }
  bool coin() { return pick(0, 1) == 1; }

  LookupTable table(int size) {
    std::vector<ClassTable::Entry> e(size);
    for (auto& x : e)
      x = {uint8_t(pick(0, 255)), uint8_t(pick(0, 255)), uint8_t(pick(0, 255)),
           uint16_t(pick(0, 4095))};
    LookupTable t;
    EXPECT_TRUE(LookupTable::from_entries(e, t).ok());
    return t;
  }

  Context make(Volume& v) {
    const int nf = pick(1, 4);
    std::vector<Field> fields;
    for (int i = 0; i < nf; ++i)
      fields.push_back({i * (16 / nf), 16 / nf,
                        coin() ? FieldFormat::UnsignedInteger : FieldFormat::UnsignedFraction});
    EXPECT_TRUE(v.set_fields(fields).ok());
    dmat4 corr(1.0);
    for (int a = 0; a < 3; ++a) corr[a][a] = uni(0.2, 3.0);
    if (coin()) corr[2][1] = uni(-0.5, 0.5);  // a shear (gantry tilt)
    for (int a = 0; a < 3; ++a) corr[3][a] = uni(-100, 100);
    EXPECT_TRUE(v.set_correction(corr).ok());

    Context c;
    c.set_name(coin() ? "random \"context\"" : "r");
    Camera cam;
    EXPECT_TRUE(Camera::orbit(v, pick(8, 96), pick(8, 96), uni(-360, 360), uni(-360, 360),
                              uni(-360, 360), uni(0.5, 4), cam)
                    .ok());
    EXPECT_TRUE(c.set_camera(cam).ok());
    const int tables = pick(1, 4);
    const int big = coin() ? pick(0, tables - 1) : -1;  // at most one 4096-entry table
    for (int t = 0; t < tables; ++t)
      EXPECT_TRUE(c.set_lookup_table(t, table(t == big ? 4096 : 256), pick(0, nf - 1)).ok());
    for (int u = 0; u < 3; ++u) {
      std::array<CombineOp, 4> ops;
      for (auto& op : ops) op = CombineOp(pick(0, u == 2 ? 63 : 31));
      EXPECT_TRUE(c.set_combine(u, ops).ok());
    }
    EXPECT_TRUE(
        c.set_classify_order(
             coin() ? ClassifyOrder::ClassifyFirst : ClassifyOrder::InterpolateFirst, coin())
            .ok());
    EXPECT_TRUE(c.set_gradient_field(pick(-1, nf - 1)).ok());
    std::vector<DirectionalLight> lights(pick(0, 3));
    for (auto& l : lights) l = {{uni(-5, 5), uni(-5, 5), uni(-5, 5)}, uni(0, 15)};
    EXPECT_TRUE(c.set_lights(lights).ok());
    EXPECT_TRUE(
        c.set_material(
             {uni(0, 15), uni(0, 15), uni(0, 15), uni(1, 4096), {uni(0, 1), uni(0, 1), uni(0, 1)}})
            .ok());
    EXPECT_TRUE(c.set_shading(coin(), coin()).ok());
    GradientModulation g{coin(), coin(), coin(), coin(), uni(1e-3, 1e3), {}};
    for (int i = pick(2, 9); i > 0; --i) g.table.push_back(uni(0, 1));
    EXPECT_TRUE(c.set_gradient_modulation(g).ok());
    EXPECT_TRUE(c.set_gradient_filter(coin() ? GradientFilter::ForwardDifference
                                             : GradientFilter::CentralDifference)
                    .ok());
    const BlendMode mode = BlendMode(pick(0, 4));
    EXPECT_TRUE(c.set_blend(mode, coin(), pick(0, 3)).ok());
    EXPECT_TRUE(
        c.set_early_ray_termination(mode == BlendMode::FrontToBack && coin(), uni(0, 1)).ok());
    EXPECT_TRUE(c.set_opacity_correction(coin(), coin() ? 0.0 : uni(0.01, 10)).ok());
    EXPECT_TRUE(c.set_z_sampling(uni(0.5, 8)).ok());
    SampleFilters f;
    for (FilterRange* r : {&f.gradient_magnitude, &f.sample_alpha, &f.accumulated_alpha})
      if (coin()) {
        const double a = uni(0, 1), b = uni(0, 1);
        *r = {true, std::min(a, b), std::max(a, b)};
      }
    EXPECT_TRUE(c.set_filters(f).ok());
    EXPECT_TRUE(
        c.set_border({coin() ? BorderMode::Edge : BorderMode::Value, uint32_t(pick(0, 65535))})
            .ok());
    EXPECT_TRUE(
        c.set_depth_output(coin() ? DepthOutput::Termination : DepthOutput::FirstNonZero).ok());
    if (coin()) {
      Crop k;
      for (int a = 0; a < 3; ++a) {
        const double p = uni(-4, 20), q = uni(-4, 20);
        k.lo[a] = std::min(p, q);
        k.hi[a] = std::max(p, q);
      }
      k.preset = Crop::Preset(pick(0, 6));
      for (bool& b : k.invert) b = coin();
      k.pair = coin() ? CropOp::And : CropOp::Or;
      k.combine = coin() ? CropOp::And : CropOp::Or;
      k.invert_output = coin();
      EXPECT_TRUE(c.set_crop(k).ok());
    }
    for (int n = pick(0, 4); n > 0; --n)
      EXPECT_TRUE(c.add_cut_plane({{uni(-1, 1), uni(-1, 1), uni(0.1, 1), uni(-20, 0)},
                                   uni(0, 8),
                                   coin() ? 0.0 : uni(0.5, 10),
                                   coin()})
                      .ok());
    EXPECT_TRUE(c.set_last_blend(LastBlend(made++ % 6)).ok());
    // Half the volumes with an active sub-volume (its own generator: the draws above are
    // those of the contexts before the key existed).
    std::uniform_int_distribution<int> bit(0, 1);
    if (bit(box_rng)) {
      std::array<int, 3> size{}, origin{};
      for (int a = 0; a < 3; ++a) {
        const int n = v.data().dims[std::size_t(a)];
        origin[std::size_t(a)] = std::uniform_int_distribution<int>(0, n - 1)(box_rng);
        size[std::size_t(a)] =
            std::uniform_int_distribution<int>(1, n - origin[std::size_t(a)])(box_rng);
      }
      EXPECT_TRUE(v.set_active_sub_volume(size, origin).ok());
    } else {
      v.clear_active_sub_volume();
    }
    // Depth settings (their own generator, as the box): tests, combine, write filters (no
    // termination write: it needs front-to-back blending, which the blend drawn may not be)
    // and clear codes.
    auto draw = [&](int lo, int hi) {
      return std::uniform_int_distribution<int>(lo, hi)(depth_rng);
    };
    EXPECT_TRUE(c.set_depth_tests(DepthTest(draw(0, 7)), DepthTest(draw(0, 7))).ok());
    EXPECT_TRUE(c.set_depth_combine(DepthCombine(draw(0, 3))).ok());
    for (int k = 0; k < 2; ++k) {
      EXPECT_TRUE(c.set_depth_update_filter(k, DepthWrite(draw(0, 1))).ok());
      EXPECT_TRUE(c.set_depth_clear(k, uint32_t(draw(0, int(kMaxDepthCode)))).ok());
    }
    return c;
  }
  std::mt19937_64 box_rng{17};
  std::mt19937_64 depth_rng{29};
};

TEST(VliRoundTrip, ContextToYamlToContextIsIdentity) {
  Volume base;
  ASSERT_TRUE(Volume::phantom("gaussians", {12, 10, 14}, 16, base).ok());
  RandomContext gen(20261217);
  for (int i = 0; i < 30; ++i) {
    Volume v = base;
    const Context c = gen.make(v);
    std::string text;
    const auto d = round_trip(v, c, &text);
    ASSERT_TRUE(d.empty()) << "combination " << i << " differs in: " << joined(d) << "\n"
                           << text.substr(0, 2000);
  }
}

TEST(VliRoundTrip, TheDefaultContextAndPhantomSceneRoundTrip) {
  const Volume v = phantom("shepp-logan", 16, 8);
  // A context without a camera has no image: refused when it meets the volume.
  const Result none = check_scene(v, Context{});
  EXPECT_EQ(none.code, "BadValue");
  EXPECT_NE(none.message.find("camera.image"), std::string::npos) << none.message;
  Context c;
  Camera cam;
  ASSERT_TRUE(Camera::orbit(v, 24, 24, 30, 20, 0, 1, cam).ok());
  ASSERT_TRUE(c.set_camera(cam).ok());
  EXPECT_EQ(joined(round_trip(v, c)), "");
  // with_volume: a whole scene file that the scene reader loads as it is.
  std::string yaml;
  ASSERT_TRUE(to_yaml(v, c, yaml, /*with_volume=*/true).ok());
  const Scene s = parse_scene(yaml, "<whole>", ".");
  Scene want = combine(v, c);
  want.name = "context";  // the name written (a Context's default)
  EXPECT_EQ(joined(scene_differences(s, want)), "");
}

// The comparison sees a change of any one field (so identity above means something).
TEST(VliRoundTrip, SceneDifferencesSeesEveryKindOfChange) {
  Volume v;
  ASSERT_TRUE(Volume::phantom("gaussians", {12, 10, 14}, 16, v).ok());
  RandomContext gen(7);
  const Context c = gen.make(v);
  const Scene a = combine(v, c);
  auto changed = [&](auto&& edit) {
    Scene b = a;
    edit(b);
    return joined(scene_differences(a, b));
  };
  EXPECT_EQ(changed([](Scene& b) { b.z_sampling = std::nextafter(b.z_sampling, 9.0); }),
            "z_sampling ");
  EXPECT_EQ(changed([](Scene& b) { b.camera.model[3][1] += 1e-12; }), "camera.model[1][3] ");
  EXPECT_EQ(changed([](Scene& b) { b.classification.table.entries[5].a ^= 1; }),
            "classification.table[5] ");
  EXPECT_EQ(changed([](Scene& b) { b.border.value ^= 1; }), "border.value ");
  EXPECT_EQ(changed([](Scene& b) { b.active.hi[2] += 1; }), "active_subvolume.hi ");
  EXPECT_EQ(changed([](Scene& b) { b.shading.material.specular_color.y += 0.5; }),
            "shading.material.specular_color[1] ");
  EXPECT_EQ(changed([](Scene& b) { b.gradient_modulation.table.push_back(0.5); }),
            "gradient_modulation.table ");
  EXPECT_EQ(changed([](Scene& b) {
              b.depth.last_blend =
                  b.depth.last_blend == LastBlend::None ? LastBlend::Replace : LastBlend::None;
            }),
            "last_blend ");
  EXPECT_EQ(changed([](Scene& b) { b.depth.buffer[1].clear ^= 1; }), "depth_buffers.d1.clear ");
  EXPECT_EQ(changed([](Scene& b) {
              b.depth.buffer[0].test = b.depth.buffer[0].test == vpsim::DepthTest::Less
                                           ? vpsim::DepthTest::Greater
                                           : vpsim::DepthTest::Less;
            }),
            "depth_buffers.d0.test ");
  EXPECT_EQ(changed([](Scene& b) { b.depth.buffer[0].codes.push_back(7); }),
            "depth_buffers.d0.codes ");
  EXPECT_EQ(changed([](Scene& b) { b.depth.colour_back.push_back(0.5); }), "colour_back ");
}

// Every last blend mode round-trips by name (scene key last_blend); a value outside the six is
// refused by the setter, and the context keeps its mode.
TEST(VliRoundTrip, EveryLastBlendModeRoundTrips) {
  const Volume v = phantom("shepp-logan", 16, 8);
  Context c;
  Camera cam;
  ASSERT_TRUE(Camera::orbit(v, 16, 16, 30, 20, 0, 1, cam).ok());
  ASSERT_TRUE(c.set_camera(cam).ok());
  for (int m = 0; m <= 5; ++m) {
    ASSERT_TRUE(c.set_last_blend(LastBlend(m)).ok());
    std::string text;
    EXPECT_EQ(joined(round_trip(v, c, &text)), "") << m;
    EXPECT_NE(text.find("last_blend: " + to_string(LastBlend(m)) + "\n"), std::string::npos)
        << text;
  }
  const Result r = c.set_last_blend(LastBlend(6));
  EXPECT_EQ(r.status, Status::BadArgument);
  EXPECT_NE(r.message.find("last blend mode 6"), std::string::npos) << r.message;
  EXPECT_EQ(c.scene().depth.last_blend, LastBlend::None);
}

// YAML -> context -> YAML for every regression scene: the scene read from the file and the one
// read back from the context's text agree field by field.
TEST(VliRoundTrip, EveryRegressionSceneRoundTrips) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(test::source_root() / "testbench" / "regress")) {
    const fs::path scene = e.path() / "scene.yaml";
    if (!fs::exists(scene)) continue;
    Volume v;
    Context c;
    const Result r = load_scene(scene, v, c, {});
    if (!r.ok() && r.status == Status::BadFile && !test::in_ci())
      GTEST_SKIP() << "data missing: " << r.message;
    ASSERT_TRUE(r.ok()) << scene << ": " << r.code << ": " << r.message;
    EXPECT_EQ(joined(round_trip(v, c)), "") << scene;
    ++n;
  }
  EXPECT_EQ(n, 13);
}

// ---- render equals `vpsim render` ---------------------------------------------------------

std::string cli_digest(const fs::path& scene, const std::string& mode, const fs::path& dir) {
  const fs::path exr = dir / (mode + ".exr");
  const std::string cmd = std::string(VPSIM_BINARY_DIR) + "/vpsim render " + scene.string() +
                          " -p camera.image=[80,80] --mode " + mode + " -q --no-png -o " +
                          exr.string() + " > " + (dir / (mode + ".log")).string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return read_exr(exr).metadata.at("vpsim.digest");
}

TEST(VliRender, FunctionalAndCycleEqualTheCommandLineBitForBit) {
  const fs::path scene = test::source_root() / "testbench/regress/neghip/scene.yaml";
  Volume v;
  Context c;
  const Result r = load_scene(scene, v, c, {"camera.image=[80,80]"});
  if (!r.ok() && r.status == Status::BadFile && !test::in_ci()) GTEST_SKIP() << r.message;
  ASSERT_TRUE(r.ok()) << r.message;
  test::TempDir dir("vli_render");
  for (Tier t : {Tier::Functional, Tier::Cycle}) {
    RenderOptions o;
    o.tier = t;
    RenderOutput out;
    const Result rr = render(v, c, o, out);
    ASSERT_TRUE(rr.ok()) << rr.code << ": " << rr.message;
    EXPECT_EQ(out.width, 80);
    EXPECT_EQ(out.rgba.size(), 80u * 80u * 4u);
    EXPECT_EQ(out.depth.size(), 80u * 80u);
    EXPECT_GT(out.stats.at("samples"), 0);
    if (t == Tier::Cycle) {
      EXPECT_GT(out.stats.at("cycles"), 0);
    }
    EXPECT_EQ(out.digest, cli_digest(scene, tier_name(t), dir.path())) << tier_name(t);
  }
}

TEST(VliRender, EveryTierRendersAPhantom) {
  const Volume v = phantom("sphere", 16, 8);
  Context c;
  Camera cam;
  ASSERT_TRUE(Camera::orbit(v, 24, 24, 30, 20, 0, 1, cam).ok());
  ASSERT_TRUE(c.set_camera(cam).ok());
  RenderOutput gold;
  RenderOptions golden;
  golden.tier = Tier::Golden;
  ASSERT_TRUE(render(v, c, golden, gold).ok());
  for (Tier t : {Tier::Raycast, Tier::Functional, Tier::Cycle}) {
    RenderOutput out;
    RenderOptions o;
    o.tier = t;
    const Result r = render(v, c, o, out);
    ASSERT_TRUE(r.ok()) << r.message;
    // Against the golden: raycast to rounding (1e-9 relative, ARCHITECTURE.md §3) and the
    // bit-true tiers within the 8-bit output's error budget of a few LSB (docs/functional.md);
    // 8 LSB is a loose bound that still catches a wrong image (the sphere is ~0.5 bright).
    const double tol = t == Tier::Raycast ? 1e-6 : 8.0 / 255.0;
    double worst = 0;
    for (std::size_t i = 0; i < out.rgba.size(); ++i)
      worst = std::max(worst, double(std::abs(out.rgba[i] - gold.rgba[i])));
    EXPECT_LE(worst, tol) << tier_name(t);
  }
}

}  // namespace
}  // namespace vpsim::vli
