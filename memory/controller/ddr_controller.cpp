#include "memory/controller/ddr_controller.h"

#include <fmt/format.h>

#include <algorithm>

#include "memory/memory_system.h"
#include "sim/error.h"
#include "sim/stats.h"

namespace vpsim::memory {

DdrController::DdrController(int channel, const DdrPart& part, int burst_length,
                             const ControllerConfig& cfg)
    : channel_(channel),
      dev_(part, burst_length),
      depth_(static_cast<std::size_t>(cfg.queue_depth)),
      refresh_on_(cfg.refresh),
      sched_(make_scheduler(cfg.scheduler)),
      policy_(make_row_policy(cfg.row_policy)),
      window_(sched_->window()),
      protect_(sched_->protects_open_rows()),
      prio_hit_(sched_->priority(true)),
      prio_other_(sched_->priority(false)),
      hits_(static_cast<std::size_t>(part.banks), 0),
      refresh_due_(cfg.refresh ? static_cast<Cycle>(part.trefi) : kNever) {
  if (cfg.queue_depth < 1) fail("BadParam", "queue depth {} < 1", cfg.queue_depth);
  queue_.reserve(depth_);
  next_ = refresh_due_;
}

bool DdrController::enqueue(const MemRequest& r, Cycle now) {
  if (full()) {
    ++c_.queue_full_refusals;
    return false;
  }
  occupancy(now);
  queue_.push_back({r});
  const bool hit = dev_.open_row(r.loc.bank) == r.loc.row;
  if (hit) ++hits_[static_cast<std::size_t>(r.loc.bank)];
  const int idx = static_cast<int>(queue_.size()) - 1;
  if (plan_dirty_) {
    // replanned at the next tick
  } else if (hit && plan_.index >= 0 && plan_.cmd == DdrCmd::PRE && protect_ &&
             queue_[static_cast<std::size_t>(plan_.index)].req.loc.bank == r.loc.bank) {
    plan_dirty_ = true;  // the planned PRE would now close a row this request hits
  } else if (idx < window_) {
    // The newcomer is the youngest: it wins only by being ready earlier or by priority.
    DdrCmd cmd;
    Cycle at;
    bool h;
    candidate(queue_.back(), now, cmd, at, h);
    const int prio = h ? prio_hit_ : prio_other_;
    if (plan_.index < 0 || at < plan_.at || (at == plan_.at && prio < plan_.prio))
      plan_ = {idx, at, cmd, prio};
  }
  next_ = plan_dirty_ ? now : std::min(next_, plan_.at);
  return true;
}

void DdrController::trace(Cycle t, DdrCmd cmd, int bank, int row, int col) {
  *cmd_trace_ << fmt::format("{} {} {} {} {} {}\n", t, to_string(cmd), channel_, bank, row, col);
}

bool DdrController::refresh_step(Cycle t) {
  if (dev_.open_banks() > 0) {
    Cycle e = dev_.earliest(DdrCmd::PREA, 0);
    if (e > t) return next_ = e, false;
    c_.precharges += static_cast<std::uint64_t>(dev_.open_banks());
    dev_.issue(DdrCmd::PREA, 0, 0, t);
    std::fill(hits_.begin(), hits_.end(), 0);
    if (cmd_trace_) trace(t, DdrCmd::PREA, 0, 0, 0);
    next_ = t + 1;
    return true;
  }
  Cycle e = dev_.earliest(DdrCmd::REF, 0);
  if (e > t) return next_ = e, false;
  dev_.issue(DdrCmd::REF, 0, 0, t);
  if (cmd_trace_) trace(t, DdrCmd::REF, 0, 0, 0);
  ++c_.refreshes;
  refresh_due_ += static_cast<Cycle>(dev_.part().trefi);
  next_ = t + 1;
  return true;
}

void DdrController::candidate(const Entry& e, Cycle from, DdrCmd& cmd, Cycle& at, bool& hit) const {
  const DramAddr& a = e.req.loc;
  const int open = dev_.open_row(a.bank);
  hit = open == a.row;
  if (hit)
    cmd = e.req.write ? DdrCmd::WR : DdrCmd::RD;
  else
    cmd = open < 0 ? DdrCmd::ACT : DdrCmd::PRE;
  at = std::max(from, dev_.earliest(cmd, a.bank));
  if (cmd == DdrCmd::PRE && protect_ && hits_[static_cast<std::size_t>(a.bank)] > 0) at = kNever;
}

void DdrController::replan(Cycle from) {
  plan_ = Plan{};
  plan_dirty_ = false;
  // Per bank, once: the earliest cycle of each command kind.
  struct BankNext {
    int open;
    Cycle rd, wr, act, pre;
  };
  BankNext bn[64];
  const int banks = dev_.banks();
  for (int b = 0; b < banks; ++b) {
    BankNext& x = bn[b];
    x.open = dev_.open_row(b);
    x.rd = std::max(from, dev_.earliest(DdrCmd::RD, b));
    x.wr = std::max(from, dev_.earliest(DdrCmd::WR, b));
    x.act = std::max(from, dev_.earliest(DdrCmd::ACT, b));
    x.pre = protect_ && hits_[static_cast<std::size_t>(b)] > 0
                ? kNever
                : std::max(from, dev_.earliest(DdrCmd::PRE, b));
  }
  const int n = std::min(static_cast<int>(queue_.size()), window_);
  for (int i = 0; i < n; ++i) {
    const Entry& e = queue_[static_cast<std::size_t>(i)];
    const BankNext& x = bn[e.req.loc.bank];
    DdrCmd cmd;
    Cycle at;
    int prio;
    if (x.open == e.req.loc.row) {
      cmd = e.req.write ? DdrCmd::WR : DdrCmd::RD;
      at = e.req.write ? x.wr : x.rd;
      prio = prio_hit_;
    } else if (x.open < 0) {
      cmd = DdrCmd::ACT, at = x.act, prio = prio_other_;
    } else {
      cmd = DdrCmd::PRE, at = x.pre, prio = prio_other_;
    }
    if (at < plan_.at || (at == plan_.at && prio < plan_.prio)) plan_ = {i, at, cmd, prio};
  }
}

bool DdrController::tick(Cycle t) {
  if (t < next_) return false;
  if (t >= refresh_due_) {
    bool issued = refresh_step(t);
    if (issued) plan_dirty_ = true;
    return issued;
  }
  if (plan_dirty_) replan(t);
  if (plan_.index < 0 || plan_.at > t) {
    next_ = std::min(plan_.at, refresh_due_);
    return false;
  }
  issue(static_cast<std::size_t>(plan_.index), plan_.cmd, t);
  replan(t + 1);
  next_ = std::min(plan_.at, refresh_due_);
  return true;
}

void DdrController::issue(std::size_t i, DdrCmd cmd, Cycle t) {
  Entry& e = queue_[i];
  const DramAddr a = e.req.loc;
  const auto b = static_cast<std::size_t>(a.bank);
  if (cmd == DdrCmd::ACT) {
    dev_.issue(cmd, a.bank, a.row, t);
    e.needed_act = true;
    ++c_.activates;
    int h = 0;
    for (const Entry& q : queue_) h += (q.req.loc.bank == a.bank && q.req.loc.row == a.row);
    hits_[b] = h;
    if (cmd_trace_) trace(t, cmd, a.bank, a.row, 0);
    return;
  }
  if (cmd == DdrCmd::PRE) {
    if (cmd_trace_) trace(t, cmd, a.bank, dev_.open_row(a.bank), 0);
    dev_.issue(cmd, a.bank, a.row, t);
    e.needed_pre = true;
    ++c_.precharges;
    hits_[b] = 0;
    return;
  }
  // Column access: the policy may close the row with auto-precharge.
  --hits_[b];
  if (policy_->auto_precharge(hits_[b])) {
    cmd = e.req.write ? DdrCmd::WRA : DdrCmd::RDA;
    ++c_.precharges;
  }
  const std::uint64_t done = dev_.issue(cmd, a.bank, a.row, t);
  if (cmd_trace_) trace(t, cmd, a.bank, a.row, a.column);
  const std::uint64_t bytes =
      std::uint64_t(dev_.part().bytes_per_beat()) * std::uint64_t(dev_.burst_length());
  if (e.req.write) {
    ++c_.writes;
    c_.bytes_written += bytes;
  } else {
    ++c_.reads;
    c_.bytes_read += bytes;
  }
  if (!e.needed_act)
    ++c_.row_hits;
  else if (e.needed_pre)
    ++c_.row_conflicts;
  else
    ++c_.row_misses;
  c_.bus_busy_cycles += static_cast<std::uint64_t>(dev_.burst_cycles());
  const std::uint64_t lat = done - 2 * e.req.arrive;
  c_.latency_sum_half += lat;
  c_.last_data_half = std::max(c_.last_data_half, done);
  c_.latency_max_half = std::max(c_.latency_max_half, lat);
  const std::uint64_t bin = ((lat + 1) / 2) / ChannelCounters::kLatencyBin;
  ++c_.latency_hist[std::min<std::size_t>(bin, c_.latency_hist.size() - 1)];
  if (on_done_) on_done_({e.req.id, e.req.addr, e.req.write, e.req.arrive, done});
  occupancy(t);
  queue_.erase(queue_.begin() + static_cast<long>(i));
}

void DdrController::sync(Cycle now) {
  if (now > occ_t_) occupancy(now);
  c_.cycles = std::max(c_.cycles, now);
}

void DdrController::bind_stats(StatsRegistry& r, const std::string& p) const {
  bind_channel_counters(r, p, c_, dev_.part().tck_ps, 1);
}

void DdrController::describe(std::ostream& os) const {
  os << fmt::format("    channel {}: {}/{} queued, next event {}, next refresh {}, open rows:",
                    channel_, queue_.size(), depth_, next_, refresh_due_);
  for (int b = 0; b < dev_.banks(); ++b) os << " " << dev_.open_row(b);
  os << "\n";
  for (const Entry& e : queue_)
    os << fmt::format("      id {} 0x{:x} {} bank {} row {} col {} arrived {}\n", e.req.id,
                      e.req.addr, e.req.write ? "WRITE" : "READ", e.req.loc.bank, e.req.loc.row,
                      e.req.loc.column, e.req.arrive);
}

}  // namespace vpsim::memory
