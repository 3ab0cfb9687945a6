// SampleDatapath — the functions of the pipeline stages, on the data a sample's token
// carries from stage register to stage register (SampleRegs), each on what the stages before
// it produced, reading its tables from the table SRAMs (the SampleStepper runs interpolation at
// issue and the others, in stage order, when the token's accumulator read is granted):
//
//   interpolation      (at issue) the 2x2 z-slice buffer records around (x_v, y_v), bilinear
//                      in x then y: every channel
//   gradient           gradient correction G (Eq. 10), block normalisation, relative magnitude
//   classification     lookup table(s) and combining units (interpolate-first), or the
//                      interpolated RGBA with the opacity-weighting divider (classify-first);
//                      gradient-magnitude modulation of opacity and of the shading factors
//   opacity_correction the opacity-correction table
//   filters            gradient-magnitude and sample-alpha ranges
//   shading            reflectance maps, material, Phong combination
//   compositing        (when its ray-accumulator read is granted) the accumulated-alpha
//                      filter and the blend into the accumulator; written back at retire
//
// The stage functions are those of pipelines/ (the same pure functions the functional tier
// calls); what is the chip's own is the decomposition into stages, the order of the reads and
// writes, and the data's path through the SRAMs. docs/datapath.md gives every width.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "pipelines/classifier.h"
#include "pipelines/compositor.h"
#include "pipelines/depth_test.h"
#include "pipelines/interpolate.h"
#include "sequencer/host/datapath_setup.h"
#include "sequencer/table_memories.h"
#include "sequencer/z_interpolator.h"

namespace vpsim::sequencer {

enum class StageKind : std::uint8_t {
  Interpolation,
  Gradient,
  Classification,
  OpacityCorrection,
  Filters,
  Shading,
  Compositing
};
StageKind stage_kind(const std::string& name);  // "interpolation", ... (BadParam otherwise)
constexpr std::uint32_t stage_bit(StageKind k) { return 1u << static_cast<int>(k); }

// The values a sample's stage registers hold.
struct SampleRegs {
  std::int32_t s[kMaxChannels] = {};  // interpolated channels
  pipelines::Rgba c{};                // colour and alpha
  std::int64_t depth = 0;             // depth DDA value
  std::array<std::int32_t, 3> n{};    // block-normalised corrected gradient
  int shift = 0;
  bool nonzero = false;
  std::int64_t u = 0;                   // relative gradient magnitude
  std::int64_t fe = 0, fd = 0, fs = 0;  // modulation factors of the shading terms
  std::int64_t cut = 0;                 // cut-plane weight (color_frac bits), set at issue
  bool drop = false;                    // a filter rejected the sample
  bool terminated = false;              // the ray ends with this sample
  bool classified = false;              // classification done at issue (inert samples)
  bool inert = false;                   // alpha 0 where that leaves the ray unchanged
  pipelines::RayAccumulator acc;        // the compositor's result, written back at retire
  pipelines::DepthRecord rec;           // the ray's write-filter record, written back at retire
};

// Inert samples (a simulation speed-up, `sim.inert_samples: skip`, never a change of what is
// modelled): under opacity-weighted front-to-back or back-to-front compositing with the
// first-non-zero depth rule (and a termination threshold above 0), a sample whose classified
// alpha is 0 leaves its ray's accumulator exactly as it was: colour and alpha gain round(0 · x)
// = 0, no depth is recorded, the threshold test gives what it gave before, and opacity
// correction, modulation and the filters keep a 0 at 0 or drop the sample, which also leaves
// it unchanged. Such a sample is classified at issue (its colour channels are then not
// interpolated) and the stages after skip its arithmetic, but every stage register, port,
// SRAM read and write and counter is what the full computation makes: images, cycles and
// counters are identical with `sim.inert_samples: compute` (cycle_identity tests both).
class SampleDatapath {
 public:
  SampleDatapath(DatapathSetup& host, TableMemories& tables, const RecordLayout& layout,
                 bool skip_inert);
  // Whether a sample's alpha is known at issue and alpha 0 makes it inert.
  bool early_classify() const { return early_; }
  // At issue: the channels alpha needs (the value, the field values, or the interpolated
  // alpha), then classification; false (inert) when alpha is 0, else the remaining channels
  // are interpolated too.
  void interpolate_early(SampleRegs& r, const ZRecord& r00, const ZRecord& r01, const ZRecord& r10,
                         const ZRecord& r11, std::int32_t wx, std::int32_t wy) {
    // One field (zero_below_ > 0): a lerp rounds a number between its operands' codes·2^wb to
    // a code between them, so the value lies between the least and greatest of the records'.
    // When all values up to the greatest have alpha 0 the sample is inert whatever its weights
    // and its value is not needed (no stage reads an inert sample's channels; the records were
    // read, tags checked, before: no fault is skipped). Else it is interpolated and tested.
    const auto top = std::max({static_cast<std::uint32_t>(r00.c[0]),
                               static_cast<std::uint32_t>(r01.c[0]),
                               static_cast<std::uint32_t>(r10.c[0]),
                               static_cast<std::uint32_t>(r11.c[0])});
    if (top < zero_below_) {
      xy_lerps += std::uint64_t(kBilinearLerps * nc_);  // every channel's, as the hardware makes
      inert_by_table(r);
      return;
    }
    interpolate_cell(r, r00, r01, r10, r11, wx, wy);
  }
  // The table reads the stages after classification make for an inert sample, counted at
  // issue (the stages then skip it altogether; the totals are the same): the modulation
  // factor, the opacity-correction entry of alpha 0 (which is 0) and the reflectance-map
  // texels.
  void count_inert() {
    if (host_.need_magnitude && host_.gm.any()) tables_.count_gm();
    if (host_.correct) tables_.count_opacity();
    if (host_.shade) tables_.count_texels(std::uint64_t(texels_));
  }
  // After the host's table load: for one field classified after interpolation, the set of
  // interpolated values whose table entry has alpha 0 (a cache of what the LUT SRAM returns,
  // so that an inert sample's lookup is a bit test; the lookup is still counted).
  void tables_loaded();

