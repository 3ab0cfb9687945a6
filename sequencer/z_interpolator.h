// ZInterpolator — the VoxelStepper's compute half (paper §3.3): for each sample slice in
// processing order, once the slabs it reads are resident in the voxel slice buffer and a half
// of the double-buffered z-slice buffer is free, it reads the voxels of the slice's footprint
// from the voxel slice buffer, estimates gradients (central or forward differences of the
// gradient field, clamped at the volume's faces), classifies them when classification comes
// first, interpolates linearly in z between the two voxel slices around z_v, and writes one
// record per footprint cell into the free z-slice half. It takes
// max(ceil(voxels / voxels_per_cycle), ceil(words / voxel_slice_read_ports)) cycles, where
// words are the voxel slice buffer words the footprint covers in the slabs it reads, then
// releases the slabs no later slice needs.
//
// Record (z-slice buffer word): NCOL colour channels — the field value (interpolate-first,
// one field), the classified and opacity-weighted RGBA (classify-first) or the values of up
// to four fields (interpolate-first, several fields), each value with interp_extra_frac
// fraction bits — then, when the scene needs gradients, the three differences along the
// unpermuted axes with the same extra bits. docs/datapath.md has the widths.
//
// Reads come from the SRAM words as written by arriving bursts: a slab is decoded (every word
// read once, checked against its owner tag) the first time a slice needs it, and the decoded
// voxels are reused while the slab's slot still holds it (the slot's owner is checked at
// every slice that reads it), which is what re-reading the unchanged words would give. A
// slice whose section ended early (every ray terminated) is skipped.
#pragma once

#include <algorithm>
#include <cstdint>
#include <ostream>
#include <vector>

#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/frame_state.h"
#include "sequencer/host/datapath_setup.h"
#include "sequencer/table_memories.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

// A voxel slice buffer word: 16 bytes (one x16 BL8 burst).
struct VoxelWord {
  std::uint8_t b[16];
};

// A z-slice buffer word: one z-interpolated record.
inline constexpr int kMaxChannels = 7;
struct ZRecord {
  std::int32_t c[kMaxChannels];
};

// The record layout of a scene: colour channels and whether gradient channels follow.
struct RecordLayout {
  int ncol = 1;
  bool grad = false;
  int channels() const { return ncol + (grad ? 3 : 0); }
};

class ZInterpolator {
 public:
  ZInterpolator(const ChipConfig& cfg, FrameState& f, const DatapathSetup& host,
                const RecordLayout& layout, rtl::DataSram<VoxelWord>& voxels,
                const std::vector<std::uint32_t>& slot_owner, TableMemories& tables);
  bool tick(Cycle c, Tick now_ps) {
    now_ = c;
    // Inline, without a call: two cycles that change nothing but the count of the cycle.
    // Still waiting for a free z-slice half (the last cycle stopped there with no slice under
    // way), with nothing to skip or release: the cycle is the last one again.
    if (last_ == Cause::BufferFull && both_halves_full() && !next_slice_ended() &&
        !next_slab_free()) {
      cycles.add(Cause::BufferFull);
      return false;
    }
    // Inside a slice, not its last cycle, with no slab to release: step() would skip nothing
    // (a slice is under way), release nothing (the release_slab_early fault acts only when
    // some slab goes), report nothing, and count one more busy cycle.
    if (remaining_ > 1 && !next_slab_free()) {
      --remaining_;
      cycles.add(Cause::Busy);
      last_ = Cause::Busy;
      return true;
    }
    return step(c, now_ps);
  }
  bool done() const { return next_ >= f_.slices.size() && remaining_ == 0; }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;
  void set_errors(rtl::ModelErrors* e) {
    errors_ = e;
    buffer.set_errors(e);
  }

  UnitCycles cycles;
  std::uint64_t slices_made = 0, voxels_made = 0;
  // Channel lerps (one multiply each) made: every channel of every footprint cell of a slice
  // whose z_v lies between two voxel slices; a slice on a voxel slice takes its records as
  // they are and makes none.
  std::uint64_t z_lerps = 0;
  std::uint64_t port_limited_cycles = 0;  // cycles added by the voxel slice buffer's read ports
  // Of sections ended early, by ERT ([0]) and by the depth stop rule ([1]): slices skipped,
  // the busy cycles they would have taken.
  std::uint64_t slices_skipped[2] = {0, 0};
  std::uint64_t cycles_saved[2] = {0, 0};
  // The busy cycles slice `w` of the plan takes (its footprint over its slabs).
  std::uint64_t slice_cycles(const SliceWork& w) const {
    return slice_cost(w, SliceRef{0, 0, w.slab_first, w.slab_last}).cycles();
  }
  rtl::DataSram<ZRecord> buffer;  // the z-slice buffer: two halves

