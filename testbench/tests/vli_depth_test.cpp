// Depth tests and the render call's input and output buffers through the host API
// (docs/host-api.md "Depth buffers", "Input and output buffers"): each input buffer gives the
// render a scene file gives with the same values in layer files (bit for bit in the bit-true
// tiers, exactly in the golden ones), the chip equals the functional tier through the API,
// written depth buffers come back with the scene path's codes, bad buffers are refused by
// name, and swapping the near and far buffers changes the result (so the equalities can fail).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "sequencer/chip_config.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/image_io/image_io.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/test_support.h"
#include "testbench/vli/vli.h"

namespace vpsim::vli {
namespace {

namespace fs = std::filesystem;

constexpr int kW = 32, kH = 32;

// A procedural scene (no data files): the one of phantom_depth_first_hit_write, oblique view,
// with a 256-entry table (the host API writes a table as scene text for every render: 256
// points read back much faster than 4096).
const char* const kBase = R"(name: host_depth
volume:
  phantom: {kind: marschner-lobb, size: [24, 24, 24], bits: 8}
camera: {image: [32, 32], azimuth: 30, elevation: 20, extent: 16}
classification:
  table:
    size: 256
    points: [[0.0, 1, 1, 1, 0.0], [0.45, 1, 1, 1, 0.0], [0.55, 0.9, 0.6, 0.3, 0.2], [1.0, 1.0, 1.0, 0.6, 0.7]]
blend: {mode: front_to_back}
early_ray_termination: {enabled: false, threshold: 0.8}
)";

// The four input buffers: a near bound rising along x, a far bound rising along y (both
// through the volume's depth range), a translucent front layer and a back layer
// (premultiplied). Pixel i = (i % kW, i / kW), row 0 at the bottom.
struct Buffers {
  std::vector<float> near, far, front, back;
  Buffers() {
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        near.push_back(float(0.3 + 0.3 * x / (kW - 1)));
        far.push_back(float(0.45 + 0.35 * y / (kH - 1)));
        const float a = float(0.2 + 0.3 * x / (kW - 1)), b = 0.9f;
        for (float c : {0.5f * a, 0.2f * a, 0.8f * a, a}) front.push_back(c);
        for (float c : {0.1f * b, 0.6f * b, 0.3f * b, b}) back.push_back(c);
      }
  }
};

// A layer file holding `depth` (Z) or `rgba`, as a scene file names them.
void write_layer(const fs::path& file, const std::vector<float>* depth,
                 const std::vector<float>* rgba) {
  Image img(kW, kH);
  if (depth) img.depth.assign(depth->begin(), depth->end());
  if (rgba) img.rgba.assign(rgba->begin(), rgba->end());
  write_exr(img, file);
}

class VliDepth : public ::testing::Test {
 protected:
  void SetUp() override {
    write_text(dir_.path() / "base.yaml", kBase);
    write_layer(dir_.path() / "near.exr", &buf_.near, nullptr);
    write_layer(dir_.path() / "far.exr", &buf_.far, nullptr);
    write_layer(dir_.path() / "front.exr", nullptr, &buf_.front);
    write_layer(dir_.path() / "back.exr", nullptr, &buf_.back);
  }
  static void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
  // The scene file of the base scene plus `extra` keys (layer files named relative to it).
  Scene scene_path(const std::string& extra) {
    const fs::path p = dir_.path() / "scene.yaml";
    write_text(p, std::string(kBase) + extra);
    return vpsim::load_scene(p);
  }
  // The base scene through the host API.
  void api(Volume& v, Context& c) {
    const Result r = vli::load_scene(dir_.path() / "base.yaml", v, c, {});
    ASSERT_TRUE(r.ok()) << r.code << ": " << r.message;
  }
  static RenderOutput render_ok(const Volume& v, const Context& c, Tier t,
                                const RenderBuffers& in) {
    RenderOptions o;
    o.tier = t;
    RenderOutput out;
    const Result r = render(v, c, o, out, in);
    EXPECT_TRUE(r.ok()) << tier_name(t) << ": " << r.code << ": " << r.message;
    return out;
  }
  test::TempDir dir_{"vli_depth"};
  Buffers buf_;
};

