// Empty-space skipping and threads do not change the bit-true image (docs/functional.md,
// "Skipping"; docs/performance.md, "Threads"): renders with skipping on and off, and on 1, 2,
// 3 and 7 threads, compared code for code and counter for counter on real volumes; the skip
// removes work (its counter); thread counts below 1 are refused.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/bittrue_cases.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

fs::path regress_scene(const std::string& name) {
  return test::source_root() / "testbench" / "regress" / name / "scene.yaml";
}

// Every counter of the chip's work: equal whatever the renderer leaves out.
void expect_same_work(const FunctionalStats& a, const FunctionalStats& b, const std::string& what) {
  EXPECT_EQ(a.samples, b.samples) << what;
  EXPECT_EQ(a.samples_skipped_ert, b.samples_skipped_ert) << what;
  EXPECT_EQ(a.rays_terminated, b.rays_terminated) << what;
  EXPECT_EQ(a.shaded, b.shaded) << what;
  EXPECT_EQ(a.shaded_zero_gradient, b.shaded_zero_gradient) << what;
  EXPECT_EQ(a.xy_multiplies, b.xy_multiplies) << what;
  EXPECT_EQ(a.z_multiplies, b.z_multiplies) << what;
  EXPECT_EQ(a.gradient_multiplies, b.gradient_multiplies) << what;
}

struct Case {
  std::string scene;
  std::vector<std::string> overrides;
};

// The small real volumes in every blend mode and classification order, the crop box, early
// termination, a low-bits field, the edge border, magnitude-modulated opacity, Z supersampling, and views
// from all sides (z_v flipped or not, each axis as z_v).
std::vector<Case> real_cases() {
  std::vector<Case> v = {
      {"neghip", {}},
      {"neghip", {"blend.mode=back_to_front"}},
      {"neghip", {"classification.order=classify_first"}},
      {"neghip", {"classification.order=classify_first", "classification.opacity_weighted=true"}},
      {"ironprot", {"blend.mode=mip"}},
      {"ironprot", {"blend.mode=mip", "blend.channel=g", "camera.azimuth=200"}},
      {"ironprot", {"blend.mode=minip"}},
      // MIP of green where the entries with green 0 are red and half opaque: a ray's first
      // sample is kept whatever its green (a ray whose samples all have green 0 is red).
      {"neghip",
       {"blend.mode=mip", "blend.channel=g", "shading.enabled=false",
        "classification.table.points=[[0, 1, 0, 0, 0.5], [60, 1, 0, 0, 0.5], [255, 1, 1, 1, 1]]"}},
      {"hydrogen", {"early_ray_termination.enabled=true", "early_ray_termination.threshold=0.3"}},
      {"ironprot", {"border.mode=edge", "gradient_modulation.opacity=true"}},
      {"ct_head_headsq", {"crop.lo=[8, 4, 10]", "crop.hi=[50, 60, 70]"}},
      {"carotid", {"z_sampling=2"}},
      // A classified field of the word's low bits: its value is not a non-decreasing
      // function of the word, so the block ranges are those of the values, not the words'.
      {"ct_head_headsq",
       {"fields=[{position: 0, bits: 4}, {position: 4, bits: 8}]", "classification.field=0",
        "classification.table.domain=fraction",
        "classification.table.points=[[0, 0, 0, 0, 0], [0.6, 0, 0, 0, 0], [0.7, 1, 0.8, 0.6, "
        "0.3], [1, 1, 1, 1, 0.8]]"}},
  };
  for (int az : {100, 190, 280})
    for (int el : {-70, 55}) {
      const std::string view[3] = {"camera.image=[96, 96]", "camera.azimuth=" + std::to_string(az),
                                   "camera.elevation=" + std::to_string(el)};
      v.push_back({"neghip", {view[0], view[1], view[2]}});
      v.push_back({"hydrogen", {"blend.mode=mip", view[0], view[1], view[2]}});
    }
  return v;
}

std::string describe(const Case& c) {
  std::string s = c.scene;
  for (const std::string& o : c.overrides) s += " -p " + o;
  return s;
}

FunctionalResult render(const Scene& s, const pipelines::DatapathConfig& cfg, bool skip,
                        int threads = 1) {
  FunctionalOptions o;
  o.skip_empty = skip;
  o.threads = threads;
  return render_functional(s, cfg, o);
}

TEST(FunctionalSkip, SkippingOnAndOffGiveTheSameCodesAndCountersOnRealVolumes) {
  VPSIM_REQUIRE_DATA(test::data_dir());
  uint64_t skipped = 0;
  for (const Case& c : real_cases()) {
    const Scene s = load_scene(regress_scene(c.scene), c.overrides);
    const pipelines::DatapathConfig cfg;
    const FunctionalResult on = render(s, cfg, true), off = render(s, cfg, false);
    const std::string what = describe(c);
    EXPECT_EQ(on.codes, off.codes) << what;
    EXPECT_EQ(digest_hex(on.digest), digest_hex(off.digest)) << what;
    expect_same_work(on.stats, off.stats, what);
    EXPECT_EQ(off.stats.samples_skipped_empty, 0u) << what;
    skipped += on.stats.samples_skipped_empty;
  }
  EXPECT_GT(skipped, 0u);  // the comparison exercised the skip
}

