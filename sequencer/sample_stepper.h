// SampleStepper — walks the sample slices of each section (x_s fastest, then y_s) and issues
// up to one sample per pipeline per cycle into the timed pipelines, with the data it reads.
//
// A section starts when a ray-accumulator set is free: the set's words are cleared (a flash
// clear: per-word valid bits, no cycles) and its termination bitmap starts with the bits of
// the rays that have no inside sample in the section set. Each slice starts when the
// z-interpolator has finished it. Rows are visited only over their inside span (space
// leaping). The stepper examines up to positions_per_cycle positions a cycle: a live ray's
// sample issues (interpolation: the fixed-point DDA position, the cell weights and the four
// z-slice buffer records around it), a terminated ray's position is skipped at the cost of
// its place in that budget (`stall_terminated` when a pipeline got nothing for it).
//
// A ray's next sample may issue only after its previous one has left the compositor
// (read-after-write interlock on the accumulator), which also makes the bitmap exact when the
// next sample is considered. The pipelines are pipelines::TimedPipelines: stage registers with
// valid/stall; a token's data (SampleRegs) travels with it from issue to retirement. When its
// accumulator read is granted (read port arbitration in the pipelines) the functions of the
// stages between interpolation and compositing run on its data, in stage order — they are pure
// functions of that data and of table SRAMs that do not change during a frame, so this gives
// the values each would give on its own stage's entry — and the compositor blends; on
// retiring it writes the accumulator back and, if the ray terminated, its bit of the bitmap. When
// the bitmap is full (every ray that meets the volume has terminated) the section ends: its
// remaining positions are counted as skipped by early termination, its remaining slices are dropped
// (FrameState::section_ended) and the VoxelStepper stops fetching its slabs.
//
// Depth unit (pipelines/depth_test.h; docs/cycle-model.md "Depth stamps"): a section starts
// only once its stamps are in the depth stamp buffer (DepthStamps); with a front colour layer
// its accumulators start from colour_in instead of empty (a ray it already terminates gets its
// bit at once). A live ray's sample is tested where it would issue (after the interlock): one
// that fails is counted as processed and does not enter a pipeline (it takes its place in the
// positions budget), and one the stop rule ends sets the ray's termination bit, so the
// bitmap skips its later positions and ends the section once every ray is done. With a
// written depth buffer each ray also has a word of the depth record SRAM (a side field of its
// accumulator word: same address, same bank, read with the compositor's granted accumulator
// read and written back with it at retire): cleared to "nothing recorded" at the section's
// start, updated by the write filters (pipelines::depth_record) on every composited sample,
// and read by the pixel writer, which writes the codes back to board memory.
#pragma once

#include <cstdint>
#include <memory>
#include <ostream>
#include <vector>

#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/depth_stamps.h"
#include "sequencer/frame_state.h"
#include "sequencer/sample_datapath.h"
#include "sequencer/sample_geometry.h"
#include "sequencer/table_memories.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

struct SectionDone {
  int section = 0;
  int set = 0;      // the ray-accumulator set holding its rays
  Cycle ready = 0;  // cycle from which its ray accumulators are final
};

class SampleStepper {
 public:
  SampleStepper(const ChipConfig& cfg, FrameState& f, const SampleGeometry& geo,
                DatapathSetup& host, const SceneUnits& units, TableMemories& tables,
                const RecordLayout& layout, rtl::DataSram<ZRecord>& zslices);
  // One core cycle: the pipelines move (retiring samples), then up to one sample enters each
  // pipeline that can accept. `upstream` is the z-interpolator's state (the cause when
  // starved). Finished sections are appended to `out`. Returns whether anything moved.
  bool tick(Cycle c, Cause upstream, std::vector<SectionDone>& out);
  bool done() const { return section_ >= f_.plan->sections.size() && pipes.empty(); }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;
  void set_errors(rtl::ModelErrors* e) {
    errors_ = e;
    accumulators.set_errors(e);
    if (records_) records_->set_errors(e);
  }
  void set_clock(const Cycle* now) {
    accumulators.set_clock(now);
    if (records_) records_->set_clock(now);
  }
  // The host has loaded the table SRAMs.
  void tables_loaded() { dp_.tables_loaded(); }
  // The depth unit's stamp buffer (its tests and colour_in; nullptr or off: none).
  void set_depth(DepthStamps* d);
  // The depth record SRAM (nullptr unless a depth buffer is written).
  rtl::DataSram<pipelines::DepthRecord>* records() { return records_.get(); }
  const std::uint64_t& shaded_zero_gradient() const { return dp_.shaded_zero_gradient; }
  const std::uint64_t& xy_lerps() const { return dp_.xy_lerps; }

