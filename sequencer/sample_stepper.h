// SampleStepper — walks the sample slices of each section (x_s fastest, then y_s) and issues
// up to one sample per pipeline per cycle into the timed pipelines.
//
// A section starts when a ray-accumulator set is free; each slice starts when the
// z-interpolator has finished it (the payload then z-interpolates it: prepare_slice). Rows
// are visited only over their inside span (space leaping); samples of terminated rays are
// skipped at no cost (termination bitmap). A ray's next sample may issue only after its
// previous one has left the compositor (read-after-write interlock on the accumulator),
// which also makes the bitmap exact when the next sample is considered. The pipelines are
// timed wrappers: a sample issued at cycle c retires at c + the sum of the stage latencies.
#pragma once

#include <cstdint>
#include <ostream>
#include <vector>

#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/datapath_payload.h"
#include "sequencer/frame_state.h"
#include "sequencer/sample_geometry.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

struct SectionDone {
  int section = 0;
  Cycle ready = 0;  // cycle by which its last sample has left the compositor
};

class SampleStepper {
 public:
  SampleStepper(const ChipConfig& cfg, FrameState& f, const SampleGeometry& geo,
                DatapathPayload& payload, bool gradients, bool shaded);
  // One core cycle. `upstream` is the z-interpolator's state (the cause when starved).
  // Finished sections are appended to `out`. Returns the number of samples issued.
  int tick(Cycle c, Cause upstream, std::vector<SectionDone>& out);
  bool done() const { return section_ >= f_.plan->sections.size(); }
  int latency() const { return latency_; }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;

  UnitCycles cycles;                 // the stepper itself
  std::vector<UnitCycles> pipeline;  // per pipeline
  std::uint64_t samples = 0, skipped_ert = 0, skipped_leap = 0, rays_terminated = 0;
  std::uint64_t slices_sampled = 0, sections_done = 0;
  rtl::Sram accumulators, bitmap;

 private:
  bool start_section(Cycle c, std::vector<SectionDone>& out);
  void start_row();
  const ChipConfig& cfg_;
  FrameState& f_;
  const SampleGeometry& geo_;
  DatapathPayload& payload_;
  int latency_ = 1;
  // Position.
  std::size_t section_ = 0;
  bool active_ = false, have_slice_ = false;
  std::size_t slice_ = 0;   // within the section
  std::size_t gslice_ = 0;  // global slice index of the next slice
  int zs_ = 0, ys_ = 0, xs_ = 0;
  RowSpan span_;
  int width_ = 0;  // section width in rays
  Cycle max_retire_ = 0;
  std::vector<std::uint8_t> term_;  // termination bitmap of the section
  std::vector<Cycle> retire_;       // per ray: cycle its last sample leaves the compositor
  Cause last_ = Cause::Idle;
};

}  // namespace vpsim::sequencer
