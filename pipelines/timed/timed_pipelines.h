// TimedPipelines — the timed wrappers of the pipeline stages: N pipelines, each a chain of
// stage registers (a stage of latency L is L registers), one token per register, with a valid
// bit per register and a valid/stall handshake between neighbours.
//
// The stages are whatever the scene needs, in datapath order (the caller builds the list:
// stages a scene leaves off are not built and add no registers). One stage is the
// compositor: on entering it, a token reads its ray accumulator, which lives in one of
// `banks` ray-accumulator SRAM banks with one read port each; the compositor writes the
// result back `compositing latency` cycles later through the bank's write port. A token that
// does not get its bank's read port this cycle stays in the last register before the
// compositor (stall), and the stall travels upstream register by register: a register holds
// when the one after it holds a valid token, bubbles are squeezed out, and when no bubble is
// left the pipeline's input register holds and the pipeline cannot accept a sample
// (back-pressure on the SampleStepper). Inside the compositor nothing stalls: the write of a
// token happens a fixed number of cycles after its granted read, so two writes to one bank
// in one cycle would need two reads granted in one cycle, which arbitration forbids.
//
// Arbitration per bank and cycle: the oldest requesting token (lowest issue number) wins.
// Per cycle, advance() first moves every pipeline (retiring the tokens that leave the
// compositor), then the caller may issue() into each pipeline whose input register is free.
// Data: a token names its entry of the caller's sample register file, which holds the
// sample's values from issue to retirement. When a token's accumulator read is granted (it
// moves from the last register before the compositor into the compositor), advance() calls
// grant(token): the caller reads the accumulator there.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace vpsim::pipelines {

struct StageSpec {
  std::string name;  // "gradient", "interpolation", ..., "compositing"
  int latency = 1;   // registers (cycles) of the stage, >= 1
};

// A sample in flight. `ray` and `set` name its ray accumulator; `bank` its SRAM bank;
// `data` names the caller's register file entry holding the sample's data (the values the
// stage registers carry); `flags` is the caller's. (No character-typed members: stores through them
// would alias everything for the optimiser.)
struct Token {
  std::uint64_t seq = 0;  // issue order (arbitration priority: lower is older)
  std::uint32_t ray = 0;
  std::uint32_t bank = 0;
  std::uint32_t set = 0;
  std::uint32_t flags = 0;
  std::uint32_t data = 0;
};

struct PipelineCounters {
  std::uint64_t entered = 0;         // tokens accepted
  std::uint64_t retired = 0;         // tokens that left the compositor
  std::uint64_t input_held = 0;      // cycles the input register could not accept
  std::uint64_t port_conflicts = 0;  // cycles its compositor request lost arbitration
};

class TimedPipelines {
 public:
  // `stages` in order; `compositor` is the index of the stage whose entry reads the
  // accumulator (normally the last). `banks` accumulator banks (>= 1).
  TimedPipelines(int pipelines, std::vector<StageSpec> stages, int compositor, int banks);

  int pipelines() const { return n_; }
  int depth() const { return depth_; }  // registers per pipeline (sum of the latencies)
  int banks() const { return banks_; }
  const std::vector<StageSpec>& stages() const { return stages_; }

  // One cycle: calls retire(token) for each token leaving the compositor, grants the
  // accumulator read ports, moves every register that can move, and calls grant(token) for
  // each token that moved into the compositor. Afterwards can_accept(p) says whether
  // pipeline p's input register is free this cycle.
  template <class Grant, class Retire>
  void advance(Grant&& grant, Retire&& retire);
  bool can_accept(int p) const { return pipe_[static_cast<std::size_t>(p)].accept; }
  // Puts a token into pipeline p's input register (only after advance() and if can_accept).
  void issue(int p, const Token& t) {
    Slot& in = slot(p, 0);
    if (!can_accept(p) || in.valid) overrun(p);
    in.t = t;
    in.valid = true;
    ++in_flight_;
    ++c_[static_cast<std::size_t>(p)].entered;
  }
  // Whether any token is in flight.
  bool empty() const { return in_flight_ == 0; }
  std::uint64_t in_flight() const { return in_flight_; }