// One input buffer at a time, then all four: the API's functional digest (colour and depth
// codes) equals the scene file's, and its golden image equals the scene file's golden exactly.
TEST_F(VliDepth, EachInputBufferEqualsTheSceneFileBitForBit) {
  struct Case {
    const char* name;
    std::string keys;  // the scene file's
    RenderBuffers in;  // the API's
    DepthTest t0 = DepthTest::Pass, t1 = DepthTest::Pass;
  };
  std::vector<Case> cases;
  cases.push_back({"depth0_in",
                   "depth_buffers:\n  d0: {test: greater_equal, file: near.exr}\n",
                   {},
                   DepthTest::GreaterEqual,
                   DepthTest::Pass});
  cases.back().in.depth0_in = buf_.near;
  cases.push_back({"depth1_in",
                   "depth_buffers:\n  d1: {test: less, file: far.exr}\n",
                   {},
                   DepthTest::Pass,
                   DepthTest::Less});
  cases.back().in.depth1_in = buf_.far;
  cases.push_back({"colour0_in", "colour_in: front.exr\n", {}});
  cases.back().in.colour0_in = buf_.front;
  cases.push_back({"colour1_in", "colour_back: back.exr\n", {}});
  cases.back().in.colour1_in = buf_.back;
  cases.push_back({"all four",
                   "depth_buffers:\n  d0: {test: greater_equal, file: near.exr}\n"
                   "  d1: {test: less, file: far.exr}\ncolour_in: front.exr\n"
                   "colour_back: back.exr\n",
                   {},
                   DepthTest::GreaterEqual,
                   DepthTest::Less});
  cases.back().in = {buf_.front, buf_.near, buf_.back, buf_.far};
  Volume v;
  Context c;
  api(v, c);
  const std::string plain = render_ok(v, c, Tier::Functional, {}).digest;
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    ASSERT_TRUE(c.set_depth_tests(k.t0, k.t1).ok());
    const Scene s = scene_path(k.keys);
    const RenderOutput f = render_ok(v, c, Tier::Functional, k.in);
    EXPECT_EQ(f.digest, digest_hex(render_functional(s, {}).digest));
    EXPECT_NE(f.digest, plain) << "the buffer changes the image";
    const RenderOutput g = render_ok(v, c, Tier::Golden, k.in);
    const Image gs = render_golden(s);
    ASSERT_EQ(g.rgba.size(), gs.rgba.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < gs.rgba.size(); ++i) differ += g.rgba[i] != float(gs.rgba[i]);
    EXPECT_EQ(differ, 0u);
  }
  // The chip through the API equals the functional tier (all four buffers), and the full
  // image order golden renders them too.
  const RenderOutput f = render_ok(v, c, Tier::Functional, cases.back().in);
  EXPECT_EQ(render_ok(v, c, Tier::Cycle, cases.back().in).digest, f.digest);
  const RenderOutput rc = render_ok(v, c, Tier::Raycast, cases.back().in);
  EXPECT_EQ(rc.rgba.size(), f.rgba.size());
}

// Swapping the near and far buffers (or the front and back layers) changes the digest: the
// equalities above would see the API mapping a buffer onto the wrong scene key.
TEST_F(VliDepth, SwappedBuffersChangeTheResult) {
  Volume v;
  Context c;
  api(v, c);
  ASSERT_TRUE(c.set_depth_tests(DepthTest::GreaterEqual, DepthTest::Less).ok());
  RenderBuffers right, swapped;
  right.depth0_in = buf_.near;
  right.depth1_in = buf_.far;
  swapped.depth0_in = buf_.far;
  swapped.depth1_in = buf_.near;
  EXPECT_NE(render_ok(v, c, Tier::Functional, right).digest,
            render_ok(v, c, Tier::Functional, swapped).digest);
  ASSERT_TRUE(c.set_depth_tests(DepthTest::Pass, DepthTest::Pass).ok());
  RenderBuffers layers, layers_swapped;
  layers.colour0_in = layers_swapped.colour1_in = buf_.front;
  layers.colour1_in = layers_swapped.colour0_in = buf_.back;
  EXPECT_NE(render_ok(v, c, Tier::Functional, layers).digest,
            render_ok(v, c, Tier::Functional, layers_swapped).digest);
}