  // Interpolation: records r00 (x0, y0), r01 (x1, y0), r10 (x0, y1), r11 (x1, y1), weights.
  // The channel count as a constant (1, 4 or 7: RecordLayout): one channel (an unshaded
  // scene's value) inline where the sample stepper issues, the wider records out of line.
  void interpolate(SampleRegs& r, const ZRecord& r00, const ZRecord& r01, const ZRecord& r10,
                   const ZRecord& r11, std::int32_t wx, std::int32_t wy) {
    if (nc_ == 1)
      bilinear_range<0, 1>(r, r00, r01, r10, r11, wx, wy);
    else
      interpolate_wide(r, r00, r01, r10, r11, wx, wy);
  }
  // Compositing: `acc` is the ray accumulator as read; the result goes to r.acc.
  void composite(SampleRegs& r, const pipelines::RayAccumulator& acc);
  // Composited shaded samples with alpha > 0 and a zero gradient while a diffuse or specular
  // term applies (lit by the emissive term only; pipelines::lit_by_direction).
  std::uint64_t shaded_zero_gradient = 0;
  // Lerps per bilinear interpolation of one channel: two in x, one in y.
  static constexpr int kBilinearLerps = 3;
  // Channel lerps (one multiply each) of the bilinear interpolation: kBilinearLerps per
  // channel of the record per issued sample. An inert sample's colour channels, which the
  // model does not interpolate (sim.inert_samples: skip), are counted as the hardware makes
  // them, so the count is the same with compute.
  std::uint64_t xy_lerps = 0;

  // The stages of `stages` (bit stage_bit(k) for kind k) between interpolation and the
  // compositor, in StageKind's order (the pipeline's, ChipConfig::stages): each a test of its
  // bit rather than a dispatch per stage, in one call of the setup's form (stages_as).
  void run_stages(std::uint32_t stages, SampleRegs& r) { stages_(*this, stages, r); }

