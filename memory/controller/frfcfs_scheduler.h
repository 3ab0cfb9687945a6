// FrFcfsScheduler "fr-fcfs" (first-ready, first-come first-served; Rixner et al. 2000):
// among commands that can issue now, column accesses to open rows (hits) go first, oldest
// first; otherwise the oldest ready command (ACT or PRE). The controller holds back a PRE
// that would close a row other queued requests still hit.
#pragma once

#include "memory/controller/scheduler.h"

namespace vpsim::memory {

class FrFcfsScheduler final : public Scheduler {
 public:
  static constexpr const char* kName = "fr-fcfs";
  const char* name() const override { return kName; }
  int window() const override { return 1 << 30; }
  bool protects_open_rows() const override { return true; }
  int pick(const Candidate* c, int n, Cycle now, Cycle* wake) const override {
    int first_ready = -1;
    Cycle w = kNever;
    for (int i = 0; i < n; ++i) {
      if (c[i].ready <= now) {
        if (c[i].hit) return i;
        if (first_ready < 0) first_ready = i;
      } else if (c[i].ready < w) {
        w = c[i].ready;
      }
    }
    *wake = w;
    return first_ready;
  }
};

}  // namespace vpsim::memory