  UnitCycles cycles;                 // the stepper itself
  std::vector<UnitCycles> pipeline;  // per pipeline
  // samples: processed as the VP1000 would (with space leaping, the positions of rows left
  // out count here or in skipped_ert as their rays' state says, see AccumulatorSet::pending).
  std::uint64_t samples = 0, skipped_ert = 0, skipped_leap = 0, rays_terminated = 0;
  // Space leaping: rows left out whole or shortened and whole slices left out as the stepper
  // passes them, and their inside positions (counted in samples or skipped_ert as well).
  std::uint64_t leap_rows = 0, leap_trims = 0, leap_slices = 0, leap_positions = 0;
  // Of leap_positions, those left out for their cut-plane weight 0 (the others lie in clear
  // blocks of the space-leaping bitmap).
  std::uint64_t leap_cut_positions = 0;
  std::uint64_t slices_sampled = 0, sections_done = 0;
  // Sections ended early by a full termination bitmap: by ERT, and by the depth stop rule (at
  // least one of its rays stopped by it: kEndedByDepth).
  std::uint64_t sections_ended = 0, sections_ended_depth = 0;
  // Positions a section ended early did not visit: of sections ended by the depth stop rule
  // they are counted in skipped_depth, else in skipped_ert.
  // Depth unit: samples that failed the test, rays the stop rule ended, positions of those
  // rays passed, cycles a section start waited for its stamps.
  std::uint64_t samples_failed_depth = 0, rays_stopped_depth = 0, skipped_depth = 0;
  std::uint64_t depth_stall_cycles = 0;
  // Near-bound skipping: slices left out in front of their section's near bound, rows of the
  // later slices left out for it as the stepper passes them, and the inside positions of both
  // of rays live when the chip without the skipping would have examined them (in samples and
  // samples_failed_depth as well).
  std::uint64_t near_slices = 0, near_rows = 0, near_samples = 0;
  pipelines::TimedPipelines pipes;
  rtl::DataSram<pipelines::RayAccumulator> accumulators;  // two sets
  rtl::Sram bitmap;

