#include "memory/controller/ddr_controller.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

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
      write_hits_(static_cast<std::size_t>(part.banks), 0),
      burst_bytes_(std::uint64_t(part.bytes_per_beat()) * std::uint64_t(burst_length)),
      refresh_due_(cfg.refresh ? static_cast<Cycle>(part.trefi) : kNever) {
  if (cfg.queue_depth < 1) fail("BadParam", "queue depth {} < 1", cfg.queue_depth);
  slots_.resize(depth_);
  for (std::size_t i = depth_; i-- > 0;) free_.push_back(static_cast<int>(i));
  bank_q_.resize(static_cast<std::size_t>(part.banks));
  for (auto& q : bank_q_) q.reserve(depth_);
  next_ = refresh_due_;
}

void DdrController::admit(int slot, Cycle now) {
  const MemRequest& r = slots_[static_cast<std::size_t>(slot)].req;
  occupancy(now);
  const auto b = static_cast<std::size_t>(r.loc.bank);
  auto& q = bank_q_[b];
  // Same-burst order: only a queue holding requests of the other kind can hold one to this
  // burst (a read-only stream never looks). A newcomer that waits is no candidate: the plan
  // is made afresh at the next tick.
  if (r.write) {
    if (count_ != writes_queued_) [[unlikely]]
      plan_dirty_ |= order_after_older(slot);
    ++writes_queued_;
  } else if (writes_queued_ != 0) [[unlikely]] {
    plan_dirty_ |= order_after_older(slot);
  }
  q.push_back(slot);
  ++count_;
  c_.queue_max = std::max<std::uint64_t>(c_.queue_max, count_);
  const bool hit = dev_.open_row(r.loc.bank) == r.loc.row;
  if (hit) {
    ++hits_[static_cast<std::size_t>(r.loc.bank)];
    if (r.write) ++write_hits_[static_cast<std::size_t>(r.loc.bank)];
  }
  if (plan_dirty_) {
    // replanned at the next tick
  } else if (hit && plan_.slot >= 0 && plan_.cmd == DdrCmd::PRE && protect_ &&
             slots_[static_cast<std::size_t>(plan_.slot)].req.loc.bank == r.loc.bank) {
    plan_dirty_ = true;  // the planned PRE would now close a row this request hits
  } else if (window_ > 1 || count_ == 1) {
    // The newcomer is the youngest: it wins only by being ready earlier or by priority.
    DdrCmd cmd;
    Cycle at;
    bool h;
    candidate(slot, now, cmd, at, h);
    consider(slot, cmd, at, h ? prio_hit_ : prio_other_);
  }
  next_ = plan_dirty_ ? now : std::min(next_, plan_.at);
}

bool DdrController::order_after_older(int slot) {
  Entry& e = slots_[static_cast<std::size_t>(slot)];
  for (int s : bank_q_[static_cast<std::size_t>(e.req.loc.bank)]) {
    Entry& o = slots_[static_cast<std::size_t>(s)];
    if (o.req.write != e.req.write && same_burst(o.req, e.req)) {
      o.holds = true;
      ++e.waits;
    }
  }
  return e.waits != 0;
}

void DdrController::release_younger(std::size_t i) {
  Entry& e = slots_[i];
  for (int s : bank_q_[static_cast<std::size_t>(e.req.loc.bank)]) {
    Entry& y = slots_[static_cast<std::size_t>(s)];
    if (y.seq > e.seq && y.req.write != e.req.write && same_burst(y.req, e.req)) --y.waits;
  }
  e.holds = false;  // the slot is free again
}

void DdrController::attach_store(BoardStore* store) {
  if (count_ != 0)
    fail("BadRequest", "channel {}: a board store attached with {} requests queued", channel_,
         count_);
  store_ = store;
  wdata_.assign(store ? depth_ * burst_bytes_ : 0, 0);
}

void DdrController::capture(int slot, const std::uint8_t* data) {
  if (!store_) fail("NoStore", "channel {}: write data sent without a board store", channel_);
  std::memcpy(&wdata_[static_cast<std::size_t>(slot) * burst_bytes_], data, burst_bytes_);
}