 private:
  // A slab as decoded from its slot: the voxel words of its layers along z_v, x_v fastest.
  struct DecodedSlab {
    std::uint32_t owner = 0;           // the slot owner it was decoded from (0: none)
    int x0 = 0, y0 = 0, w = 0, h = 0;  // permuted footprint of the layers
    int z0 = 0, layers = 0;            // permuted z of layer 0 and the layer count
    int zstep = 1;                     // permuted z of layer l = z0 + l * zstep
    std::vector<std::uint16_t> words;  // layers x h x w voxel words
  };
  // A permuted voxel plane, as a window into a decoded slab.
  struct PlaneView {
    const std::uint16_t* base = nullptr;
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1, w = 0;
  };
  // A slice's voxel slice buffer words read and the cycles of its computation and of the
  // buffer's read ports; it takes the larger (at least one).
  struct SliceCost {
    std::uint64_t words = 0, compute = 0, ports = 0;
    std::uint64_t cycles() const { return std::max<std::uint64_t>({compute, ports, 1}); }
  };
  SliceCost slice_cost(const SliceWork& w, const SliceRef& r) const;
  void start(const SliceRef& r, const SliceWork& w);
  void finish(Cycle c);
  void release();
  void release_slab();
  // Both z-slice halves hold a slice not yet sampled (f_.zslices.size() >= 2, the entries
  // being distinct slices) without the deque's size arithmetic: two entries differ in slice.
  bool both_halves_full() const {
    return !f_.zslices.empty() && f_.zslices.front().slice != f_.zslices.back().slice;
  }
  // Whether the oldest slab not yet released may go now (release()).
  bool next_slab_free() const {
    if (f_.slabs_released >= f_.slabs_started) return false;
    const SlabState& s = f_.slabs[f_.slabs_released];
    const bool ended = f_.section_ended[static_cast<std::size_t>(s.section)] != 0;
    return ended ? s.sent == s.done : last_slice_[f_.slabs_released] < next_;
  }
  // tick() past its inline fast paths.
  bool step(Cycle c, Tick now_ps);
  void skip_ended();
  // Whether the section of the next slice to start has ended early (skip_ended(); needs
  // next_ < f_.slices.size()).
  bool next_slice_ended() const {
    return f_.section_ended[static_cast<std::size_t>(f_.slices[next_].section)] != 0;
  }
  const DecodedSlab& decode(int slab);
  PlaneView plane(const SliceRef& r, int zv);
  // The records of the footprint of `w` at the voxel slice whose planes are given; record i
  // (x_v fastest) goes to out(i).
  template <class Out>
  void make_records(const SliceWork& w, const PlaneView* planes, Out&& out);
  template <int Kind, bool Grad, class Out>
  void records(const SliceWork& w, const PlaneView& pc, const PlaneView& pu, const PlaneView& pd,
               Out&& out);
  void model_error(const std::string& m);

  const ChipConfig& cfg_;
  FrameState& f_;
  const DatapathSetup& host_;
  RecordLayout layout_;
  rtl::DataSram<VoxelWord>& voxels_;
  const std::vector<std::uint32_t>& slot_owner_;
  TableMemories& tables_;
  rtl::ModelErrors* errors_ = nullptr;
  Cycle now_ = 0;
  std::uint32_t columns_per_word_ = 4;  // voxel columns (x, y) of one buffer word
  std::size_t next_ = 0;                // next slice to start
  std::uint64_t remaining_ = 0;
  std::uint32_t cur_voxels_ = 0;
  std::uint32_t half_ = 1;  // half the last slice went into
  std::uint64_t swaps_ = 0;
  Cause last_ = Cause::Idle;
  std::vector<DecodedSlab> decoded_;  // per slab slot
  // Per slab (fetch order): the global index of the last slice that reads it (release()).
  std::vector<std::size_t> last_slice_;
  // Per-word field values (pure functions of the word: FieldExtractor).
  std::vector<std::uint16_t> value_of_, grad_of_;
  std::vector<std::vector<std::uint16_t>> leaf_of_;
  std::vector<ZRecord> rec0_, rec1_;  // records of the two voxel slices
};

}  // namespace vpsim::sequencer
