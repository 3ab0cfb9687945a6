#include "pipelines/timed/timed_pipelines.h"

#include "sim/error.h"

namespace vpsim::pipelines {

TimedPipelines::TimedPipelines(int pipelines, std::vector<StageSpec> stages, int compositor,
                               int banks)
    : n_(pipelines), banks_(banks), stages_(std::move(stages)) {
  if (n_ < 1) fail("BadParam", "{} pipelines: at least one is needed", n_);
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
  ring_.resize(std::size_t(n_) * std::size_t(depth_));
  pipe_.resize(static_cast<std::size_t>(n_));
  bank_epoch_.assign(static_cast<std::size_t>(banks_), 0);
  bank_seq_.assign(static_cast<std::size_t>(banks_), 0);
  bank_winner_.assign(static_cast<std::size_t>(banks_), -1);
  c_.resize(static_cast<std::size_t>(n_));
}

bool TimedPipelines::hold(int p) {
  PipelineCounters& c = c_[static_cast<std::size_t>(p)];
  ++c.port_conflicts;
  // The compositor drains behind the held token (a bubble enters it) ...
  for (int r = depth_ - 1; r > wait_reg_ + 1; --r) slot(p, r) = slot(p, r - 1);
  slot(p, wait_reg_ + 1).valid = false;
  // ... and the registers before it close up to the nearest bubble, if there is one.
  int bubble = wait_reg_ - 1;
  while (bubble >= 0 && slot(p, bubble).valid) --bubble;
  if (bubble < 0) {
    ++c.input_held;
    return false;
  }
  for (int r = bubble; r > 0; --r) slot(p, r) = slot(p, r - 1);
  slot(p, 0).valid = false;
  return true;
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
    os << "]" << (can_accept(p) ? "" : " input held");
  }
  os << "\n";
}

}  // namespace vpsim::pipelines