const std::uint8_t* DdrController::transfer(std::size_t i, Cycle t) {
  const MemRequest& r = slots_[i].req;
  if (r.write) return store_->write_burst(r.addr, &wdata_[i * burst_bytes_]);
  const std::uint8_t* p = store_->read_burst(r.addr);
  if (!p) store_->fail_unwritten(r.addr, fmt::format("read id {} at memory cycle {}", r.id, t));
  return p;
}

void DdrController::trace(Cycle t, DdrCmd cmd, int bank, int row, int col) {
  last_ = {cmd, bank, row, t};
  if (!cmd_trace_) return;
  *cmd_trace_ << fmt::format("{} {} {} {} {} {}\n", t, to_string(cmd), channel_, bank, row, col);
}

bool DdrController::refresh_step(Cycle t) {
  if (dev_.open_banks() > 0) {
    Cycle e = dev_.earliest(DdrCmd::PREA, 0);
    if (e > t) return next_ = e, false;
    c_.precharges += static_cast<std::uint64_t>(dev_.open_banks());
    dev_.issue(DdrCmd::PREA, 0, 0, t);
    std::fill(hits_.begin(), hits_.end(), 0);
    std::fill(write_hits_.begin(), write_hits_.end(), 0);
    trace(t, DdrCmd::PREA, 0, 0, 0);
    next_ = t + 1;
    return true;
  }
  Cycle e = dev_.earliest(DdrCmd::REF, 0);
  if (e > t) return next_ = e, false;
  dev_.issue(DdrCmd::REF, 0, 0, t);
  trace(t, DdrCmd::REF, 0, 0, 0);
  ++c_.refreshes;
  refresh_due_ += static_cast<Cycle>(dev_.part().trefi);
  next_ = t + 1;
  return true;
}

