#include "pipelines/timed/timed_pipelines.h"

#include <bit>

#include "sim/error.h"

namespace vpsim::pipelines {

TimedPipelines::TimedPipelines(int pipelines, std::vector<StageSpec> stages, int compositor,
                               int banks)
    : n_(pipelines), banks_(banks), stages_(std::move(stages)) {
  if (n_ < 1) fail("BadParam", "{} pipelines: at least one is needed", n_);
  if (n_ > 64) fail("BadParam", "{} pipelines: at most 64 are modelled", n_);
  if (banks_ < 1) fail("BadParam", "{} ray-accumulator banks: at least one is needed", banks_);
  if (compositor < 1 || compositor >= static_cast<int>(stages_.size()))
    fail("BadParam", "the compositor must be a stage after the first (index {} of {})", compositor,
         stages_.size());
  for (const StageSpec& s : stages_) {
    if (s.latency < 1)
      fail("BadParam", "pipeline stage '{}' has latency {}: a stage is at least one register",
           s.name, s.latency);
    stage_first_.push_back(depth_);
    depth_ += s.latency;
  }
  wait_reg_ = stage_first_[static_cast<std::size_t>(compositor)] - 1;
  tokens_.resize(std::size_t(n_) * std::size_t(depth_));
  valid_.assign(static_cast<std::size_t>(depth_), 0);
  bank_epoch_.assign(static_cast<std::size_t>(banks_), 0);
  bank_seq_.assign(static_cast<std::size_t>(banks_), 0);
  bank_winner_.assign(static_cast<std::size_t>(banks_), -1);
  c_.resize(static_cast<std::size_t>(n_));
}

std::uint64_t TimedPipelines::arbitrate(std::uint64_t waiting, const Token* wait) {
  ++epoch_;
  for (std::uint64_t m = waiting; m; m &= m - 1) {
    const int p = std::countr_zero(m);
    const Token& t = wait[p];
    if (bank_epoch_[t.bank] == epoch_ && t.seq >= bank_seq_[t.bank]) continue;
    bank_epoch_[t.bank] = epoch_;
    bank_seq_[t.bank] = t.seq;
    bank_winner_[t.bank] = p;
  }
  std::uint64_t lost = 0;
  for (std::uint64_t m = waiting; m; m &= m - 1)
    if (bank_winner_[wait[std::countr_zero(m)].bank] != std::countr_zero(m)) lost |= m & -m;
  return lost;
}

void TimedPipelines::hold(int p) {
  PipelineCounters& c = c_[static_cast<std::size_t>(p)];
  ++c.port_conflicts;
  const std::uint64_t bit = std::uint64_t{1} << p;
  // The registers after the held one move on with the ring: the compositor drains behind
  // it. The held register and the valid ones before it down to the nearest bubble stay: the
  // turn would move each into the next register, so each is copied back by one row, into
  // the row its own register has after the turn (the bubble's row; with no bubble the
  // freed row of the last register, and the input holds). The held register's row becomes
  // the compositor's first register, empty.
  int bubble = wait_reg_ - 1;
  while (bubble >= 0 && (valid_[row(bubble)] & bit)) --bubble;
  if (bubble < 0) {
    ++c.input_held;
    input_held_ |= bit;
  }
  std::size_t to = row(bubble < 0 ? depth_ - 1 : bubble);
  valid_[to] |= bit;
  for (int r = bubble + 1; r <= wait_reg_; ++r) {
    const std::size_t from = row(r);
    token(to, p) = token(from, p);
    to = from;
  }
  valid_[to] &= ~bit;
}

void TimedPipelines::overrun(int p) const {
  fail("PipelineOverrun", "pipeline {}: a sample was issued while its input register is held", p);
}

int TimedPipelines::stage_occupancy(int p, int s) const {
  const int first = stage_first_[static_cast<std::size_t>(s)];
  const int end = first + stages_[static_cast<std::size_t>(s)].latency;
  int n = 0;
  for (int r = first; r < end; ++r) n += valid(p, r) ? 1 : 0;
  return n;
}

void TimedPipelines::describe(std::ostream& os) const {
  os << "    pipelines: " << in_flight_ << " samples in flight";
  for (int p = 0; p < n_; ++p) {
    os << (p == 0 ? "; " : ", ") << "pipe" << p << " [";
    for (std::size_t s = 0; s < stages_.size(); ++s)
      os << (s ? " " : "") << stages_[s].name << ":" << stage_occupancy(p, static_cast<int>(s));
    os << "]" << (can_accept(p) ? "" : " input held");
  }
  os << "\n";
}

}  // namespace vpsim::pipelines
