// Scheduler — which queued request a channel controller serves next.
//
// Swappable by name ("memory.scheduler"): "fr-fcfs" (default) and "fcfs". The controller
// knows, for each request, the next DDR command it needs and the earliest cycle the timing
// table allows it. Among the `window()` oldest requests it serves, at the earliest cycle any
// of them can issue, the one of lowest priority() class, oldest first. This equals deciding
// afresh every cycle, but is computed once per command: the controller sleeps until then.
// The answers are read once at construction, so the hot loop has no virtual calls.
#pragma once

#include <memory>
#include <string>

namespace vpsim::memory {

class Scheduler {
 public:
  virtual ~Scheduler() = default;
  virtual const char* name() const = 0;
  // How many of the oldest requests compete (FCFS: 1).
  virtual int window() const = 0;
  // True: a PRECHARGE that would close a row other queued requests still hit is held back.
  virtual bool protects_open_rows() const = 0;
  // Priority class of a request that can issue now: lower goes first, ties to the oldest.
  // `hit` = its next command is a column access to the open row.
  virtual int priority(bool hit) const = 0;
};

std::unique_ptr<Scheduler> make_scheduler(const std::string& name);

}  // namespace vpsim::memory