void DdrController::candidate(int slot, Cycle from, DdrCmd& cmd, Cycle& at, bool& hit) const {
  const Entry& e = slots_[static_cast<std::size_t>(slot)];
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
  if (count_ == 0) return;
  if (window_ == 1) {  // only the oldest request competes
    int oldest = -1;
    for (const auto& q : bank_q_)
      if (!q.empty() && (oldest < 0 || slots_[static_cast<std::size_t>(q[0])].seq <
                                           slots_[static_cast<std::size_t>(oldest)].seq))
        oldest = q[0];
    DdrCmd cmd;
    Cycle at;
    bool h;
    candidate(oldest, from, cmd, at, h);
    consider(oldest, cmd, at, h ? prio_hit_ : prio_other_);
    return;
  }
  const int banks = dev_.banks();
  for (int b = 0; b < banks; ++b) {
    const auto& q = bank_q_[static_cast<std::size_t>(b)];
    if (q.empty()) continue;
    const int open = dev_.open_row(b);
    if (open < 0) {  // every request of the bank needs ACT; the oldest competes
      consider(q[0], DdrCmd::ACT, std::max(from, dev_.earliest(DdrCmd::ACT, b)), prio_other_);
      continue;
    }
    // Open bank: the oldest read hit, the oldest write hit and the oldest other request.
    // The per-bank hit counts say which kinds exist, so the scan stops once all are found.
    int rd = -1, wr = -1, other = -1;
    const int nh = hits_[static_cast<std::size_t>(b)];
    const int nw = write_hits_[static_cast<std::size_t>(b)];
    if (nh == 0) {
      other = q[0];
    } else {
      const bool any_other = nh < static_cast<int>(q.size());
      // A hit waiting for an older request to its burst is not a candidate.
      for (int s : q) {
        const Entry& e = slots_[static_cast<std::size_t>(s)];
        const MemRequest& r = e.req;
        if (r.loc.row != open) {
          if (other < 0) other = s;
        } else if (r.write) {
          if (wr < 0 && e.waits == 0) wr = s;
        } else if (rd < 0 && e.waits == 0) {
          rd = s;
        }
        if ((other >= 0 || !any_other) && (rd >= 0 || nh == nw) && (wr >= 0 || nw == 0)) break;
      }
    }
    if (rd >= 0) consider(rd, DdrCmd::RD, std::max(from, dev_.earliest(DdrCmd::RD, b)), prio_hit_);
    if (wr >= 0) consider(wr, DdrCmd::WR, std::max(from, dev_.earliest(DdrCmd::WR, b)), prio_hit_);
    if (other >= 0 && !(protect_ && hits_[static_cast<std::size_t>(b)] > 0))
      consider(other, DdrCmd::PRE, std::max(from, dev_.earliest(DdrCmd::PRE, b)), prio_other_);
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
  if (plan_.slot < 0 || plan_.at > t) {
    next_ = std::min(plan_.at, refresh_due_);
    return false;
  }
  issue(static_cast<std::size_t>(plan_.slot), plan_.cmd, t);
  replan(t + 1);
  next_ = std::min(plan_.at, refresh_due_);
  return true;
}

void DdrController::issue(std::size_t i, DdrCmd cmd, Cycle t) {
  Entry& e = slots_[i];
  const DramAddr a = e.req.loc;
  const auto b = static_cast<std::size_t>(a.bank);
  if (cmd == DdrCmd::ACT) {
    dev_.issue(cmd, a.bank, a.row, t);
    e.needed_act = true;
    ++c_.activates;
    int h = 0, hw = 0;
    for (int s : bank_q_[b]) {
      const MemRequest& r = slots_[static_cast<std::size_t>(s)].req;
      h += r.loc.row == a.row;
      hw += r.loc.row == a.row && r.write;
    }
    hits_[b] = h;
    write_hits_[b] = hw;
    trace(t, cmd, a.bank, a.row, 0);
    return;
  }
  if (cmd == DdrCmd::PRE) {
    trace(t, cmd, a.bank, dev_.open_row(a.bank), 0);
    dev_.issue(cmd, a.bank, a.row, t);
    e.needed_pre = true;
    ++c_.precharges;
    hits_[b] = 0;
    write_hits_[b] = 0;
    return;
  }
  // Column access: the policy may close the row with auto-precharge.
  --hits_[b];
  if (e.req.write) --write_hits_[b];
  if (policy_->auto_precharge(hits_[b])) {
    cmd = e.req.write ? DdrCmd::WRA : DdrCmd::RDA;
    ++c_.precharges;
  }
  const std::uint64_t done = dev_.issue(cmd, a.bank, a.row, t);
  trace(t, cmd, a.bank, a.row, a.column);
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
  const std::uint8_t* data = nullptr;
  if (store_) [[unlikely]]
    data = transfer(i, t);
  if (on_done_) on_done_({e.req.id, e.req.addr, e.req.write, e.req.arrive, done, data});
  writes_queued_ -= e.req.write;
  if (e.holds) [[unlikely]]
    release_younger(i);
  occupancy(t);
  auto& q = bank_q_[b];
  q.erase(std::find(q.begin(), q.end(), static_cast<int>(i)));
  free_.push_back(static_cast<int>(i));
  --count_;
  ++served_;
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
                    channel_, count_, depth_, next_, refresh_due_);
  for (int b = 0; b < dev_.banks(); ++b) os << " " << dev_.open_row(b);
  os << "\n";
  std::vector<const Entry*> live;
  for (const auto& q : bank_q_)
    for (int s : q) live.push_back(&slots_[static_cast<std::size_t>(s)]);
  std::sort(live.begin(), live.end(), [](auto* a, auto* b) { return a->seq < b->seq; });
  for (const Entry* e : live)
    os << fmt::format("      id {} 0x{:x} {} bank {} row {} col {} arrived {}{}\n", e->req.id,
                      e->req.addr, e->req.write ? "WRITE" : "READ", e->req.loc.bank, e->req.loc.row,
                      e->req.loc.column, e->req.arrive,
                      e->waits ? fmt::format(", waits for {} older to its burst", e->waits) : "");
}

}  // namespace vpsim::memory