// Write filters: the codes the API returns are the scene path's (functional) and the chip's
// equal them; the floats returned read back as the same codes.
TEST_F(VliDepth, WrittenBuffersReturnTheScenePathsCodes) {
  Volume v;
  Context c;
  api(v, c);
  ASSERT_TRUE(c.set_depth_tests(DepthTest::Pass, DepthTest::Less).ok());
  ASSERT_TRUE(c.set_depth_update_filter(0, DepthWrite::Termination).ok());
  ASSERT_TRUE(c.set_depth_update_filter(1, DepthWrite::FirstHit).ok());
  ASSERT_TRUE(c.set_depth_clear(0, 12582912).ok());
  const Scene s = scene_path(
      "depth_buffers:\n  d0: {clear: 12582912, write: termination}\n"
      "  d1: {test: less, file: far.exr, write: first_hit}\n");
  const FunctionalResult want = render_functional(s, {});
  RenderBuffers in;
  in.depth1_in = buf_.far;
  const RenderOutput f = render_ok(v, c, Tier::Functional, in);
  const RenderOutput cy = render_ok(v, c, Tier::Cycle, in);
  EXPECT_EQ(f.digest, digest_hex(want.digest));
  EXPECT_EQ(cy.digest, f.digest);
  for (int k = 0; k < 2; ++k) {
    SCOPED_TRACE(k);
    ASSERT_EQ(f.depth_written_codes[k].size(), std::size_t(kW * kH));
    EXPECT_EQ(f.depth_written_codes[k], want.depth_written[k]);
    EXPECT_EQ(cy.depth_written_codes[k], want.depth_written[k]);
    // Some pixels written, some kept (the test means something).
    std::size_t kept = 0;
    const std::vector<uint32_t> entry =
        k == 0 ? std::vector<uint32_t>(kW * kH, 12582912)
               : depth_codes_of(std::vector<double>(buf_.far.begin(), buf_.far.end()), kW, "far");
    for (std::size_t i = 0; i < entry.size(); ++i) kept += want.depth_written[k][i] == entry[i];
    EXPECT_GT(kept, 0u);
    EXPECT_LT(kept, entry.size());
    // The floats read back as the codes (the input conversion of depth0_in / depth1_in).
    RenderBuffers back;
    (k == 0 ? back.depth0_in : back.depth1_in) = f.depth_written[k];
    Scene checked;
    ASSERT_TRUE(check_scene(v, c, back, &checked).ok());
    EXPECT_EQ(checked.depth.buffer[k].codes, want.depth_written[k]);
  }
  // Golden: depths in [0, 1] too, where written.
  const RenderOutput g = render_ok(v, c, Tier::Golden, in);
  EXPECT_EQ(g.depth_written[1].size(), std::size_t(kW * kH));
  EXPECT_TRUE(g.depth_written_codes[1].empty());
  // No write filter: nothing returned.
  ASSERT_TRUE(c.set_depth_update_filter(0, DepthWrite::None).ok());
  ASSERT_TRUE(c.set_depth_update_filter(1, DepthWrite::None).ok());
  const RenderOutput none = render_ok(v, c, Tier::Functional, in);
  EXPECT_TRUE(none.depth_written[0].empty() && none.depth_written_codes[1].empty());
}

// Every 24-bit code, returned as the float code / (2^24 - 1), converts back to itself through
// the input conversion (round half to even of D·(2^24 - 1)): the float's rounding error is at
// most half its spacing, 2^-25 for D in [0.5, 1), under half a code step (1 / (2^24 - 1)).
TEST(VliDepthConversion, EveryCodeSurvivesTheFloatRoundTrip) {
  constexpr uint32_t kChunk = 1u << 20;
  std::vector<double> d(kChunk);
  std::size_t wrong = 0;
  for (uint32_t base = 0; base <= kMaxDepthCode; base += kChunk) {
    for (uint32_t i = 0; i < kChunk; ++i)
      d[i] = double(float((base + i) / static_cast<double>(kMaxDepthCode)));
    const std::vector<uint32_t> codes = depth_codes_of(d, int(kChunk), "round trip");
    for (uint32_t i = 0; i < kChunk; ++i) wrong += codes[i] != base + i;
  }
  EXPECT_EQ(wrong, 0u);
  // Rounding half to even at an exact half: D = 0.5 / (2^24 - 1) is code 0, 1.5 / ... code 2.
  EXPECT_EQ(depth_codes_of({0.5 / kMaxDepthCode, 1.5 / kMaxDepthCode}, 2, "half")[0], 0u);
  EXPECT_EQ(depth_codes_of({0.5 / kMaxDepthCode, 1.5 / kMaxDepthCode}, 2, "half")[1], 2u);
}

