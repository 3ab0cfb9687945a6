// FrameState — what the chip's units share during a frame: the section plan flattened into
// one fetch order (slabs) and one processing order (slices), the residency of every slab in
// the voxel slice buffer, and the two halves of the z-slice buffer. Units hand work to each
// other only through these counters, each written by one unit.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "sequencer/section_plan.h"
#include "sim/clock.h"

namespace vpsim::sequencer {

struct SlabState {
  int section = 0, slab = 0;
  std::uint32_t bursts = 0;  // bursts to fetch
  std::uint32_t sent = 0;    // sent to memory
  std::uint32_t done = 0;    // data arrived
  Tick ready_ps = 0;         // latest arrival so far
  bool resident(Tick now) const { return done == bursts && ready_ps <= now; }
};

struct SliceRef {
  int section = 0, slice = 0;
  int first_slab = 0, last_slab = 0;  // global slab indices
};

struct FrameState {
  const SectionPlan* plan = nullptr;
  std::vector<SlabState> slabs;      // global fetch order
  std::vector<SliceRef> slices;      // global processing order
  std::uint64_t slabs_released = 0;  // written by the z-interpolator, in fetch order
  // z-slice buffer halves holding finished slices: cycle each became readable.
  std::deque<Cycle> zslices;
  std::uint64_t max_slab_words = 0;  // voxel slice buffer words of one slab slot
  int accumulator_sets_busy = 0;
  // Owner of every burst the chip sent, by memory request id - first id: slab index, -1 for a
  // stamp write (the memory numbers accepted requests consecutively).
  std::vector<std::int32_t> burst_owner;  // taken by the SampleStepper, freed by the PixelWriter
};

}  // namespace vpsim::sequencer
