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

#include <bit>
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
  // The same cycle with the callbacks given rows: retire(row, mask) once with the tokens
  // leaving the compositor (bit p of mask: token row[p] of pipeline p), then, after the
  // holds, grant(row, mask) once with the tokens moving into it. The tokens and the pipelines'
  // state are advance()'s; the calls are advance()'s in another order (every retirement
  // before every grant instead of pipeline by pipeline), which is the same only when a
  // retirement and a grant of different pipelines touch nothing in common (the caller's to
  // know).
  template <class GrantRow, class RetireRow>
  void advance_rows(GrantRow&& grant, RetireRow&& retire);
  bool can_accept(int p) const { return !(input_held_ >> p & 1); }
  // Whether every pipeline's input register is free this cycle.
  bool all_accept() const { return input_held_ == 0; }
  // Puts a token into pipeline p's input register (only after advance() and if can_accept).
  void issue(int p, const Token& t) {
    const std::uint64_t bit = std::uint64_t{1} << p;
    std::uint64_t& in = valid_[std::size_t(head_)];
    if ((input_held_ | in) & bit) overrun(p);
    token(std::size_t(head_), p) = t;
    in |= bit;
    ++in_flight_;
    ++c_[static_cast<std::size_t>(p)].entered;
  }
  // A run of issues into pipelines 0 .. n-1 at once (n <= pipelines(), only after advance()
  // and when all_accept()): inputs(n) gives their input registers, which the caller fills
  // with the tokens of pipelines 0, 1, ..., then entered(k) puts the first k in, as issue(p,
  // token) for p = 0 .. k-1 in turn would (the overrun test, made here for the n of them,
  // names the first pipeline issue() would have named).
  Token* inputs(int n) {
    const std::uint64_t bits = n == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1;
    if (const std::uint64_t bad = (input_held_ | valid_[std::size_t(head_)]) & bits) [[unlikely]]
      overrun(std::countr_zero(bad));
    return &token(std::size_t(head_), 0);
  }
  void entered(int k) {
    if (k == 0) return;
    valid_[std::size_t(head_)] |= k == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << k) - 1;
    in_flight_ += std::uint64_t(k);
    for (int p = 0; p < k; ++p) ++c_[static_cast<std::size_t>(p)].entered;
  }
  // Whether any token is in flight.
  bool empty() const { return in_flight_ == 0; }
  std::uint64_t in_flight() const { return in_flight_; }

  // Waveforms and reports: whether register r (0 = input) of pipeline p holds a token, the
  // number of valid tokens in stage s, and whether p's input held this cycle.
  bool valid(int p, int r) const { return valid_[row(r)] >> p & 1; }
  int stage_occupancy(int p, int s) const;
  bool stalled(int p) const { return !can_accept(p); }
  const PipelineCounters& counters(int p) const { return c_[static_cast<std::size_t>(p)]; }
  void describe(std::ostream& os) const;

 private:
  // The registers are a ring of `depth` rows, one row per register and one column per
  // pipeline: register r of every pipeline is in row (head_ + r) mod depth. A cycle in which
  // a pipeline moves on turns the ring by one row (register r's token is then in register
  // r + 1) without moving a token; the ring turns for all pipelines together, so a held
  // pipeline copies the tokens that stay back by one row (hold).
  std::size_t row(int r) const {
    int i = head_ + r;
    if (i >= depth_) i -= depth_;
    return std::size_t(i);
  }
  Token& token(std::size_t row, int p) {
    return tokens_[row * std::size_t(n_) + static_cast<std::size_t>(p)];
  }
  [[noreturn]] void overrun(int p) const;
  // The exact arbitration of the waiting tokens (bit p of `waiting`: pipeline p's token
  // `wait[p]` requests its bank): the pipelines whose request lost, as bits.
  std::uint64_t arbitrate(std::uint64_t waiting, const Token* wait);
  // The start of a cycle (advance): the rows of the last registers and of the waiting ones,
  // their tokens, and the waiting tokens' lost requests. False when nothing is in flight.
  struct Turn {
    std::size_t out_row = 0;
    std::uint64_t retiring = 0, waiting = 0, lost = 0;
    Token *out = nullptr, *wait = nullptr;
  };
  bool begin(Turn& t);
  // Pipeline p's waiting token lost (before the ring turns): the compositor drains behind it
  // and the registers before it close up to the nearest bubble, if there is one; else its
  // input holds.
  void hold(int p);

  int n_ = 0, depth_ = 0, banks_ = 1;
  int wait_reg_ = 0;  // the last register before the compositor
  std::vector<StageSpec> stages_;
  std::vector<int> stage_first_;  // first register of each stage
  int head_ = 0;                  // the ring row of register 0
  std::vector<Token> tokens_;     // row by row
  std::vector<std::uint64_t> valid_;  // per row: bit p, whether pipeline p's register is valid
  std::uint64_t input_held_ = 0;      // bit p: pipeline p's input register is held this cycle
  // Per bank, the exact arbitration: claimed when the stamp is the epoch; oldest request.
  std::uint64_t epoch_ = 0;
  std::vector<std::uint64_t> bank_epoch_, bank_seq_;
  std::vector<int> bank_winner_;
  std::vector<PipelineCounters> c_;
  std::uint64_t in_flight_ = 0;
};