 private:
  // Ray-accumulator set state: the section using it, samples in flight, per-ray bits.
  struct AccumulatorSet {
    int section = -1;
    std::uint32_t tag = 0;   // its words' owner tag (section + 1)
    std::uint64_t base = 0;  // the word of its ray 0
    std::uint64_t in_flight = 0;
    bool issued_all = false;
    bool finished = false;  // every sample retired; waiting to be handed over in order
    Cycle ready = 0;
    int rays = 0, bits_set = 0;                // rays of the section; termination bits set
    std::unique_ptr<bool[]> terminated, busy;  // termination bitmap, sample in flight
    std::unique_ptr<bool[]> stopped;           // terminated by the depth stop rule
    bool any_stopped = false;                  // some ray of the section was
    // Space leaping: per ray, the positions left out since its last issued sample. They are
    // processed samples if the ray had not terminated by then, else skipped by termination;
    // the interlock makes that known when the ray's next sample issues, and at the section's
    // end (every sample retired).
    std::unique_ptr<std::uint32_t[]> pending;
    // Of pending, the positions of rows left out for the near bound: failed samples if the
    // ray had not terminated by then.
    std::unique_ptr<std::uint32_t[]> pending_failed;
  };
  bool start_section(Cycle c);
  void start_row();
  void step_x(int n);
  // Walks to the next sample that can issue; false with the cause when there is none.
  bool next_sample(Cause upstream, std::size_t& ray, Cause& cause, int& budget);
  void issue(int p, std::size_t ray);
  // A sample's registers at issue: the flags of the later stages cleared, its depth; then its
  // interpolation from its four records (and its classification when that decides alpha).
  static void clear_regs(SampleRegs& r, std::int64_t depth);
  void interpolate(SampleRegs& r, const ZRecord* const (&q)[4], std::int32_t wx, std::int32_t wy);
  // tick's steady state in the row's clean part of a slice whose footprint's words are all
  // inside the z-slice buffer (zinside_), without cut planes: the samples of
  // positions x_s .. x_s + n - 1 issued into pipelines 0 .. n - 1 as issue() would issue
  // them, with the run's invariants loaded once; returns how many it issued (fewer than n
  // when a sample's z-slice reads are refused: that one and the rest are issue()'s).
  int issue_run(int n);
  template <class Pf, class Wb>
  int issue_run_at(int n, Pf pf, Wb wb);
  // The z-slice buffer addresses of cells (i0, i1) of cx and cy in a slice's half whose cell
  // (0, 0) is word `origin` (mod 2^64) with rows `pitch` words apart (zorigin_, zpitch_).
  static void cell_addresses(std::uint64_t origin, std::uint64_t pitch,
                             const pipelines::CellWeight& cx, const pipelines::CellWeight& cy,
                             std::uint64_t (&a)[4]);
  // The accumulator bank of ray `ray` within its set.
  std::size_t bank_of(std::size_t ray) const {
    return bank_mask_ ? (ray & bank_mask_) : ray % std::size_t(banks_);
  }
  // A sample's four records of cells cx, cy (border cells, the footprint test, the tagged
  // reads); false, with the model error reported, when a cell is outside the footprint.
  [[gnu::noinline]] bool read_cells(pipelines::CellWeight cx, pipelines::CellWeight cy,
                                    const ZRecord* (&q)[4]);
  // The depth test of the current position's sample (ray `ray`): true when it passes; else
  // the position is passed (counted, the ray's bit set by the stop rule).
  bool depth_pass(std::size_t ray, int& budget);
  // A row of the pipelines' tokens (bit p of mask: row[p]) granted their accumulator reads,
  // in pipeline order: the later stages and the compositor run.
  void grant_row(const pipelines::Token* row, std::uint64_t mask);
  // A row of tokens leaving the compositor in cycle c, in pipeline order: the write-backs.
  void retire_row(const pipelines::Token* row, std::uint64_t mask, Cycle c);
  // The pipelines' cycle with its retirements and grants pipeline by pipeline (without the
  // interlock, see tick); whether a sample retired.
  [[gnu::noinline]] bool advance_in_order(Cycle c);
  void finish(AccumulatorSet& a, Cycle ready);
  // The write filters on a composited sample: `a` its alpha, `acc` the ray's alpha after it.
  void record(SampleRegs& r, std::int64_t a, std::int64_t acc) const;
  void end_section_early();
  // Space leaping: the rows of the current section's slices left out whole (before slice
  // `upto` of the section), one examined position per row with inside samples; false when
  // the budget ran out first.
  bool leap_slices_before(std::size_t upto, int& budget);
  // Leaves out the positions of `sp` (pending their rays' state); `near`: a row left out for
  // the near bound (failed samples, not leaped ones).
  void leave_out(const RowSpan& sp, std::ptrdiff_t row_base, bool near = false);
  // The pending positions of ray `ray` of set `a` that count as processed (its state is
  // known: live): the near rows' among them as failed samples.
  void settle_live(AccumulatorSet& a, std::size_t ray);
  void model_error(const std::string& m);
  const ChipConfig& cfg_;
  FrameState& f_;
  const SampleGeometry& geo_;
  DatapathSetup& host_;
  SampleDatapath dp_;
  rtl::DataSram<ZRecord>& zbuf_;
  ZRecord border_{};  // the border register (DatapathSetup::border_record)
  rtl::ModelErrors* errors_ = nullptr;
  std::uint32_t pure_ = 0;  // bit k: stage kind k is between interpolation and compositing
  std::vector<SampleRegs> regs_;     // the sample register file (one entry per token)
  std::vector<std::uint32_t> free_;  // free entries: free_[0, free_top_)
  std::size_t free_top_ = 0;
  // Position.
  std::size_t section_ = 0;
  bool active_ = false, have_slice_ = false;
  std::size_t slice_ = 0;  // within the section
  int zs_ = 0, ys_ = 0, xs_ = 0;
  RowSpan span_;    // the current inside span of the row
  RowSpans spans_;  // the row's inside spans (span_ is spans_.span[span_index_])
  RowSpan clean_;   // the row's samples that read no border cell and only footprint cells
  int span_index_ = 0;
  std::int64_t xv_ = 0, yv_ = 0, d_ = 0;  // DDA registers at (xs_, ys_, zs_)
  const SliceWork* work_ = nullptr;       // the current slice
  std::uint64_t zorigin_ = 0, zpitch_ = 0;  // its cell (0, 0)'s word (mod 2^64), row pitch
  std::uint32_t ztag_ = 0;                // its words' owner tag
  bool zinside_ = false;  // every cell of its footprint has a word inside the z-slice buffer
  int width_ = 0;                         // section width in rays
  int set_ = 0;                           // accumulator set of the current section
  std::size_t bank_mask_ = 0;      // banks - 1 when the bank count is a power of two (else 0)
  int banks_ = 1, bank_base_ = 0;  // banks per set; first bank of the current set
  std::ptrdiff_t row_base_ = 0;    // ray index of (x_s = 0) in the current row
  AccumulatorSet* set_state_ = nullptr;  // sets_[set_]
  bool* term_ = nullptr;           // the current set's termination bitmap and in-flight bits
  bool* busy_ = nullptr;
  AccumulatorSet sets_[2];
  bool end_early_ = false;  // the current section's bitmap became full
  // Parts of the current row left out, not yet passed.
  enum class RowCut { None, Ends, Whole, WholeNear };  // WholeNear: for the near bound
  RowCut row_cut_ = RowCut::None;
  RowSpan cut_[2];                    // those parts (space leaping)
  std::uint64_t cut_plane_part_ = 0;  // their positions of cut-plane weight 0
  std::size_t leap_next_ = 0;         // next entry of the section's leaped slices
  int leap_ys_ = 0;                   // its next row
  std::uint64_t seq_ = 0;             // tokens issued (issue order)
  bool leap_moved_ = false;           // rows were left out this cycle (progress)
  Cycle now_ = 0;
  int hand_over_ = 0;  // next section to hand to the pixel writer (sections go in order)
  Cause last_ = Cause::Idle;
  DepthStamps* stamps_ = nullptr;   // the depth unit's stamp buffer
  bool depth_on_ = false;           // samples can fail the depth test
  bool reads_[2] = {false, false};  // D0, D1 read from the stamp buffer
  bool layer_in_ = false;           // the accumulators start from colour_in
  Cycle stall_counted_ = kNever;    // the cycle depth_stall_cycles last counted
  std::unique_ptr<rtl::DataSram<pipelines::DepthRecord>> records_;  // written buffers' records
};

}  // namespace vpsim::sequencer