// Bad buffers and bad settings are refused by name, nothing rendered, the context unchanged.
TEST_F(VliDepth, BadBuffersAndSettingsAreRefusedByName) {
  Volume v;
  Context c;
  api(v, c);
  auto refused = [&](const RenderBuffers& in, const std::string& code,
                     const std::vector<std::string>& words) {
    RenderOutput out;
    const Result r = render(v, c, {}, out, in);
    EXPECT_EQ(r.status, Status::BadArgument) << r.message;
    EXPECT_EQ(r.code, code) << r.message;
    for (const std::string& w : words) EXPECT_NE(r.message.find(w), std::string::npos) << r.message;
    EXPECT_EQ(out.width, 0) << "nothing rendered";
  };
  RenderBuffers in;
  in.depth1_in.assign(kW * kH - 1, 0.5f);
  refused(in, "ImageSizeMismatch", {"depth1_in", "1023 values", "32x32", "1024"});
  in = {};
  in.colour0_in.assign(kW * kH, 0.5f);
  refused(in, "ImageSizeMismatch", {"colour0_in", "1024 values", "32x32", "4 values", "4096"});
  in = {};
  in.depth0_in = buf_.near;
  in.depth0_in[kW + 3] = std::numeric_limits<float>::quiet_NaN();
  refused(in, "ValueOutOfRange", {"depth0_in", "nan", "pixel (3, 1)", "[0, 1]"});
  in.depth0_in[kW + 3] = 1.0000001f;
  refused(in, "ValueOutOfRange", {"depth0_in", "pixel (3, 1)"});
  in = {};
  in.colour1_in = buf_.back;
  in.colour1_in[2] = -0.25f;
  refused(in, "ValueOutOfRange", {"colour1_in", "channel B", "pixel (0, 0)"});
  // Colour layers need front-to-back blending.
  ASSERT_TRUE(c.set_blend(BlendMode::BackToFront).ok());
  in = {};
  in.colour0_in = buf_.front;
  refused(in, "DepthNeedsFrontToBack", {"front_to_back"});
  ASSERT_TRUE(c.set_blend(BlendMode::FrontToBack).ok());

  const Scene before = combine(v, c);
  auto bad = [](const Result& r, const std::string& words) {
    EXPECT_EQ(r.status, Status::BadArgument);
    EXPECT_NE(r.message.find(words), std::string::npos) << r.message;
  };
  bad(c.set_depth_tests(DepthTest(8), DepthTest::Pass), "depth test 8 for buffer 0 (0 = fail");
  bad(c.set_depth_test(2, DepthTest::Less), "depth buffer 2 (0 = depth0");
  bad(c.set_depth_combine(DepthCombine(4)), "depth combine function 4 (0 = all");
  bad(c.set_depth_update_filter(1, DepthWrite(3)), "depth update filter 3 for buffer 1");
  bad(c.set_depth_clear(0, kMaxDepthCode + 1), "depth clear code 16777216");
  EXPECT_TRUE(scene_differences(before, combine(v, c)).empty());
}

// The settings reach the scene (VLI's numbering is the scene's), and round-trip through
// scene text; entries held in memory cannot be written as text (NotSupported).
TEST_F(VliDepth, SettingsReachTheSceneAndRoundTrip) {
  Volume v;
  Context c;
  api(v, c);
  for (int t = 0; t < 8; ++t) {
    ASSERT_TRUE(c.set_depth_test(0, DepthTest(t)).ok());
    ASSERT_TRUE(c.set_depth_test(1, DepthTest(7 - t)).ok());
    ASSERT_TRUE(c.set_depth_combine(DepthCombine(t % 4)).ok());
    ASSERT_TRUE(c.set_depth_update_filter(t % 2, DepthWrite(t % 3)).ok());
    ASSERT_TRUE(c.set_depth_clear(1, uint32_t(t) * 1000003u).ok());
    EXPECT_EQ(int(c.scene().depth.buffer[0].test), t);
    EXPECT_EQ(int(c.scene().depth.buffer[1].test), 7 - t);
    std::string yaml;
    ASSERT_TRUE(to_yaml(v, c, yaml).ok());
    Volume v2 = v;
    Context c2;
    const Result r = context_from_yaml(yaml, v2, c2, "<round trip>");
    ASSERT_TRUE(r.ok()) << r.message;
    std::string diff;
    for (const std::string& d : scene_differences(combine(v, c), combine(v2, c2))) diff += d + " ";
    EXPECT_EQ(diff, "") << t;
  }
  // A scene file's layer files are held as entries: rendered, but not written as text.
  Volume lv;
  Context lc;
  ASSERT_TRUE(vli::load_scene(dir_.path() / "base.yaml", lv, lc,
                              {"depth_buffers.d1.file=" + (dir_.path() / "far.exr").string(),
                               "depth_buffers.d1.test=less"})
                  .ok());
  std::string yaml;
  EXPECT_EQ(to_yaml(lv, lc, yaml).status, Status::NotSupported);
  RenderBuffers in;
  in.depth1_in = buf_.far;
  Context same = lc;
  EXPECT_EQ(render_ok(lv, lc, Tier::Functional, {}).digest,
            render_ok(lv, same, Tier::Functional, in).digest);
}

}  // namespace
}  // namespace vpsim::vli