  // Waveforms and reports: whether register r (0 = input) of pipeline p holds a token, the
  // number of valid tokens in stage s, and whether p's input held this cycle.
  bool valid(int p, int r) const { return slot(p, r).valid; }
  int stage_occupancy(int p, int s) const;
  bool stalled(int p) const { return !can_accept(p); }
  const PipelineCounters& counters(int p) const { return c_[static_cast<std::size_t>(p)]; }
  void describe(std::ostream& os) const;

 private:
  struct Slot {
    Token t;
    bool valid = false;
  };
  struct PipeState {
    int head = 0;        // ring index of register 0
    bool accept = true;  // input register free this cycle
  };
  // Register r of pipeline p: a ring per pipeline, rotated by one per full shift.
  std::size_t index(int p, int r) const {
    int i = pipe_[std::size_t(p)].head + r;
    if (i >= depth_) i -= depth_;
    return std::size_t(p) * std::size_t(depth_) + std::size_t(i);
  }
  Slot& slot(int p, int r) { return ring_[index(p, r)]; }
  const Slot& slot(int p, int r) const { return ring_[index(p, r)]; }
  [[noreturn]] void overrun(int p) const;
  // A held token before the compositor: drains the compositor behind it and closes the
  // registers before it up to the nearest bubble; returns whether the input is free.
  bool hold(int p);

  int n_ = 0, depth_ = 0, banks_ = 1;
  int wait_reg_ = 0;  // the last register before the compositor (-1: compositor is first)
  std::vector<StageSpec> stages_;
  std::vector<int> stage_first_;  // first register of each stage
  std::vector<Slot> ring_;
  std::vector<PipeState> pipe_;
  // Per bank, this cycle's arbitration: claimed when the stamp is the epoch; oldest request.
  std::uint64_t epoch_ = 0;
  std::vector<std::uint64_t> bank_epoch_, bank_seq_;
  std::vector<int> bank_winner_;
  std::vector<PipelineCounters> c_;
  std::uint64_t in_flight_ = 0;
};

template <class Grant, class Retire>
void TimedPipelines::advance(Grant&& grant, Retire&& retire) {
  if (in_flight_ == 0) {  // nothing moves; every input register is free
    for (auto& ps : pipe_) ps.accept = true;
    return;
  }
  Slot* ring = ring_.data();
  // Arbitration for the accumulator read ports: the oldest request per bank wins. A bank is
  // claimed this cycle when its stamp equals the cycle's epoch; `conflict` records whether
  // any bank was asked for twice (otherwise every request is granted).
  ++epoch_;
  bool conflict = false;
  for (int p = 0; p < n_; ++p) {
    const Slot& w = ring[index(p, wait_reg_)];
    if (!w.valid) continue;
    const std::size_t b = w.t.bank;
    if (bank_epoch_[b] == epoch_) {
      conflict = true;
      if (w.t.seq >= bank_seq_[b]) continue;
    }
    bank_epoch_[b] = epoch_;
    bank_seq_[b] = w.t.seq;
    bank_winner_[b] = p;
  }
  // Move.
  for (int p = 0; p < n_; ++p) {
    const std::size_t pi = static_cast<std::size_t>(p);
    PipeState& ps = pipe_[pi];
    const int next_head = ps.head == 0 ? depth_ - 1 : ps.head - 1;  // = the last register
    Slot& out = ring[pi * std::size_t(depth_) + std::size_t(next_head)];
    if (out.valid) {  // leaves the compositor: the accumulator is written
      out.valid = false;
      --in_flight_;
      ++c_[pi].retired;
      retire(out.t);
    }
    if (conflict) {
      const Slot& w = ring[index(p, wait_reg_)];
      if (w.valid && bank_winner_[w.t.bank] != p) {
        ps.accept = hold(p);
        continue;
      }
    }
    // Every register moves on: rotate the ring; the freed last register becomes the input.
    ps.head = next_head;
    ps.accept = true;
    // The token that moved from the wait register into the compositor has its read granted.
    Slot& g = ring[index(p, wait_reg_ + 1)];
    if (g.valid) grant(g.t);
  }
}

}  // namespace vpsim::pipelines
