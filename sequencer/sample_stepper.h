// SampleStepper — walks the sample slices of each section (x_s fastest, then y_s) and issues
// up to one sample per pipeline per cycle into the timed pipelines.
//
// A section starts when a ray-accumulator set is free; each slice starts when the
// z-interpolator has finished it (the payload then z-interpolates it: prepare_slice). Rows
// are visited only over their inside span (space leaping); samples of terminated rays are
// skipped at no cost (termination bitmap). A ray's next sample may issue only after its
// previous one has left the compositor (read-after-write interlock on the accumulator),
// which also makes the bitmap exact when the next sample is considered. The pipelines are
// pipelines::TimedPipelines: stage registers with valid/stall; a pipeline whose input
// register is held (back-pressure from the ray-accumulator bank ports) takes no sample that
// cycle. The compositor writes the termination bitmap when a sample retires.
#pragma once

#include <cstdint>
#include <memory>
#include <ostream>
#include <vector>

#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/datapath_payload.h"
#include "sequencer/frame_state.h"
#include "sequencer/sample_geometry.h"
#include "sequencer/table_memories.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

struct SectionDone {
  int section = 0;
  Cycle ready = 0;  // cycle from which its ray accumulators are final
};

class SampleStepper {
 public:
  SampleStepper(const ChipConfig& cfg, FrameState& f, const SampleGeometry& geo,
                DatapathPayload& payload, const SceneUnits& units, TableMemories& tables);
  // One core cycle: the pipelines move (retiring samples), then up to one sample enters each
  // pipeline that can accept. `upstream` is the z-interpolator's state (the cause when
  // starved). Finished sections are appended to `out`. Returns whether anything moved.
  bool tick(Cycle c, Cause upstream, std::vector<SectionDone>& out);
  bool done() const { return section_ >= f_.plan->sections.size() && pipes.empty(); }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;

  UnitCycles cycles;                 // the stepper itself
  std::vector<UnitCycles> pipeline;  // per pipeline
  std::uint64_t samples = 0, skipped_ert = 0, skipped_leap = 0, rays_terminated = 0;
  std::uint64_t slices_sampled = 0, sections_done = 0;
  pipelines::TimedPipelines pipes;
  rtl::Sram accumulators, bitmap;

 private:
  // Ray-accumulator set state: the section using it, samples in flight, per-ray bits.
  struct AccumulatorSet {
    int section = -1;
    std::uint64_t in_flight = 0;
    bool issued_all = false;
    bool finished = false;  // every sample retired; waiting to be handed over in order
    Cycle ready = 0;
    std::unique_ptr<bool[]> terminated, busy;  // termination bitmap, sample in flight
  };
  bool start_section(Cycle c);
  void start_row();
  // Walks to the next sample that can issue; false with the cause when there is none.
  bool next_sample(Cause upstream, std::size_t& ray, Cause& cause);
  void retire(const pipelines::Token& t, Cycle c);
  void finish(AccumulatorSet& a, Cycle ready);
  const ChipConfig& cfg_;
  FrameState& f_;
  const SampleGeometry& geo_;
  DatapathPayload& payload_;
  TableMemories& tables_;  // lookups of the samples that enter the pipelines
  // Position.
  std::size_t section_ = 0;
  bool active_ = false, have_slice_ = false;
  std::size_t slice_ = 0;  // within the section
  int zs_ = 0, ys_ = 0, xs_ = 0;
  RowSpan span_;
  int width_ = 0;                  // section width in rays
  int set_ = 0;                    // accumulator set of the current section
  std::size_t bank_mask_ = 0;      // banks - 1 when the bank count is a power of two (else 0)
  int banks_ = 1, bank_base_ = 0;  // banks per set; first bank of the current set
  std::ptrdiff_t row_base_ = 0;    // ray index of (x_s = 0) in the current row
  bool* term_ = nullptr;           // the current set's termination bitmap and in-flight bits
  bool* busy_ = nullptr;
  AccumulatorSet sets_[2];
  Cycle now_ = 0;
  int hand_over_ = 0;  // next section to hand to the pixel writer (sections go in order)
  Cause last_ = Cause::Idle;
};

}  // namespace vpsim::sequencer
