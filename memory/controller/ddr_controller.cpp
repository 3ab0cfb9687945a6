#include "memory/controller/ddr_controller.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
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
      burst_bytes_(std::uint64_t(part.bytes_per_beat()) * std::uint64_t(burst_length)),
      refresh_due_(cfg.refresh ? static_cast<Cycle>(part.trefi) : kNever) {
  if (cfg.queue_depth < 1) fail("BadParam", "queue depth {} < 1", cfg.queue_depth);
  slots_.resize(depth_);
  for (std::size_t i = depth_; i-- > 0;) free_.push_back(static_cast<int>(i));
  banks_.resize(static_cast<std::size_t>(part.banks));
  for (std::size_t k = 0; k < depth_; ++k)
    close_after_.push_back(policy_->auto_precharge(static_cast<int>(k)) ? 1 : 0);
  next_ = refresh_due_;
}

void DdrController::admit(int slot, Cycle now) {
  Entry& e = slots_[static_cast<std::size_t>(slot)];
  const MemRequest& r = e.req;
  occupancy(now);
  const int bank = r.loc.bank;
  BankQueue& q = banks_[static_cast<std::size_t>(bank)];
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
  e.next = -1;
  e.prev = q.tail;
  (q.tail >= 0 ? slots_[static_cast<std::size_t>(q.tail)].next : q.head) = slot;
  q.tail = slot;
  ++q.size;
  nonempty_ |= std::uint64_t{1} << bank;
  ++count_;
  c_.queue_max = std::max<std::uint64_t>(c_.queue_max, count_);
  const int open = dev_.open_row(bank);
  const bool hit = open == r.loc.row;
  if (hit) {
    ++q.hits;
    if (r.write) ++q.write_hits;
  }
  if (plan_dirty_) {
    // replanned at the next tick
  } else if (hit && plan_.slot >= 0 && plan_.cmd == DdrCmd::PRE && protect_ &&
             slots_[static_cast<std::size_t>(plan_.slot)].req.loc.bank == bank) {
    plan_dirty_ = true;  // the planned PRE would now close a row this request hits
  } else if (window_ > 1 || count_ == 1) {
    // The newcomer is the youngest: it wins only by being ready earlier or by priority.
    const Candidate k = candidate(r, open, now);
    offer(plan_, slot, k.cmd, k.at, k.hit ? prio_hit_ : prio_other_);
  }
  next_ = plan_dirty_ ? now : std::min(next_, plan_.at);
}

bool DdrController::order_after_older(int slot) {
  Entry& e = slots_[static_cast<std::size_t>(slot)];
  for (int s = banks_[static_cast<std::size_t>(e.req.loc.bank)].head; s >= 0;) {
    Entry& o = slots_[static_cast<std::size_t>(s)];
    if (o.req.write != e.req.write && same_burst(o.req, e.req)) {
      o.holds = true;
      ++e.waits;
    }
    s = o.next;
  }
  return e.waits != 0;
}