inline bool TimedPipelines::begin(Turn& t) {
  input_held_ = 0;
  if (in_flight_ == 0) return false;  // nothing moves; every input register is free
  t.out_row = row(depth_ - 1);
  const std::size_t wait_row = row(wait_reg_);
  t.retiring = valid_[t.out_row];
  t.waiting = valid_[wait_row];
  t.out = &tokens_[t.out_row * std::size_t(n_)];
  t.wait = &tokens_[wait_row * std::size_t(n_)];
  // Arbitration for the accumulator read ports: the oldest request per bank wins. When no two
  // waiting tokens' banks agree modulo 64 every bank is asked for once and every request is
  // granted; otherwise the exact arbitration decides (it also grants all when the banks only
  // agree modulo 64). Either way the requests that win are the arbitration's, so the holds,
  // the callbacks and the counters are too (the pipelines report no model error but an issue
  // into a held input, tested in issue() as before).
  std::uint64_t asked = 0, shared = 0;
  for (std::uint64_t m = t.waiting; m; m &= m - 1) {
    const std::uint64_t b = std::uint64_t{1} << (t.wait[std::countr_zero(m)].bank & 63);
    shared |= asked & b;
    asked |= b;
  }
  t.lost = shared ? arbitrate(t.waiting, t.wait) : 0;
  // The freed row of the last registers becomes the input registers when the ring turns.
  valid_[t.out_row] = 0;
  return true;
}

template <class Grant, class Retire>
void TimedPipelines::advance(Grant&& grant, Retire&& retire) {
  Turn t;
  if (!begin(t)) return;
  // Move, pipeline by pipeline: retire the token leaving the compositor, then either hold or
  // let the token that moves into the compositor read its accumulator. The ring turns after.
  for (std::uint64_t m = t.retiring | t.waiting; m; m &= m - 1) {
    const int p = std::countr_zero(m);
    const std::uint64_t bit = m & -m;
    if (t.retiring & bit) {  // leaves the compositor: the accumulator is written
      --in_flight_;
      ++c_[static_cast<std::size_t>(p)].retired;
      retire(t.out[p]);
    }
    if (t.lost & bit) [[unlikely]]
      hold(p);
    else if (t.waiting & bit)
      grant(t.wait[p]);
  }
  head_ = static_cast<int>(t.out_row);
}

template <class GrantRow, class RetireRow>
[[gnu::always_inline]] inline void TimedPipelines::advance_rows(GrantRow&& grant,
                                                                RetireRow&& retire) {
  Turn t;
  if (!begin(t)) return;
  // A hold copies its own pipeline's tokens only, after that pipeline's retirement (it may
  // overwrite its last register), as in advance().
  if (t.retiring) {
    // The tokens counted in the loop (std::popcount is a library call without -mpopcnt).
    for (std::uint64_t m = t.retiring; m; m &= m - 1) {
      ++c_[static_cast<std::size_t>(std::countr_zero(m))].retired;
      --in_flight_;
    }
    retire(static_cast<const Token*>(t.out), t.retiring);
  }
  if (t.lost) [[unlikely]]
    for (std::uint64_t m = t.lost; m; m &= m - 1) hold(std::countr_zero(m));
  if (const std::uint64_t granted = t.waiting & ~t.lost)
    grant(static_cast<const Token*>(t.wait), granted);
  head_ = static_cast<int>(t.out_row);
}

}  // namespace vpsim::pipelines
