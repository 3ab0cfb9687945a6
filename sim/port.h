// vpsim bounded ports (FIFOs) with back-pressure and latency.
//
// Port<T> models a hardware FIFO of fixed depth between two units. push() returns false
// when the FIFO is full (the producer must hold its data and retry: back-pressure) and
// counts the refusal. An optional latency makes an entry visible to the consumer only
// `latency` cycles after it was pushed (a value-plus-ready-time entry, so fixed-latency
// paths cost nothing per cycle). Counters are plain integers, bind them into a
// StatsRegistry with bind_stats().
#pragma once

#include <cstdint>
#include <deque>
#include <ostream>
#include <string>

#include "sim/clock.h"
#include "sim/error.h"

namespace vpsim {

// A value that becomes usable at cycle `ready`.
template <typename T>
struct Timed {
  T value;
  Cycle ready = 0;
};

struct PortCounters {
  std::uint64_t pushes = 0;
  std::uint64_t pops = 0;
  std::uint64_t full_refusals = 0;  // push() calls refused because the FIFO was full
  std::uint64_t max_occupancy = 0;
};

template <typename T>
class Port {
 public:
  Port(std::string name, std::size_t depth, Cycle latency = 0)
      : name_(std::move(name)), depth_(depth), latency_(latency) {
    if (depth_ == 0) fail("BadParam", "port '{}' has depth 0", name_);
  }

  const std::string& name() const { return name_; }
  std::size_t depth() const { return depth_; }
  std::size_t size() const { return q_.size(); }
  bool empty() const { return q_.empty(); }
  bool full() const { return q_.size() >= depth_; }

  // Producer side. `now` is the producer's current cycle.
  bool push(T v, Cycle now = 0) {
    if (full()) {
      ++c_.full_refusals;
      return false;
    }
    q_.push_back({std::move(v), now + latency_});
    ++c_.pushes;
    if (q_.size() > c_.max_occupancy) c_.max_occupancy = q_.size();
    return true;
  }

  // Consumer side: the head is visible once its ready cycle has come.
  bool ready(Cycle now) const { return !q_.empty() && q_.front().ready <= now; }
  // Cycle at which the head becomes visible, kNever when empty.
  Cycle next_ready() const { return q_.empty() ? kNever : q_.front().ready; }
  const T& front() const { return q_.front().value; }
  T pop() {
    T v = std::move(q_.front().value);
    q_.pop_front();
    ++c_.pops;
    return v;
  }

  const PortCounters& counters() const { return c_; }
  PortCounters& counters() { return c_; }

  void describe(std::ostream& os) const {
    os << "    port " << name_ << ": " << q_.size() << "/" << depth_ << " entries";
    if (!q_.empty()) os << ", head ready at cycle " << q_.front().ready;
    os << ", " << c_.full_refusals << " full refusals\n";
  }

 private:
  std::string name_;
  std::size_t depth_;
  Cycle latency_;
  std::deque<Timed<T>> q_;
  PortCounters c_;
};

}  // namespace vpsim
