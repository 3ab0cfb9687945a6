// vpsim time and clock domains.
//
// Simulated time is an integer count of picoseconds (`Tick`). A ClockDomain is a named
// period in picoseconds; a unit clocked by it sees integer cycles, converted to and from
// time here, so domains of any ratio (core 250 MHz, memory 133.3 / 166.7 MHz) coexist
// without rounding drift. Frequencies given in MHz are rounded once to the nearest
// picosecond period (133.33 MHz -> 7500 ps, 166.67 MHz -> 6000 ps, 250 MHz -> 4000 ps).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "sim/error.h"

namespace vpsim {

using Tick = std::uint64_t;   // picoseconds
using Cycle = std::uint64_t;  // cycles of one clock domain
inline constexpr Tick kTickMax = std::numeric_limits<Tick>::max();
inline constexpr Cycle kNever = std::numeric_limits<Cycle>::max();

class ClockDomain {
 public:
  ClockDomain() = default;
  ClockDomain(std::string name, Tick period_ps) : name_(std::move(name)), period_(period_ps) {
    if (period_ == 0) fail("BadClock", "clock '{}' has a zero period", name_);
  }
  static ClockDomain from_mhz(std::string name, double mhz) {
    if (!(mhz > 0.0) || mhz > 1e6)
      fail("BadClock", "clock '{}': {} MHz is out of range", name, mhz);
    return ClockDomain(std::move(name), static_cast<Tick>(std::llround(1e6 / mhz)));
  }

  const std::string& name() const { return name_; }
  Tick period_ps() const { return period_; }
  double mhz() const { return 1e6 / static_cast<double>(period_); }

  // Time of the rising edge that starts cycle c.
  Tick time_of(Cycle c) const { return c * period_; }
  // Cycle in progress at time t (the last edge at or before t).
  Cycle cycle_at(Tick t) const { return t / period_; }
  // First cycle whose edge is at or after t.
  Cycle cycle_at_or_after(Tick t) const { return (t + period_ - 1) / period_; }

 private:
  std::string name_ = "clk";
  Tick period_ = 1000;
};

}  // namespace vpsim
