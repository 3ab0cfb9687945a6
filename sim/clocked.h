// vpsim clocked units, a multi-domain driver, and the deadlock detector.
//
// A Clocked unit models one piece of hardware in one clock domain. The driver owns time:
// it calls tick(cycle) on the unit's edges, and the unit reports whether it made progress
// (moved data, issued a command, changed state). A unit that knows it has nothing to do
// until a later cycle says so through next_event(); the driver then skips the idle edges,
// so idle hardware costs nothing per cycle.
//
// DeadlockDetector counts consecutive edges without progress from any unit while work is
// outstanding; past its limit it throws Error("Deadlock") with every unit's queue dump.
#pragma once

#include <algorithm>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "sim/clock.h"
#include "sim/error.h"

namespace vpsim {

class Clocked {
 public:
  virtual ~Clocked() = default;
  virtual const std::string& name() const = 0;
  // Advance one cycle of this unit's domain. Returns true if anything changed.
  virtual bool tick(Cycle cycle) = 0;
  // Earliest cycle >= `now` at which tick() could make progress; kNever when idle with
  // nothing pending. The default (every cycle) is always correct, only slower.
  virtual Cycle next_event(Cycle now) const { return now; }
  // True while the unit holds work (queued requests, data in flight).
  virtual bool busy() const = 0;
  // Human-readable state of every queue, for deadlock reports.
  virtual void describe(std::ostream& os) const = 0;
  // Whether the last tick, which returned `ticked`, moved work forward — what the deadlock
  // detector counts. By default the same as tick()'s answer; a unit whose ticks can change
  // state without finishing any work (a memory issuing only refresh commands) overrides it.
  virtual bool advanced(bool ticked) const { return ticked; }
};

class DeadlockDetector {
 public:
  explicit DeadlockDetector(std::uint64_t limit = 100000) : limit_(limit) {}
  void watch(const Clocked* unit) { units_.push_back(unit); }

  // Called once per driver step; `progress` = some unit made progress, `now` the time.
  void observe(bool progress, Tick now) {
    if (progress) {
      idle_steps_ = 0;
      return;
    }
    bool any_busy = std::any_of(units_.begin(), units_.end(), [](auto* u) { return u->busy(); });
    if (!any_busy) {
      idle_steps_ = 0;
      return;
    }
    longest_ = std::max(longest_, ++idle_steps_);
    if (idle_steps_ >= limit_) fail("Deadlock", "{}", report(now));
  }
  std::string report(Tick now) const {
    std::ostringstream os;
    os << "no progress for " << idle_steps_ << " steps at t=" << now << " ps\n";
    for (auto* u : units_) {
      os << "  [" << u->name() << "]" << (u->busy() ? " busy" : " idle") << "\n";
      u->describe(os);
    }
    return os.str();
  }
  std::uint64_t idle_steps() const { return idle_steps_; }
  // The longest run of steps without progress while some unit was busy, so far.
  std::uint64_t longest_idle() const { return longest_; }

 private:
  std::uint64_t limit_;
  std::uint64_t idle_steps_ = 0;
  std::uint64_t longest_ = 0;
  std::vector<const Clocked*> units_;
};

// Drives units of several clock domains in global time order. Each step goes to the
// earliest pending edge (an edge is pending when some unit of that domain has an event
// there), ticks those units, and reports progress to the deadlock detector. Domains
// are ticked in registration order when edges coincide.
class ClockedDriver {
 public:
  explicit ClockedDriver(std::uint64_t deadlock_limit = 100000) : detector_(deadlock_limit) {}

  void add(Clocked* unit, const ClockDomain* domain) {
    Entry e{unit, domain->period_ps()};
    e.seek_exact(started_ ? now_ + 1 : now_);
    entries_.push_back(e);
    detector_.watch(unit);
  }
  Tick now() const { return now_; }