void DdrController::release_younger(std::size_t i) {
  Entry& e = slots_[i];
  for (int s = banks_[static_cast<std::size_t>(e.req.loc.bank)].head; s >= 0;) {
    Entry& y = slots_[static_cast<std::size_t>(s)];
    if (y.seq > e.seq && y.req.write != e.req.write && same_burst(y.req, e.req)) --y.waits;
    s = y.next;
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

void DdrController::write_trace(Cycle t, DdrCmd cmd, int bank, int row, int col) {
  *cmd_trace_ << fmt::format("{} {} {} {} {} {}\n", t, to_string(cmd), channel_, bank, row, col);
}

bool DdrController::refresh_step(Cycle t) {
  if (dev_.open_banks() > 0) {
    Cycle e = dev_.earliest(DdrCmd::PREA, 0);
    if (e > t) return next_ = e, false;
    c_.precharges += static_cast<std::uint64_t>(dev_.open_banks());
    dev_.issue(DdrCmd::PREA, 0, 0, t);
    for (BankQueue& q : banks_) q.hits = q.write_hits = 0;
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

void DdrController::replan(Cycle from) {
  plan_dirty_ = false;
  Plan best;  // built in registers, stored once
  if (count_ == 0) {
    plan_ = best;
    return;
  }
  if (window_ == 1) {  // only the oldest request competes
    int oldest = -1;
    for (std::uint64_t m = nonempty_; m; m &= m - 1) {
      const int s = banks_[static_cast<std::size_t>(std::countr_zero(m))].head;
      if (oldest < 0 ||
          slots_[static_cast<std::size_t>(s)].seq < slots_[static_cast<std::size_t>(oldest)].seq)
        oldest = s;
    }
    const MemRequest& r = slots_[static_cast<std::size_t>(oldest)].req;
    const Candidate k = candidate(r, dev_.open_row(r.loc.bank), from);
    offer(best, oldest, k.cmd, k.at, k.hit ? prio_hit_ : prio_other_);
    plan_ = best;
    return;
  }
  for (std::uint64_t m = nonempty_; m; m &= m - 1) {
    const int b = std::countr_zero(m);
    const BankQueue& q = banks_[static_cast<std::size_t>(b)];
    const int open = dev_.open_row(b);
    if (open < 0) {  // every request of the bank needs ACT; the oldest competes
      offer(best, q.head, DdrCmd::ACT, std::max(from, dev_.earliest(DdrCmd::ACT, b)), prio_other_);
      continue;
    }
    // Open bank: the oldest read hit, the oldest write hit and the oldest other request.
    // The per-bank hit counts say which kinds exist, so the scan stops once all are found.
    // A PRE is not planned while hits remain and open rows are protected: then the other
    // request is not looked for.
    const int nh = q.hits, nw = q.write_hits;
    const bool pre_held = protect_ && nh > 0;
    int rd = -1, wr = -1, other = -1;
    if (nh == 0) {
      other = q.head;
    } else {
      const bool find_other = !pre_held && nh < q.size;
      // A hit waiting for an older request to its burst is not a candidate.
      for (int s = q.head; s >= 0;) {
        const Entry& e = slots_[static_cast<std::size_t>(s)];
        const MemRequest& r = e.req;
        if (r.loc.row != open) {
          if (other < 0) other = s;
        } else if (r.write) {
          if (wr < 0 && e.waits == 0) wr = s;
        } else if (rd < 0 && e.waits == 0) {
          rd = s;
        }
        if ((other >= 0 || !find_other) && (rd >= 0 || nh == nw) && (wr >= 0 || nw == 0)) break;
        s = e.next;
      }
    }
    if (rd >= 0)
      offer(best, rd, DdrCmd::RD, std::max(from, dev_.earliest(DdrCmd::RD, b)), prio_hit_);
    if (wr >= 0)
      offer(best, wr, DdrCmd::WR, std::max(from, dev_.earliest(DdrCmd::WR, b)), prio_hit_);
    if (other >= 0 && !pre_held)
      offer(best, other, DdrCmd::PRE, std::max(from, dev_.earliest(DdrCmd::PRE, b)), prio_other_);
  }
  plan_ = best;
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
  BankQueue& q = banks_[static_cast<std::size_t>(a.bank)];
  if (cmd == DdrCmd::ACT) {
    dev_.issue(DdrCmd::ACT, a.bank, a.row, t);
    e.needed_act = true;
    ++c_.activates;
    int h = 0, hw = 0;
    for (int s = q.head; s >= 0;) {
      const Entry& o = slots_[static_cast<std::size_t>(s)];
      h += o.req.loc.row == a.row;
      hw += o.req.loc.row == a.row && o.req.write;
      s = o.next;
    }
    q.hits = h;
    q.write_hits = hw;
    trace(t, DdrCmd::ACT, a.bank, a.row, 0);
    return;
  }
  if (cmd == DdrCmd::PRE) {
    trace(t, DdrCmd::PRE, a.bank, dev_.open_row(a.bank), 0);
    dev_.issue(DdrCmd::PRE, a.bank, a.row, t);
    e.needed_pre = true;
    ++c_.precharges;
    q.hits = 0;
    q.write_hits = 0;
    return;
  }
  // Column access: the policy may close the row with auto-precharge.
  const bool write = e.req.write;
  --q.hits;
  if (write) --q.write_hits;
  const int more = q.hits;
  if (more >= 0 && static_cast<std::size_t>(more) < close_after_.size()
          ? close_after_[static_cast<std::size_t>(more)] != 0
          : policy_->auto_precharge(more)) {
    cmd = write ? DdrCmd::WRA : DdrCmd::RDA;
    ++c_.precharges;
  }
  const std::uint64_t done = dev_.issue(cmd, a.bank, a.row, t);
  trace(t, cmd, a.bank, a.row, a.column);
  if (write) {
    ++c_.writes;
    c_.bytes_written += burst_bytes_;
  } else {
    ++c_.reads;
    c_.bytes_read += burst_bytes_;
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
  // Leave the bank's queue (a callback may have queued more behind it).
  (e.prev >= 0 ? slots_[static_cast<std::size_t>(e.prev)].next : q.head) = e.next;
  (e.next >= 0 ? slots_[static_cast<std::size_t>(e.next)].prev : q.tail) = e.prev;
  if (--q.size == 0) nonempty_ &= ~(std::uint64_t{1} << a.bank);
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
  for (const BankQueue& q : banks_)
    for (int s = q.head; s >= 0; s = slots_[static_cast<std::size_t>(s)].next)
      live.push_back(&slots_[static_cast<std::size_t>(s)]);
  std::sort(live.begin(), live.end(), [](auto* a, auto* b) { return a->seq < b->seq; });
  for (const Entry* e : live)
    os << fmt::format("      id {} 0x{:x} {} bank {} row {} col {} arrived {}{}\n", e->req.id,
                      e->req.addr, e->req.write ? "WRITE" : "READ", e->req.loc.bank, e->req.loc.row,
                      e->req.loc.column, e->req.arrive,
                      e->waits ? fmt::format(", waits for {} older to its burst", e->waits) : "");
}

}  // namespace vpsim::memory
