#include "pipelines/timed/timed_pipelines.h"

#include "sim/error.h"

namespace vpsim::pipelines {

TimedPipelines::TimedPipelines(int pipelines, std::vector<StageSpec> stages, int compositor,
                               int banks)
    : n_(pipelines), banks_(banks), stages_(std::move(stages)) {
  if (n_ < 1) fail("BadParam", "{} pipelines: at least one is needed", n_);
  if (banks_ < 1) fail("BadParam", "{} ray-accumulator banks: at least one is needed", banks_);
  if (compositor < 1 || compositor >= static_cast<int>(stages_.size()))
    fail("BadParam", "the compositor must be a stage after the first (index {} of {})",
         compositor, stages_.size());
  for (const StageSpec& s : stages_) {
    if (s.latency < 1)
      fail("BadParam", "pipeline stage '{}' has latency {}: a stage is at least one register",
           s.name, s.latency);
    stage_first_.push_back(depth_);
    depth_ += s.latency;
  }
  wait_reg_ = stage_first_[static_cast<std::size_t>(compositor)] - 1;
  ring_.resize(std::size_t(n_) * std::size_t(depth_));
  head_.assign(static_cast<std::size_t>(n_), 0);
  accept_.assign(static_cast<std::size_t>(n_), 1);
  bank_epoch_.assign(static_cast<std::size_t>(banks_), 0);
  bank_seq_.assign(static_cast<std::size_t>(banks_), 0);
  bank_winner_.assign(static_cast<std::size_t>(banks_), -1);
  c_.resize(static_cast<std::size_t>(n_));
}

void TimedPipelines::advance(std::vector<Token>& retired) {
  if (in_flight_ == 0) {  // nothing moves; every input register is free
    for (auto& a : accept_) a = 1;
    return;
  }
  // Arbitration for the accumulator read ports: the oldest request per bank wins. A bank is
  // claimed this cycle when its stamp equals the cycle's epoch.
  ++epoch_;
  for (int p = 0; p < n_; ++p) {
    const Slot& w = slot(p, wait_reg_);
    if (!w.valid) continue;
    const std::size_t b = w.t.bank;
    if (bank_epoch_[b] != epoch_ || w.t.seq < bank_seq_[b]) {
      bank_epoch_[b] = epoch_;
      bank_seq_[b] = w.t.seq;
      bank_winner_[b] = p;
    }
  }
  // Move.
  for (int p = 0; p < n_; ++p) {
    const std::size_t pi = static_cast<std::size_t>(p);
    Slot& out = slot(p, depth_ - 1);
    if (out.valid) {  // leaves the compositor: the accumulator is written
      retired.push_back(out.t);
      out.valid = false;
      --in_flight_;
      ++c_[pi].retired;
    }
    const Slot& w = slot(p, wait_reg_);
    const bool held = w.valid && bank_winner_[w.t.bank] != p;
    if (!held) {
      // Every register moves on: rotate the ring; the freed last register becomes the input.
      head_[pi] = head_[pi] == 0 ? depth_ - 1 : head_[pi] - 1;
      accept_[pi] = 1;
      continue;
    }
    ++c_[pi].port_conflicts;
    // The compositor drains behind the held token (a bubble enters it) ...
    for (int r = depth_ - 1; r > wait_reg_ + 1; --r) slot(p, r) = slot(p, r - 1);
    slot(p, wait_reg_ + 1).valid = false;
    // ... and the registers before it close up to the nearest bubble, if there is one.
    int bubble = wait_reg_ - 1;
    while (bubble >= 0 && slot(p, bubble).valid) --bubble;
    if (bubble < 0) {
      accept_[pi] = 0;
      ++c_[pi].input_held;
      continue;
    }
    for (int r = bubble; r > 0; --r) slot(p, r) = slot(p, r - 1);
    slot(p, 0).valid = false;
    accept_[pi] = 1;
  }
}

void TimedPipelines::overrun(int p) const {
  fail("PipelineOverrun", "pipeline {}: a sample was issued while its input register is held", p);
}

int TimedPipelines::stage_occupancy(int p, int s) const {
  const int first = stage_first_[static_cast<std::size_t>(s)];
  const int end = first + stages_[static_cast<std::size_t>(s)].latency;
  int n = 0;
  for (int r = first; r < end; ++r) n += slot(p, r).valid ? 1 : 0;
  return n;
}

void TimedPipelines::describe(std::ostream& os) const {
  os << "    pipelines: " << in_flight_ << " samples in flight";
  for (int p = 0; p < n_; ++p) {
    os << (p == 0 ? "; " : ", ") << "pipe" << p << " [";
    for (std::size_t s = 0; s < stages_.size(); ++s)
      os << (s ? " " : "") << stages_[s].name << ":" << stage_occupancy(p, static_cast<int>(s));
    os << "]" << (accept_[static_cast<std::size_t>(p)] ? "" : " input held");
  }
  os << "\n";
}

}  // namespace vpsim::pipelines
