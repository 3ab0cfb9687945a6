// FcfsScheduler "fcfs": strictly in arrival order; the oldest request's next command
// issues as soon as its timing allows, nothing overtakes it.
#pragma once

#include "memory/controller/scheduler.h"

namespace vpsim::memory {

class FcfsScheduler final : public Scheduler {
 public:
  static constexpr const char* kName = "fcfs";
  const char* name() const override { return kName; }
  int window() const override { return 1; }
  bool protects_open_rows() const override { return false; }
  int priority(bool) const override { return 0; }
};

}  // namespace vpsim::memory
