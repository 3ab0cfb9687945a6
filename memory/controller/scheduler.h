// Scheduler — which queued request a channel controller serves next.
//
// Swappable by name ("memory.scheduler"): "fr-fcfs" (default) and "fcfs". The controller
// lists, oldest first, the next DDR command each request needs and the earliest cycle the
// timing table allows it; the scheduler picks one that can issue now, or none, and says
// when to look again (the controller sleeps until then: idle channels cost nothing).
#pragma once

#include <memory>
#include <string>

#include "memory/ddr/ddr_command.h"
#include "sim/clock.h"

namespace vpsim::memory {

struct Candidate {
  DdrCmd cmd;   // next command the request needs
  Cycle ready;  // earliest issue cycle; kNever when the request is held back
  bool hit;     // a column access to the open row
};

class Scheduler {
 public:
  virtual ~Scheduler() = default;
  virtual const char* name() const = 0;
  // How many of the oldest requests pick() looks at (FCFS: 1).
  virtual int window() const = 0;
  // True: a PRE that would close a row other queued requests still hit is held back.
  virtual bool protects_open_rows() const = 0;
  // c[0..n) oldest first. Returns the index to serve at `now`, or -1 and sets *wake to the
  // earliest cycle at which it could pick.
  virtual int pick(const Candidate* c, int n, Cycle now, Cycle* wake) const = 0;
};

std::unique_ptr<Scheduler> make_scheduler(const std::string& name);

}  // namespace vpsim::memory
