#include "memory/controller/fcfs_scheduler.h"
#include "memory/controller/frfcfs_scheduler.h"
#include "memory/controller/row_policy.h"
#include "memory/controller/scheduler.h"
#include "sim/error.h"

namespace vpsim::memory {

std::unique_ptr<Scheduler> make_scheduler(const std::string& name) {
  if (name == FrFcfsScheduler::kName) return std::make_unique<FrFcfsScheduler>();
  if (name == FcfsScheduler::kName) return std::make_unique<FcfsScheduler>();
  fail("UnknownScheduler", "unknown scheduler '{}' (known: fr-fcfs, fcfs)", name);
}

std::unique_ptr<RowPolicy> make_row_policy(const std::string& name) {
  if (name == OpenRowPolicy::kName) return std::make_unique<OpenRowPolicy>();
  if (name == ClosedRowPolicy::kName) return std::make_unique<ClosedRowPolicy>();
  fail("UnknownRowPolicy", "unknown row policy '{}' (known: open, closed)", name);
}

}  // namespace vpsim::memory
