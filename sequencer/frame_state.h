// FrameState — what the chip's units share during a frame: the section plan flattened into
// one fetch order (slabs) and one processing order (slices), the residency of every slab in
// the voxel slice buffer, the two halves of the z-slice buffer, and the sections ended early
// by ray termination. Units hand work to each other only through these counters, each
// written by one unit.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "sequencer/section_plan.h"
#include "sim/clock.h"

namespace vpsim::sequencer {

// Why a section ended early (FrameState::section_ended): every ray terminated, and (depth) at
// least one of them by the depth stop rule (docs/cycle-model.md, "Early ray termination").
inline constexpr char kEndedByTermination = 1, kEndedByDepth = 2;

struct SlabState {
  int section = 0, slab = 0;
  std::uint32_t bursts = 0;  // bursts to fetch
  std::uint32_t sent = 0;    // sent to memory
  std::uint32_t done = 0;    // data arrived (written, or discarded when dropped)
  Tick ready_ps = 0;         // latest arrival so far
  bool dropped = false;      // its section ended early: unsent bursts are not sent
  bool resident(Tick now) const { return done == bursts && ready_ps <= now; }
};

struct SliceRef {
  int section = 0, slice = 0;
  int first_slab = 0, last_slab = 0;  // global slab indices
};

// A burst the chip sent, by memory request id - first id: the slab and the voxel slice
// buffer word it fills, or slab -1 for a pixel-writer stamp write, -2 for a depth stamp read
// (DepthStamps).
struct BurstOwner {
  std::int32_t slab = -1;
  std::uint32_t word = 0;  // word within the slab's slot
};

// A finished z-interpolated slice in one half of the z-slice buffer.
struct ZSliceReady {
  Cycle ready = 0;  // cycle it became readable
  std::uint32_t half = 0;
  std::uint64_t slice = 0;  // global slice index (its words' owner tag - 1)
};

struct FrameState {
  const SectionPlan* plan = nullptr;
  std::vector<SlabState> slabs;      // global fetch order
  std::vector<SliceRef> slices;      // global processing order
  std::vector<int> first_slice;      // per section: its first global slice index
  std::uint64_t slabs_started = 0;   // written by the VoxelStepper: slabs opened or skipped
  std::uint64_t slabs_released = 0;  // written by the z-interpolator, in fetch order
  std::deque<ZSliceReady> zslices;   // z-slice buffer halves holding finished slices
  std::uint64_t max_slab_words = 0;  // voxel slice buffer words of one slab slot
  std::uint64_t slots = 1;           // slab slots: k + 1
  int accumulator_sets_busy = 0;
  std::uint64_t sections_written = 0;   // written by the PixelWriter: sections written out
  std::vector<BurstOwner> burst_owner;  // by memory request id - first id
  // Sections the SampleStepper ended because every ray had terminated (its termination
  // bitmap full), by cause (kEndedByTermination, kEndedByDepth; 0: not ended); the
  // VoxelStepper drops their unsent bursts, the z-interpolator their slices.
  std::vector<char> section_ended;
};

}  // namespace vpsim::sequencer
