#include "memory/memory_system.h"

#include <fmt/format.h>

#include <algorithm>

#include "sim/error.h"
#include "sim/stats.h"

namespace vpsim::memory {

MemorySystem::MemorySystem(const MemoryConfig& cfg)
    : cfg_(cfg),
      clock_("memory", cfg.part.tck_ps),
      map_(make_address_map(cfg.address_map, cfg.geometry())),
      total_bytes_(map_->geometry().total_bytes()),
      burst_mask_(map_->geometry().burst_bytes() - 1) {
  if (cfg.controller.refresh && cfg.refuse_starved_refresh)
    check_refresh_interval(cfg.part, cfg.burst_length);
  for (int c = 0; c < cfg.channels; ++c)
    ctrl_.push_back(std::make_unique<DdrController>(c, cfg.part, cfg.burst_length, cfg.controller));
  rescan_next();
}

void MemorySystem::rescan_next() {
  next_ = kNever;
  for (const auto& c : ctrl_) next_ = std::min(next_, c->next_event());
}

void MemorySystem::attach_store() {
  if (store_) return;
  if (queued_ != 0)
    fail("BadRequest", "attach_store() with {} requests queued: attach it before sending", queued_);
  store_ = std::make_unique<BoardStore>(*map_);
  for (auto& c : ctrl_) c->attach_store(store_.get());
}

void MemorySystem::refuse(std::uint64_t addr, bool write) const {
  if (addr >= total_bytes_)
    fail("BadAddress", "address 0x{:x} is beyond the {} bytes of memory", addr,
         map_->geometry().total_bytes());
  if (addr & burst_mask_)
    fail("BadRequest", "{} at 0x{:x} is not aligned to the {}-byte burst (the memory holds data)",
         write ? "write" : "read", addr, burst_bytes());
  fail("BadRequest", "write at 0x{:x} without data: the memory holds data (a store is attached)",
       addr);
}

void MemorySystem::poke(std::uint64_t addr, const std::uint8_t* data, std::size_t n) {
  if (!store_) fail("NoStore", "poke of {} bytes at 0x{:x}: the memory has no store", n, addr);
  store_->write(addr, data, n);
}

void MemorySystem::peek(std::uint64_t addr, std::uint8_t* out, std::size_t n) const {
  if (!store_) fail("NoStore", "peek of {} bytes at 0x{:x}: the memory has no store", n, addr);
  store_->read(addr, out, n);
}

template <bool kData>
bool MemorySystem::admit(std::uint64_t addr, bool write, Cycle now, const std::uint8_t* data) {
  MemRequest r;
  r.addr = addr;
  r.write = write;
  r.arrive = now;
  r.loc = map_->decode(addr);
  r.id = next_id_;
  auto& ctrl = *ctrl_[static_cast<std::size_t>(r.loc.channel)];
  const Cycle before = ctrl.next_event();
  if (!ctrl.enqueue(r, now, kData ? data : nullptr)) return false;
  ++next_id_;
  ++queued_;
  // Keep next_ the exact minimum: a lowered channel lowers it; a raised one (a channel
  // that was due and now replans at `now`) can only raise it if it held the minimum.
  const Cycle after = ctrl.next_event();
  if (after <= next_)
    next_ = after;
  else if (before == next_)
    rescan_next();
  if (vcd_) {
    vcd_flush(now);
    vcd_->change(vcd_sig_[static_cast<std::size_t>(r.loc.channel)].queue, clock_.time_of(now),
                 ctrl.queued());
  }
  if (req_trace_)
    write_request_line(*req_trace_, req_trace_how_, map_->geometry(), addr, r.loc, write, now);
  return true;
}

// send() is inline in the header; these are its two bodies.
template bool MemorySystem::admit<true>(std::uint64_t, bool, Cycle, const std::uint8_t*);
template bool MemorySystem::admit<false>(std::uint64_t, bool, Cycle, const std::uint8_t*);

bool MemorySystem::tick(Cycle t) {
  bool progress = false;
  served_last_ = false;
  if (vcd_) {
    vcd_flush(t);
    if (t < next_) return false;
    next_ = kNever;
    for (std::size_t i = 0; i < ctrl_.size(); ++i) {
      DdrController& c = *ctrl_[i];
      const std::uint64_t served = c.served();
      const bool issued = c.next_event() <= t && c.tick(t);
      next_ = std::min(next_, c.next_event());
      if (!issued) continue;
      queued_ -= c.served() - served;
      served_last_ |= c.served() != served;
      progress = true;
      const auto& last = c.last_command();
      VcdChannel& v = vcd_sig_[i];
      const Tick now = clock_.time_of(t);
      vcd_->change(v.cmd, now, static_cast<std::uint64_t>(last.cmd) + 1);
      vcd_->change(v.bank, now, static_cast<std::uint64_t>(last.bank));
      vcd_->change(v.row, now, static_cast<std::uint64_t>(last.row));
      vcd_->change(v.queue, now, c.queued());
      v.pulse = t;
    }
    return progress;
  }
  if (t < next_) return false;  // no channel is due
  next_ = kNever;
  for (auto& c : ctrl_) {
    if (c->next_event() <= t) {
      // Served, not the queue length: a completion callback may send more.
      const std::uint64_t served = c->served();
      if (c->tick(t)) {
        progress = true;
        queued_ -= c->served() - served;
        served_last_ |= c->served() != served;
      }
    }
    next_ = std::min(next_, c->next_event());
  }
  return progress;
}

void MemorySystem::attach_vcd(VcdWriter& vcd, const std::string& scope) {
  vcd_ = &vcd;
  vcd_sig_.clear();
  for (int c = 0; c < cfg_.channels; ++c) {
    const std::string s = fmt::format("{}.ch{}", scope, c);
    VcdChannel v;
    v.queue = vcd.add_signal(s, "queue", 16);
    v.cmd = vcd.add_signal(s, "cmd", 4);
    v.bank = vcd.add_signal(s, "bank", 6);
    v.row = vcd.add_signal(s, "row", 20);
    vcd_sig_.push_back(v);
  }
}

void MemorySystem::vcd_flush(Cycle now) {
  for (auto& v : vcd_sig_)
    if (v.pulse < now) {
      vcd_->change(v.cmd, clock_.time_of(v.pulse + 1), 0);
      v.pulse = kNever;
    }
}

Cycle MemorySystem::drain(Cycle now) {
  Cycle last = now;
  DeadlockDetector dd(100000);
  dd.watch(this);
  for (Cycle t = now; busy();) {
    bool p = tick(t);
    if (p) last = t + 1;
    dd.observe(served_last_, clock_.time_of(t));
    t = next_event(t + 1);
    if (t == kNever && busy())
      fail("Deadlock", "memory has queued requests and no event\n{}", dd.report(0));
  }
  return last;
}

void MemorySystem::describe(std::ostream& os) const {
  for (const auto& c : ctrl_) c->describe(os);
}

void MemorySystem::set_command_trace(std::ostream* os) {
  for (auto& c : ctrl_) c->set_command_trace(os);
}

void MemorySystem::set_completion_callback(const std::function<void(const Completion&)>& cb) {
  for (auto& c : ctrl_) c->set_completion_callback(cb);
}

void MemorySystem::sync(Cycle now) {
  std::vector<std::uint64_t> hist(total_.latency_hist.size(), 0);
  ChannelCounters t;
  for (auto& c : ctrl_) {
    c->sync(now);
    const ChannelCounters& k = c->counters();
    t.reads += k.reads, t.writes += k.writes;
    t.bytes_read += k.bytes_read, t.bytes_written += k.bytes_written;
    t.row_hits += k.row_hits, t.row_misses += k.row_misses, t.row_conflicts += k.row_conflicts;
    t.activates += k.activates, t.precharges += k.precharges, t.refreshes += k.refreshes;
    t.queue_full_refusals += k.queue_full_refusals;
    t.occupancy_integral += k.occupancy_integral;
    t.queue_max = std::max(t.queue_max, k.queue_max);
    t.bus_busy_cycles += k.bus_busy_cycles;
    t.latency_sum_half += k.latency_sum_half;
    t.latency_max_half = std::max(t.latency_max_half, k.latency_max_half);
    t.cycles = std::max(t.cycles, k.cycles);
    t.last_data_half = std::max(t.last_data_half, k.last_data_half);
    for (std::size_t i = 0; i < hist.size(); ++i) hist[i] += k.latency_hist[i];
  }
  // Copy in place: the histogram vector is bound by reference and must not move.
  auto keep = std::move(total_.latency_hist);
  total_ = t;
  total_.latency_hist = std::move(keep);
  std::copy(hist.begin(), hist.end(), total_.latency_hist.begin());
}

void bind_channel_counters(StatsRegistry& r, const std::string& p, const ChannelCounters& c,
                           Tick tck, int channels) {
  r.counter(p + ".reads", c.reads, "requests", "read bursts served");
  r.counter(p + ".writes", c.writes, "requests", "write bursts served");
  r.counter(p + ".bytes_read", c.bytes_read, "bytes", "bytes read over the data bus");
  r.counter(p + ".bytes_written", c.bytes_written, "bytes", "bytes written over the data bus");
  r.counter(p + ".row_hits", c.row_hits, "requests", "served without ACTIVATE");
  r.counter(p + ".row_misses", c.row_misses, "requests", "needed ACTIVATE of a closed bank");
  r.counter(p + ".row_conflicts", c.row_conflicts, "requests",
            "needed PRECHARGE of another row, then ACTIVATE");
  r.counter(p + ".activates", c.activates, "commands", "ACTIVATE commands");
  r.counter(p + ".precharges", c.precharges, "banks",
            "bank precharges (PRE, banks closed by PREA, auto-precharge)");
  r.counter(p + ".refreshes", c.refreshes, "commands", "AUTO REFRESH commands");
  r.counter(p + ".queue_full_refusals", c.queue_full_refusals, "requests",
            "requests refused because the queue was full");
  r.counter(p + ".queue_occupancy_integral", c.occupancy_integral, "request*cycles",
            "queued requests summed over cycles");
  r.counter(p + ".queue_max", c.queue_max, "requests",
            "most requests queued at once (a maximum: not meaningful as a difference)");
  r.counter(p + ".bus_busy_cycles", c.bus_busy_cycles, "cycles",
            "data bus cycles carrying bursts (summed over channels in total)");
  r.counter(p + ".latency_sum_half", c.latency_sum_half, "half-cycles",
            "sum of arrival-to-last-beat latencies");
  r.counter(p + ".latency_max_half", c.latency_max_half, "half-cycles", "largest latency");
  r.counter(p + ".cycles", c.cycles, "cycles", "elapsed memory cycles");
  r.histogram(p + ".latency", c.latency_hist, ChannelCounters::kLatencyBin, "cycles",
              "arrival-to-last-beat latency distribution");
  r.formula(p + ".bandwidth", "GB/s", "bytes moved over elapsed time, idle time included",
            [p, tck](const StatsView& v) {
              double s = double(v[p + ".cycles"]) * double(tck) * 1e-12;
              return s > 0 ? double(v[p + ".bytes_read"] + v[p + ".bytes_written"]) / s * 1e-9
                           : 0.0;
            });
  r.formula(p + ".bus_utilisation", "1", "data bus busy cycles / elapsed cycles",
            [p, channels](const StatsView& v) {
              double c = double(v[p + ".cycles"]) * channels;
              return c > 0 ? double(v[p + ".bus_busy_cycles"]) / c : 0.0;
            });
  r.formula(p + ".row_hit_rate", "1", "row hits / requests served", [p](const StatsView& v) {
    double n = double(v[p + ".reads"] + v[p + ".writes"]);
    return n > 0 ? double(v[p + ".row_hits"]) / n : 0.0;
  });
  r.formula(p + ".mean_latency", "cycles", "mean arrival-to-last-beat latency",
            [p](const StatsView& v) {
              double n = double(v[p + ".reads"] + v[p + ".writes"]);
              return n > 0 ? double(v[p + ".latency_sum_half"]) / 2.0 / n : 0.0;
            });
  r.formula(p + ".mean_queue_occupancy", "requests", "mean queued requests",
            [p](const StatsView& v) {
              double c = double(v[p + ".cycles"]);
              return c > 0 ? double(v[p + ".queue_occupancy_integral"]) / c : 0.0;
            });
}

void MemorySystem::bind_stats(StatsRegistry& r, const std::string& prefix) const {
  const Tick tck = cfg_.part.tck_ps;
  for (int c = 0; c < cfg_.channels; ++c)
    bind_channel_counters(r, fmt::format("{}.ch{}", prefix, c), channel_counters(c), tck, 1);
  bind_channel_counters(r, prefix + ".total", total_, tck, cfg_.channels);
  r.formula(prefix + ".peak_bandwidth", "GB/s", "channels x bus width x 2 beats per clock",
            [peak = cfg_.peak_gbs()](const StatsView&) { return peak; });
}

}  // namespace vpsim::memory
