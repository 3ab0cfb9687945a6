// The face filter (sim/scene.h FaceFilter; docs/datapath.md "Face filter") in the three tiers:
// the exact sign test on chosen integers, the functional image against the golden computed in
// double from the scene at views the registers hold exactly, the chip bit-identical to the
// functional model, and the scene key's refusal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "pipelines/dda.h"
#include "pipelines/face_filter.h"
#include "sequencer/host/datapath_setup.h"
#include "sim/error.h"
#include "testbench/cycle/check/identity_check.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/exact_view.h"

namespace vpsim {
namespace {

TEST(FaceFilter, TheSignTestIsExact) {
  using pipelines::face_passes;
  const std::int64_t big = std::int64_t{1} << 43;
  const std::int32_t d[3] = {1 << 30, -(1 << 30), 1};
  // s = 2^30·2^43 - 2^30·2^43 + 1·1 = 1 > 0: front only (an int64 sum would overflow).
  EXPECT_TRUE(face_passes(FaceFilter::Front, d, big, big, 1));
  EXPECT_FALSE(face_passes(FaceFilter::Back, d, big, big, 1));
  // s = -1: back only.
  EXPECT_FALSE(face_passes(FaceFilter::Front, d, big, big, -1));
  EXPECT_TRUE(face_passes(FaceFilter::Back, d, big, big, -1));
  // s = 0 (a gradient across the ray, and a zero gradient): neither face.
  const std::int32_t across[3] = {5, 0, 0}, zero[3] = {0, 0, 0};
  for (const std::int32_t* g : {across, zero}) {
    EXPECT_FALSE(face_passes(FaceFilter::Front, g, 0, 3, 7));
    EXPECT_FALSE(face_passes(FaceFilter::Back, g, 0, 3, 7));
    EXPECT_TRUE(face_passes(FaceFilter::Off, g, 0, 3, 7));
  }
}

// Views whose sample positions are exact in the DDA registers (axis-aligned, one sample per
// voxel, pixel centres on voxel centres and half-voxels; asserted). There the interpolation
// weights are 0, 1/2 or 1, so the interpolated differences (three lerps, each at most one
// halving, with interp_extra_frac = 4 extra bits) are exact, the ray direction is exact, and
// the chip's integer sign equals the sign of the golden's exact dot product, zero included
// (the golden's tie rule absorbs its matrices' rounding). The face test then adds no error:
// the budget is the documented composite budget (docs/datapath.md, "Image-level budget":
// every channel <= 4 LSB, RMSE <= 0.35 LSB).
TEST(FaceFilter, AgainstTheGoldenWithinTheCompositeBudget) {
  // The same view of the volume mirrored in z by its correction matrix: z_v runs along its
  // voxel axis in one and against it in the other (asserted), so both signs of dzz are met.
  const std::string mirror = "correction=[[1,0,0,0],[0,1,0,0],[0,0,-1,31],[0,0,0,1]]";
  std::vector<bool> flips;
  for (const std::string& corr : {std::string(), mirror}) {
    auto view = [&](std::vector<std::string> more) {
      if (!corr.empty()) more.push_back(corr);
      return test::exact_view(more);
    };
    flips.push_back(sequencer::make_datapath_setup(default_scene(view({})), {}).view.flip[2]);
    const FunctionalResult off = render_functional(default_scene(view({})), {});
    std::uint64_t front_digest = 0;
    for (const char* face : {"front", "back"}) {
      for (const char* mode : {"blend.mode=front_to_back", "blend.mode=replace"}) {
        const Scene s = default_scene(view({std::string("filters.face=") + face, mode}));
        ASSERT_TRUE(test::exact_registers(s));
        const FunctionalResult f = render_functional(s, {});
        const ErrorStats e = compare_images(f.image, render_golden(s), 8, false);
        const char* what = corr.empty() ? "plain" : "mirrored";
        std::printf("[ figures  ] %s %s %s: max %.3f LSB, rmse %.4f LSB\n", what, face, mode,
                    e.max_lsb, e.rmse);
        EXPECT_LE(e.max_lsb, 4.0) << what << " " << face << " " << mode;
        EXPECT_LE(e.rmse, 0.35) << what << " " << face << " " << mode;
        EXPECT_NE(f.digest, off.digest) << face;  // the filter drops samples
        if (std::string(mode) == "blend.mode=front_to_back") {
          if (std::string(face) == "front")
            front_digest = f.digest;
          else
            EXPECT_NE(f.digest, front_digest);
        }
      }
    }
  }
  ASSERT_EQ(flips.size(), 2u);
  EXPECT_NE(flips[0], flips[1]);
}

// Front, back and zero partition the samples: per pixel, sum-and-count's count with the front
// filter plus the count with the back filter is at most the unfiltered count, and both
// filters keep some samples (the functional tier, at an oblique view).
TEST(FaceFilter, FrontAndBackCountsPartitionTheSamples) {
  std::vector<std::string> o = {"volume.phantom.size=[32,32,32]",
                                "camera.image=[48,48]",
                                "camera.azimuth=30",
                                "camera.elevation=20",
                                "blend.mode=sum_and_count",
                                "shading.enabled=false"};
  auto counts = [&](const char* face) {
    std::vector<std::string> v = o;
    if (face) v.push_back(std::string("filters.face=") + face);
    return render_functional(default_scene(v), {});
  };
  const FunctionalResult all = counts(nullptr), fr = counts("front"), bk = counts("back");
  std::uint64_t nf = 0, nb = 0, na = 0;
  for (std::size_t p = 0; p < all.codes.size() / 5; ++p) {
    const std::uint64_t a = all.codes[5 * p + 1], f = fr.codes[5 * p + 1], b = bk.codes[5 * p + 1];
    ASSERT_LE(f + b, a) << p;
    nf += f, nb += b, na += a;
  }
  std::printf("[ figures  ] samples: all %llu, front %llu, back %llu\n", (unsigned long long)na,
              (unsigned long long)nf, (unsigned long long)nb);
  EXPECT_GT(nf, 0u);
  EXPECT_GT(nb, 0u);
}

// The chip over the architectural configurations, at an oblique view (non-exact positions:
// the identity is bit for bit whatever the golden says).
TEST(CycleIdentity, FaceFilterOverArchitecturalConfigurations) {
  for (const char* face : {"filters.face=front", "filters.face=back"})
    EXPECT_GT(cycle_check::check_scene(default_scene(
                  {"volume.phantom.size=[36,32,40]", "camera.image=[48,48]", "camera.azimuth=30",
                   "camera.elevation=-20", "early_ray_termination.enabled=false", face})),
              0);
  // Without shading: the chip interpolates the differences for the filter alone.
  EXPECT_GT(
      cycle_check::check_scene(default_scene(
          {"volume.phantom.size=[36,32,40]", "camera.image=[48,48]", "camera.azimuth=120",
           "shading.enabled=false", "early_ray_termination.enabled=false", "filters.face=back"})),
      0);
}

// Empty-space skipping stays exact with the filter: a face-dropped sample is never composited,
// so it cannot be one a skip would have needed (MIP, unshaded interpolate-first: the MIP skip;
// front to back: the zero-alpha skip). Skipping on and off give identical codes and processed
// sample counts.
TEST(FaceFilter, SkippingIsExact) {
  for (const char* mode : {"blend.mode=mip", "blend.mode=front_to_back"})
    for (const char* face : {"filters.face=front", "filters.face=back"}) {
      const Scene s =
          default_scene({"volume.phantom.size=[40,36,32]", "camera.image=[56,56]",
                         "camera.azimuth=25", "camera.elevation=-15", "shading.enabled=false",
                         "classification.order=interpolate_first", mode, face});
      FunctionalOptions off;
      off.skip_empty = false;
      const FunctionalResult a = render_functional(s, {}), b = render_functional(s, {}, off);
      EXPECT_EQ(a.digest, b.digest) << mode << " " << face;
      EXPECT_EQ(a.stats.samples, b.stats.samples) << mode << " " << face;
      EXPECT_GT(a.stats.samples_skipped_empty, 0u) << mode << " " << face;  // the skip engaged
    }
}

TEST(FaceFilter, UnknownFaceIsRefusedNamingTheKey) {
  try {
    default_scene({"volume.phantom.size=[8,8,8]", "filters.face=sideways"});
    ADD_FAILURE() << "filters.face=sideways was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("face"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("front"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vpsim
