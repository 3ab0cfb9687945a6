// Host time of the simulator itself (not simulated time): wall seconds and the process's CPU
// seconds, for the end-of-run line and the benchmarks (the machine may be shared, so speed is
// quoted per CPU second).
#pragma once

#include <chrono>
#include <ctime>

namespace vpsim {

inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Wall and CPU seconds since construction.
class HostTimer {
 public:
  HostTimer() : wall0_(std::chrono::steady_clock::now()), cpu0_(process_cpu_seconds()) {}
  double wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  }
  double cpu() const { return process_cpu_seconds() - cpu0_; }

 private:
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_;
};

}  // namespace vpsim
