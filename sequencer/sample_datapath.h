// SampleDatapath — the functions of the pipeline stages, on the data a sample's token
// carries from stage register to stage register (SampleRegs). Each stage runs when the token
// enters the stage's first register (pipelines::TimedPipelines calls back), on what the stages
// before it produced, reading its tables from the table SRAMs:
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

#include <array>
#include <cstdint>

#include "pipelines/classifier.h"
#include "pipelines/compositor.h"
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
  bool drop = false;                    // a filter rejected the sample
  bool terminated = false;              // the ray ends with this sample
  pipelines::RayAccumulator acc;        // the compositor's result, written back at retire
};

class SampleDatapath {
 public:
  SampleDatapath(DatapathSetup& host, TableMemories& tables, const RecordLayout& layout);

  // Interpolation: records r00 (x0, y0), r01 (x1, y0), r10 (x0, y1), r11 (x1, y1), weights.
  void interpolate(SampleRegs& r, const ZRecord& r00, const ZRecord& r01, const ZRecord& r10,
                   const ZRecord& r11, std::int32_t wx, std::int32_t wy) const {
    const int wb = host_.wb;
    for (int k = 0; k < nc_; ++k)
      r.s[k] = static_cast<std::int32_t>(
          pipelines::lerp_code(pipelines::lerp_code(r00.c[k], r01.c[k], wx, wb),
                               pipelines::lerp_code(r10.c[k], r11.c[k], wx, wb), wy, wb));
  }
  void gradient(SampleRegs& r);
  void classify(SampleRegs& r);
  void correct_opacity(SampleRegs& r);
  void filter(SampleRegs& r) const;
  void shade(SampleRegs& r);
  // Compositing: `acc` is the ray accumulator as read; the result goes to r.acc.
  void composite(SampleRegs& r, const pipelines::RayAccumulator& acc) const;

  void run(StageKind k, SampleRegs& r) {
    switch (k) {
      case StageKind::Gradient:
        gradient(r);
        break;
      case StageKind::Classification:
        classify(r);
        break;
      case StageKind::OpacityCorrection:
        correct_opacity(r);
        break;
      case StageKind::Filters:
        filter(r);
        break;
      case StageKind::Shading:
        shade(r);
        break;
      case StageKind::Interpolation:
      case StageKind::Compositing:
        break;  // at issue / at the granted accumulator read
    }
  }

 private:
  DatapathSetup& host_;
  TableMemories& tables_;
  int nc_ = 1, ncol_ = 1;
  bool grad_ = false;
};

}  // namespace vpsim::sequencer