 private:
  // run_stages with the setup's choices, fixed for the datapath's life, as constants:
  // Magnitude = host_.need_magnitude (the gradient magnitude and the modulation table are
  // used), Shade = host_.shade. The stages' own tests of them then fold away; the stage
  // functions are the same.
  template <bool Magnitude, bool Shade>
  static void stages_as(SampleDatapath& d, std::uint32_t stages, SampleRegs& r);
  template <bool Magnitude>
  [[gnu::always_inline]] inline void gradient(SampleRegs& r);
  template <bool Magnitude>
  void classify(SampleRegs& r);
  void correct_opacity(SampleRegs& r);
  [[gnu::always_inline]] inline void filter(SampleRegs& r) const;
  template <bool Magnitude>
  void shade(SampleRegs& r);
  // Channels [First, Last) in x then y: pipelines::lerp_code with no extra bits,
  // a + w (b - a) with wb-bit weights, round half even; the default wb as a constant.
  template <int First, int Last>
  void bilinear_range(SampleRegs& r, const ZRecord& r00, const ZRecord& r01, const ZRecord& r10,
                      const ZRecord& r11, std::int32_t wx, std::int32_t wy) {
    pipelines::at_widths<pipelines::kDefaultWidths.weight_bits>(
        [&](auto wb) { bilinear_at<First, Last>(r, r00, r01, r10, r11, wx, wy, wb); }, host_.wb);
  }
  // Wb: int or pipelines::Width<N>.
  // Three or more channels four at a time by pipelines::bilinear4 (the same numbers as
  // bilinear_code's); a block of three takes lanes of the four channels at `base`, which lie
  // inside the record.
  template <int First, int Last, class Wb>
  void bilinear_at(SampleRegs& r, const ZRecord& r00, const ZRecord& r01, const ZRecord& r10,
                   const ZRecord& r11, std::int32_t wx, std::int32_t wy, Wb wb) {
    if constexpr (Last - First > 4) {
      bilinear_at<First, First + 4>(r, r00, r01, r10, r11, wx, wy, wb);
      bilinear_at<First + 4, Last>(r, r00, r01, r10, r11, wx, wy, wb);
      return;
    }
    xy_lerps += std::uint64_t(kBilinearLerps * (Last - First));  // the lerps below
    if constexpr (Last - First >= 3) {
      constexpr int base = std::min(First, kMaxChannels - 4);
      std::int32_t v[4];
      pipelines::bilinear4(r00.c + base, r01.c + base, r10.c + base, r11.c + base, wx, wy, wb, v);
      for (int k = First; k < Last; ++k) r.s[k] = v[k - base];
    } else {
      for (int k = First; k < Last; ++k)
        r.s[k] = pipelines::bilinear_code(r00.c[k], r01.c[k], r10.c[k], r11.c[k], wx, wy, wb);
    }
  }
  // interpolate of 4 or 7 channels.
  void interpolate_wide(SampleRegs& r, const ZRecord& r00, const ZRecord& r01, const ZRecord& r10,
                        const ZRecord& r11, std::int32_t wx, std::int32_t wy);
  // interpolate_early's interpolation, key channels first.
  void interpolate_cell(SampleRegs& r, const ZRecord& r00, const ZRecord& r01, const ZRecord& r10,
                        const ZRecord& r11, std::int32_t wx, std::int32_t wy);
  // Classification's colour and alpha: one field classified after interpolation inline, the
  // classify-first and several-field forms out of line.
  void classify_colour(SampleRegs& r) {
    if (host_.classify_first || host_.multi)
      classify_fields(r);
    else
      classify_one(r);
  }
  void classify_fields(SampleRegs& r);
  // classify_colour of one field classified after interpolation (neither classify-first nor
  // several fields).
  void classify_one(SampleRegs& r) {
    r.c = tables_.lut(0, std::size_t(host_.classifier.index(r.s[0])));
  }
  // One field: a sample whose value's table entry has alpha 0 (the lookup is counted).
  void inert_by_table(SampleRegs& r) {
    tables_.count_lut(0);
    r.classified = true;
    r.inert = true;
  }
  template <bool Magnitude>
  void modulate(SampleRegs& r);
  // shade's arithmetic with the reflectance and colour fractions rf, cf: each an int or a
  // pipelines::Width<N>.
  template <bool Magnitude, class Rf, class Cf>
  void shade_at(SampleRegs& r, Rf rf, Cf cf);
  DatapathSetup& host_;
  void (*stages_)(SampleDatapath&, std::uint32_t, SampleRegs&) = nullptr;  // a stages_as
  TableMemories& tables_;
  int nc_ = 1, ncol_ = 1;
  bool grad_ = false;
  bool early_ = false;                     // inert samples are detected at issue
  int key_first_ = 0, key_count_ = 1;      // the channels classification reads
  int texels_ = 4;                         // texels of each reflectance map per shaded sample
  std::vector<std::uint64_t> zero_alpha_;  // bit v: the table entry of value v has alpha 0
  std::uint32_t zero_below_ = 0;           // values below this all have alpha 0 (one field)
  std::uint64_t inert_lerps_ = 0;          // the lerps an inert sample's other channels make
};

}  // namespace vpsim::sequencer