  // Runs until every unit is idle (not busy) or time would pass `until`. Returns the time
  // of the last step taken.
  Tick run(Tick until = kTickMax) { return run_as<>(until); }
  // The same, with the static types of the first units (in add() order) named: their
  // next_event, busy, tick and advanced are called directly (inlined where the class is
  // final) instead of through the vtable. The steps are run()'s, call for call.
  template <class... Units>
  Tick run_as(Tick until = kTickMax) {
    check_types<Units...>();
    while (true) {
      if constexpr (sizeof...(Units) == 2)
        if (entries_.size() == 2) run_first<Units...>(until);
      // Every entry's cached edge is the first one the next step may use (after now_).
      Tick next = kTickMax;
      each<Units...>([&](const Entry& e, auto& u) {
        const Cycle c = u.next_event(e.edge_cycle);
        if (c != kNever) next = std::min(next, c <= e.edge_cycle ? e.edge_time : c * e.period);
        return false;
      });
      const bool any_busy = each<Units...>([](const Entry&, auto& u) { return u.busy(); });
      if (!any_busy || next > until) break;
      if (next == kTickMax)  // busy, yet no unit expects any event: nothing can ever move
        fail("Deadlock", "{}", detector_.report(now_));
      now_ = next;
      started_ = true;
      bool progress = false;
      each<Units...>([&](Entry& e, auto& u) {
        e.seek(now_);
        if (e.edge_time != now_) return false;  // now_ is not an edge of this domain
        const Cycle c = e.edge_cycle;
        if (u.next_event(c) <= c) progress |= u.advanced(u.tick(c));
        e.seek(now_ + 1);
        return false;
      });
      detector_.observe(progress, now_);
    }
    return now_;
  }
  const DeadlockDetector& detector() const { return detector_; }

 private:
  // With two units, both named (the chip and its memory): the steps that only the first unit
  // takes, one after another without the general step's search. A step at the first unit's
  // cached edge t is such a step when its next event is that edge, some unit is busy, t is
  // not past `until`, the second unit's next event is later than t (it is never earlier
  // than its cached edge, so only a cached edge at or before t needs the test) and t is not
  // an edge of the second unit's domain. The general step would then take t too (the
  // earlier of the two next events), tick the first unit alone, move the second unit's cache
  // to its first edge after t without a tick and observe the first unit's progress: this
  // loop does the same, in that order. Any other step is left to the general step, with
  // both caches as it would find them. The entries and the time are locals here, which no
  // tick can reach, so they stay in registers across the ticks.
  template <class A, class B>
  void run_first(Tick until) {
    Entry ea = entries_[0], eb = entries_[1];
    A& a = static_cast<A&>(*ea.unit);
    B& b = static_cast<B&>(*eb.unit);
    Tick now = now_;
    while (true) {
      const Cycle c = ea.edge_cycle;
      const Tick t = ea.edge_time;
      if (a.next_event(c) > c || t > until || !(a.busy() || b.busy())) break;
      if (eb.edge_time <= t) {
        const Cycle cb = b.next_event(eb.edge_cycle);
        if (cb != kNever && (cb <= eb.edge_cycle ? eb.edge_time : cb * eb.period) <= t) break;
        Entry moved = eb;
        moved.seek(t);
        if (moved.edge_time == t) break;  // an edge of both domains
        eb = moved;
      }
      now = t;
      started_ = true;
      const bool progress = a.advanced(a.tick(c));
      ea.seek(now + 1);
      detector_.observe(progress, now);
    }
    entries_[0] = ea;
    entries_[1] = eb;
    now_ = now;
  }
  // A unit, its domain's period and a cache of the domain's first edge at or after the
  // time last sought. Time only moves forward and mostly by less than a period, so
  // seek() advances the cache by one edge instead of dividing picoseconds by the period
  // on every step; it divides only after a jump of more than one period.
  struct Entry {
    Clocked* unit;
    Tick period;
    Cycle edge_cycle = 0;
    Tick edge_time = 0;  // edge_cycle * period

    // Moves the cache to the first edge at or after t (t >= the time last sought).
    void seek(Tick t) {
      if (edge_time >= t) return;
      if (t - edge_time <= period) {
        ++edge_cycle;
        edge_time += period;
      } else {
        seek_exact(t);
      }
    }
    void seek_exact(Tick t) {
      edge_cycle = (t + period - 1) / period;
      edge_time = edge_cycle * period;
    }
  };
  // Calls f(entry, unit) for every entry in add() order until f returns true, the first
  // units as the types named (an unrolled sequence), the rest as Clocked; whether one did.
  template <class... Units, class F>
  bool each(F&& f) {
    const bool stopped = [&]<std::size_t... I>(std::index_sequence<I...>) {
      return (f(entries_[I], static_cast<Units&>(*entries_[I].unit)) || ...);
    }(std::index_sequence_for<Units...>{});
    if (stopped) return true;
    for (std::size_t i = sizeof...(Units); i < entries_.size(); ++i)
      if (f(entries_[i], *entries_[i].unit)) return true;
    return false;
  }
  // The named types must be those of the units added first.
  template <class... Units>
  void check_types() const {
    std::size_t k = 0;
    const bool ok = ((k < entries_.size() && dynamic_cast<Units*>(entries_[k++].unit)) && ...);
    if (!ok) fail("Internal", "run_as: the units added first are not of the types named");
  }
  std::vector<Entry> entries_;
  DeadlockDetector detector_;
  Tick now_ = 0;
  bool started_ = false;
};

}  // namespace vpsim