TEST(FunctionalSkip, SkippingOnAndOffGiveTheSameCodesOnTheBitTrueRegressionSet) {
  VPSIM_REQUIRE_DATA(test::data_dir());
  for (const std::string& name : test::bittrue_cases()) {
    const fs::path dir = test::bittrue_dir() / name;
    const Scene s = load_scene(dir / "scene.yaml");
    const pipelines::DatapathConfig cfg = test::bittrue_datapath(dir);
    const FunctionalResult on = render(s, cfg, true), off = render(s, cfg, false);
    EXPECT_EQ(on.codes, off.codes) << name;
    expect_same_work(on.stats, off.stats, name);
  }
}

// What the skip leaves out: neghip's table gives alpha 0 below value 40 of 255 (most of the
// volume), so most samples are skipped without interpolation; the samples computed in full
// (alpha > 0) are the same set either way.
TEST(FunctionalSkip, TheSkipRemovesWorkAndComputesTheSameSamples) {
  VPSIM_REQUIRE_DATA(test::data_dir());
  const Scene s = load_scene(regress_scene("neghip"));
  const pipelines::DatapathConfig cfg;
  const FunctionalResult on = render(s, cfg, true), off = render(s, cfg, false);
  const FunctionalStats &a = on.stats, &b = off.stats;
  EXPECT_GT(a.samples_skipped_empty, 0u);
  EXPECT_EQ(b.samples_skipped_empty, 0u);
  EXPECT_EQ(a.samples_computed, b.samples_computed);
  EXPECT_LT(a.samples_computed, a.samples);
  EXPECT_LE(a.samples_computed + a.samples_skipped_empty, a.samples);
  EXPECT_EQ(on.image.metadata.at("samples_skipped_empty"), std::to_string(a.samples_skipped_empty));
  EXPECT_EQ(on.image.metadata.at("samples_computed"), std::to_string(a.samples_computed));
}

TEST(FunctionalThreads, AnyThreadCountGivesTheSameCodesAndCounters) {
  VPSIM_REQUIRE_DATA(test::data_dir());
  const std::vector<Case> cases = {
      {"neghip", {}},
      {"neghip", {"classification.order=classify_first", "camera.azimuth=190"}},
      {"ironprot", {"blend.mode=mip"}},
      {"hydrogen", {"early_ray_termination.enabled=true", "early_ray_termination.threshold=0.3"}},
      {"ct_head_headsq", {"crop.lo=[8, 4, 10]", "crop.hi=[50, 60, 70]"}},
  };
  for (const Case& c : cases) {
    const Scene s = load_scene(regress_scene(c.scene), c.overrides);
    const pipelines::DatapathConfig cfg;
    const FunctionalResult one = render(s, cfg, true, 1);
    for (int t : {2, 3, 7}) {
      const FunctionalResult r = render(s, cfg, true, t);
      const std::string what = describe(c) + ", " + std::to_string(t) + " threads";
      EXPECT_EQ(r.codes, one.codes) << what;
      EXPECT_EQ(r.digest, one.digest) << what;
      expect_same_work(r.stats, one.stats, what);
      EXPECT_EQ(r.stats.samples_skipped_empty, one.stats.samples_skipped_empty) << what;
      EXPECT_EQ(r.stats.samples_computed, one.stats.samples_computed) << what;
    }
  }
}

TEST(GoldenThreads, AnyThreadCountGivesTheSameImageAndCounters) {
  VPSIM_REQUIRE_DATA(test::data_dir());
  // 48² images: each thread count splits the rows differently.
  for (const Case& c : std::vector<Case>{
           {"neghip", {"camera.image=[48, 48]"}},
           {"ironprot", {"camera.image=[48, 48]", "blend.mode=mip", "camera.azimuth=190"}},
           {"hydrogen",
            {"camera.image=[48, 48]", "early_ray_termination.enabled=true",
             "early_ray_termination.threshold=0.3"}}}) {
    const Scene s = load_scene(regress_scene(c.scene), c.overrides);
    for (bool ray : {false, true}) {
      GoldenStats st1;
      const Image one = ray ? render_raycast(s, &st1, 1) : render_golden(s, &st1, 1);
      for (int t : {2, 3, 7}) {
        GoldenStats st;
        const Image img = ray ? render_raycast(s, &st, t) : render_golden(s, &st, t);
        const std::string what =
            describe(c) + (ray ? " raycast, " : " golden, ") + std::to_string(t) + " threads";
        EXPECT_EQ(img.rgba, one.rgba) << what;
        EXPECT_EQ(img.depth, one.depth) << what;
        EXPECT_EQ(st.samples, st1.samples) << what;
        EXPECT_EQ(st.samples_skipped_ert, st1.samples_skipped_ert) << what;
        EXPECT_EQ(st.rays_terminated, st1.rays_terminated) << what;
      }
    }
  }
}

TEST(Threads, ACountBelowOneIsRefused) {
  VPSIM_REQUIRE_DATA(test::data_dir());
  const Scene s = load_scene(regress_scene("neghip"));
  for (int t : {0, -3}) {
    test::expect_error("BadThreads", {std::to_string(t), "at least 1"},
                       [&] { render(s, pipelines::DatapathConfig{}, true, t); });
    test::expect_error("BadThreads", {std::to_string(t)}, [&] { render_golden(s, nullptr, t); });
    test::expect_error("BadThreads", {std::to_string(t)}, [&] { render_raycast(s, nullptr, t); });
  }
}

}  // namespace
}  // namespace vpsim
