// FrFcfsScheduler "fr-fcfs" (first-ready, first-come first-served; Rixner et al. 2000):
// among commands that can issue now, column accesses to open rows (hits) go first, oldest
// first; otherwise the oldest ready command (ACT or PRE). A PRE that would close a row
// other queued requests still hit is held back (so a steady stream of hits to one row can
// delay a conflicting request; the queue depth bounds it).
#pragma once

#include "memory/controller/scheduler.h"

namespace vpsim::memory {

class FrFcfsScheduler final : public Scheduler {
 public:
  static constexpr const char* kName = "fr-fcfs";
  const char* name() const override { return kName; }
  int window() const override { return 1 << 30; }
  bool protects_open_rows() const override { return true; }
  int priority(bool hit) const override { return hit ? 0 : 1; }
};

}  // namespace vpsim::memory
