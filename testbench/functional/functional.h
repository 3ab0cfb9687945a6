// The functional bit-true renderer (tier 2, ARCHITECTURE §3): the pure stage functions of
// pipelines/ called in a fixed order, no timing.
//
// Traversal is the golden shear-image renderer's (paper Fig. 6): for each sample slice z_s
// (front to back; back to front for BackToFront) the voxelStepper z-interpolates the two
// voxel slices around z_v into a slice buffer, and the sampleStepper walks the slice's
// footprint x_s fastest, then y_s, with fixed-point DDA positions built from the increments
// of sequencer/host ViewSetup (R⁻¹, Eq. 7), interpolating bilinearly in x_v, y_v.
// docs/functional.md describes the renderer, docs/datapath.md every signal.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipelines/datapath.h"
#include "sim/image.h"
#include "sim/scene.h"

namespace vpsim {

struct FunctionalStats {
  uint64_t samples = 0;              // inside samples processed
  uint64_t samples_skipped_ert = 0;  // inside samples of rays that had terminated
  // Of `samples` (which count what the chip processes, skipped or not): those the renderer
  // left out because their block's bound proves they change nothing (nothing interpolated,
  // docs/functional.md "Skipping"), and those it computed in full (every channel
  // interpolated, the whole per-sample pipeline). The rest had their key channel alone
  // interpolated and found alpha 0.
  uint64_t samples_skipped_empty = 0;
  uint64_t samples_computed = 0;
  uint64_t rays = 0;
  uint64_t rays_terminated = 0;
  // Depth buffers (docs/functional.md, "Depth buffers"): samples of `samples` that failed the
  // depth test (not blended), inside samples of rays the depth stop rule had ended (not in
  // `samples`), and those rays.
  uint64_t samples_failed_depth = 0;
  uint64_t samples_skipped_depth = 0;
  uint64_t rays_stopped_depth = 0;
  uint64_t shaded = 0;  // samples through gradient correction and illumination
  // Shaded samples with alpha > 0 whose corrected gradient is zero while a diffuse or
  // specular term applies: lit by the emissive term only (pipelines::lit_by_direction).
  uint64_t shaded_zero_gradient = 0;
  uint64_t xy_multiplies = 0;        // lerp multiplies of the x,y bilinear stage
  uint64_t z_multiplies = 0;         // lerp multiplies of the voxelStepper
  uint64_t gradient_multiplies = 0;  // gradient-correction multiplies (6 or 3 per shaded)
  int slices = 0;
  double seconds = 0.0;
};

struct FunctionalResult {
  Image image;  // output codes as values (code / (2^bits - 1)); depth code / (2^24 - 1)
  // Output codes per pixel: R, G, B, A (output_bits each; sum-and-count: sum, count, 0, 0)
  // and the depth code (0xFFFFFF... for rays that recorded no depth: the far-plane code).
  std::vector<uint64_t> codes;
  uint64_t digest = 0;  // FNV-1a 64 of `codes` (then of written depth buffers' codes, if any)
  // The depth buffers D0, D1 after the frame, 24-bit codes, when the scene writes them.
  std::vector<uint32_t> depth_written[2];
  FunctionalStats stats;
};

// Renderer options that do not change the image (docs/functional.md): empty-space skipping
// (off only to check that it is bit-exact) and the number of threads (0 refused).
struct FunctionalOptions {
  bool skip_empty = true;
  int threads = 1;
};

FunctionalResult render_functional(const Scene& scene, const pipelines::DatapathConfig& config,
                                   const FunctionalOptions& options = {});

// The image, digest and metadata of output codes (5 per pixel, as FunctionalResult::codes):
// how both bit-true tiers turn their codes into the image's values (code / (2^bits - 1);
// sum-and-count: sum / 4095 and the count; depth code / (2^depth_bits - 1)). Stats are left
// empty.
FunctionalResult result_from_codes(std::vector<uint64_t> codes, const Scene& scene,
                                   const pipelines::DatapathConfig& config);
// The same for a width x height image (sum_and_count: the blend mode's two fields).
FunctionalResult result_from_codes(std::vector<uint64_t> codes, int width, int height,
                                   bool sum_and_count, const pipelines::DatapathConfig& config);

// The depth buffers D0, D1 after the frame (24-bit codes per pixel; an empty one is not
// written) into `res`: FunctionalResult::depth_written, the image's depth_written values
// (code / (2^24 - 1)), and the digest, which goes on over their codes after the image's (D0's
// first; a frame that writes none keeps its digest). The vectors are moved from.
void attach_depth_written(FunctionalResult& res, std::vector<uint32_t> (&written)[2]);

// Hex form of a digest (16 digits).
std::string digest_hex(uint64_t digest);

// ---- Error against a reference ---------------------------------------------------------

struct ErrorStats {
  double mae = 0.0;      // mean |Δ| over all RGBA values, in output LSB
  double rmse = 0.0;     // in output LSB
  double psnr = 0.0;     // dB, peak = 2^bits - 1 LSB (inf when identical)
  double max_lsb = 0.0;  // largest |Δ| in output LSB
  int max_x = 0, max_y = 0, max_channel = 0;
  double lsb = 255.0;  // LSB per unit of value used for the figures
};

// `test` against `reference` (same size), in LSB of `bits`-bit output channels; for
// sum-and-count images (`sum_and_count`) the sum channel is compared in 12-bit alpha LSB and
// the count exactly. Optionally writes a grey error image: |Δ| (max over channels) · gain.
ErrorStats compare_images(const Image& test, const Image& reference, int bits, bool sum_and_count,
                          Image* error_image = nullptr, double gain = 16.0);

// Per-stage attribution: the functional image re-rendered with one stage at a time in its
// exact form; each stage's share is the fraction of the squared error it removes.
struct StageShare {
  std::string stage;
  std::string description;
  ErrorStats error;    // with that stage exact
  double share = 0.0;  // (RMSE_full² - RMSE_exact²) / RMSE_full²
};
std::vector<StageShare> attribute_error(const Scene& scene, const pipelines::DatapathConfig& base,
                                        const Image& reference, const ErrorStats& full);

// The stage names attribute_error uses and the config change each stands for.
std::vector<std::string> attribution_stages();
pipelines::DatapathConfig exact_stage(const pipelines::DatapathConfig& base,
                                      const std::string& stage);

}  // namespace vpsim
