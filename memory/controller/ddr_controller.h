// DdrController — the memory controller of one DDR channel, with its DdrDevice.
//
// Ports: enqueue() accepts a request into a bounded queue (false = full: back-pressure);
// one DDR command per memory clock goes to the device. Requests leave the queue when their
// column command issues; the completion callback is called then, with `done_half`, the half
// clock at which the last beat leaves the data bus (CL + BL/2 after READ, WL + BL/2 after
// WRITE, half-clock exact) — the consumer takes the data at that time. Refresh: one AUTO REFRESH is
// due every tREFI; it takes priority, closing open rows with PRECHARGE ALL first. The scheduler and
// row policy are swappable by name.
//
// Same-burst order: a request never overtakes an older queued request of the other kind
// (read vs write) to the same burst, whatever the scheduler, so reads after writes return
// the written data and reads before writes the old data.
//
// Data (optional, attach_store()): a write's burst is captured at enqueue into a slot array
// beside the queue and committed to the BoardStore when its column command issues; a read
// takes the burst as stored at that moment. Completion::data points at the bytes.
//
// Event-driven: tick(t) does nothing unless t >= next_event(); a channel with an empty
// queue sleeps until its next refresh. Counters are plain integers (bind_stats()).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "memory/address_map/address_map.h"
#include "memory/controller/row_policy.h"
#include "memory/controller/scheduler.h"
#include "memory/ddr/ddr_device.h"
#include "memory/store/board_store.h"

namespace vpsim {
class StatsRegistry;
}

namespace vpsim::memory {

struct MemRequest {
  std::uint64_t addr = 0;
  std::uint64_t id = 0;
  Cycle arrive = 0;
  DramAddr loc;
  bool write = false;
};

struct Completion {
  std::uint64_t id, addr;
  bool write;
  Cycle arrive;
  std::uint64_t done_half;  // half clock at which the burst has left the data bus
  // With a BoardStore: the burst's bytes (read: as read from the store when the column
  // command issued; write: as written). Valid only during the callback. Else nullptr.
  const std::uint8_t* data = nullptr;
};

struct ChannelCounters {
  std::uint64_t reads = 0, writes = 0, bytes_read = 0, bytes_written = 0;
  std::uint64_t row_hits = 0, row_misses = 0, row_conflicts = 0;
  std::uint64_t activates = 0, precharges = 0, refreshes = 0;
  std::uint64_t queue_full_refusals = 0;
  std::uint64_t occupancy_integral = 0;  // sum over cycles of queued requests
  std::uint64_t queue_max = 0;           // most requests queued at once
  std::uint64_t bus_busy_cycles = 0;     // data bus cycles carrying bursts
  std::uint64_t latency_sum_half = 0, latency_max_half = 0;
  std::uint64_t cycles = 0;          // elapsed memory cycles (set by sync())
  std::uint64_t last_data_half = 0;  // end of the latest data burst, half clocks
  std::vector<std::uint64_t> latency_hist = std::vector<std::uint64_t>(64, 0);  // 4-cycle bins
  static constexpr std::uint64_t kLatencyBin = 4;
};

struct ControllerConfig {
  int queue_depth = 16;
  bool refresh = true;
  std::string scheduler = "fr-fcfs";
  std::string row_policy = "open";
};

class DdrController {
 public:
  DdrController(int channel, const DdrPart& part, int burst_length, const ControllerConfig& cfg);

  int channel() const { return channel_; }
  bool full() const { return count_ >= depth_; }
  std::size_t queued() const { return count_; }
  bool busy() const { return count_ != 0; }
  // Requests served (left the queue) so far.
  std::uint64_t served() const { return served_; }

  // Accepts a decoded request at cycle `now` (its arrival). False when the queue is full.
  // Inline, so that the caller's request goes from registers straight into its slot.
  // `data`: a write's burst (burst_bytes()), copied now; only with a store attached.
  bool enqueue(const MemRequest& r, Cycle now, const std::uint8_t* data = nullptr) {
    if (full()) {
      ++c_.queue_full_refusals;
      return false;
    }
    const int slot = free_.back();
    free_.pop_back();
    Entry& e = slots_[static_cast<std::size_t>(slot)];
    // Field by field: a whole-struct copy moves 16 bytes at a time across field (and
    // padding) boundaries, which stalls on the separate stores that built `r`.
    e.req.addr = r.addr;
    e.req.id = r.id;
    e.req.arrive = r.arrive;
    e.req.loc = r.loc;
    e.req.write = r.write;
    e.seq = seq_++;
    e.needed_act = e.needed_pre = false;
    if (data) [[unlikely]]
      capture(slot, data);
    admit(slot, now);
    return true;
  }
  // Earliest cycle at which tick() can do anything.
  Cycle next_event() const { return next_; }
  // Issues at most one command at cycle t (t >= next_event()). True if one issued.
  bool tick(Cycle t);
  // Brings the time-integrated counters up to cycle `now`.
  void sync(Cycle now);

  void set_completion_callback(std::function<void(const Completion&)> cb) {
    on_done_ = std::move(cb);
  }
  // Command trace: "cycle command channel bank row column" per command.
  void set_command_trace(std::ostream* os) { cmd_trace_ = os; }
  // Data: writes carry their bytes (enqueue's `data`), committed to `store` at their column
  // command; reads take theirs from it. Requests must then be burst-aligned. Attach while
  // the queue is empty; nullptr detaches.
  void attach_store(BoardStore* store);
  std::uint64_t burst_bytes() const { return burst_bytes_; }

  const DdrDevice& device() const { return dev_; }
  const ChannelCounters& counters() const { return c_; }
  const Scheduler& scheduler() const { return *sched_; }
  const RowPolicy& row_policy() const { return *policy_; }
  Cycle next_refresh() const { return refresh_due_; }
  // The most recent command issued (for waveforms); `at` is kNever before the first.
  struct LastCommand {
    DdrCmd cmd = DdrCmd::ACT;
    int bank = 0, row = 0;
    Cycle at = kNever;
  };
  const LastCommand& last_command() const { return last_; }
  void bind_stats(StatsRegistry& r, const std::string& prefix) const;
  void describe(std::ostream& os) const;

 private:
  struct Entry {
    MemRequest req;
    std::uint64_t seq = 0;     // arrival order
    int next = -1, prev = -1;  // the bank's queue: younger and older neighbour slots
    bool needed_act = false, needed_pre = false;
    // Same-burst order: older queued requests of the other kind to this burst (this one
    // waits while any remain), and whether younger ones wait for this one.
    bool holds = false;
    std::uint16_t waits = 0;
  };
  struct Plan {
    int slot = -1;  // request to serve, -1 when the queue is empty
    Cycle at = kNever;
    DdrCmd cmd = DdrCmd::ACT;
    int prio = 0;
    std::uint64_t seq = 0;
    // Serve (at, prio, seq) before this plan?
    bool beaten_by(Cycle a, int p, std::uint64_t s) const {
      return a < at || (a == at && (p < prio || (p == prio && s < seq)));
    }
  };
  // Queues the request just stored in `slot` and updates the plan (enqueue()'s slow part).
  void admit(int slot, Cycle now);
  // Same-burst order: counts the older requests the newcomer in `slot` must wait for (true
  // if any), and at issue releases the younger ones that waited for slot `i`.
  bool order_after_older(int slot);
  void release_younger(std::size_t i);
  bool same_burst(const MemRequest& a, const MemRequest& b) const {
    return ((a.addr ^ b.addr) & ~(burst_bytes_ - 1)) == 0;
  }
  // Data: copies a write's burst into the slot array; moves a column command's burst to or
  // from the store (returns the bytes for the completion).
  void capture(int slot, const std::uint8_t* data);
  const std::uint8_t* transfer(std::size_t i, Cycle t);
  bool refresh_step(Cycle t);
  // Next command of request `r`, whose bank has row `open` open (-1: none), and the cycle it
  // can issue (>= from); `hit`: a column access to the open row. Returned by value and given
  // the row the caller has read: at admit() it stays in registers (no stores through
  // references, no second look at the bank).
  struct Candidate {
    DdrCmd cmd;
    Cycle at;
    bool hit;
  };
  Candidate candidate(const MemRequest& r, int open, Cycle from) const {
    const bool hit = open == r.loc.row;
    const DdrCmd cmd =
        hit ? (r.write ? DdrCmd::WR : DdrCmd::RD) : (open < 0 ? DdrCmd::ACT : DdrCmd::PRE);
    if (cmd == DdrCmd::PRE && protect_ && banks_[static_cast<std::size_t>(r.loc.bank)].hits > 0)
      return {cmd, kNever, hit};
    return {cmd, std::max(from, dev_.earliest(cmd, r.loc.bank)), hit};
  }
  void replan(Cycle from);
  // Makes `slot`'s command the plan `p` if it goes first.
  void offer(Plan& p, int slot, DdrCmd cmd, Cycle at, int prio) const {
    const std::uint64_t s = slots_[static_cast<std::size_t>(slot)].seq;
    if (p.beaten_by(at, prio, s)) p = {slot, at, cmd, prio, s};
  }
  void issue(std::size_t i, DdrCmd cmd, Cycle t);
  void trace(Cycle t, DdrCmd cmd, int bank, int row, int col) {
    last_ = {cmd, bank, row, t};
    if (cmd_trace_) [[unlikely]]
      write_trace(t, cmd, bank, row, col);
  }
  void write_trace(Cycle t, DdrCmd cmd, int bank, int row, int col);
  void occupancy(Cycle t) {
    c_.occupancy_integral += count_ * (t - occ_t_);
    occ_t_ = t;
  }

  int channel_;
  DdrDevice dev_;
  std::size_t depth_;
  bool refresh_on_;
  std::unique_ptr<Scheduler> sched_;
  std::unique_ptr<RowPolicy> policy_;
  int window_;
  bool protect_;
  int prio_hit_, prio_other_;
  // Requests live in fixed slots; each bank keeps its slots in arrival order (a list
  // through Entry::next/prev). Requests of one bank that need the same command are ready at
  // the same cycle, so the scheduler's choice is among the oldest of each kind per bank:
  // planning costs O(banks), not O(queue), and only banks with requests are visited.
  struct BankQueue {
    int head = -1, tail = -1;  // oldest and youngest slot
    int size = 0;
    int hits = 0;        // queued requests hitting the open row
    int write_hits = 0;  // ... of which writes
  };
  std::vector<Entry> slots_;
  std::vector<int> free_;
  std::vector<BankQueue> banks_;
  std::uint64_t nonempty_ = 0;  // bit b: bank b has requests
  // The row policy's answer for every possible count of further hits (0 .. depth - 1).
  std::vector<std::uint8_t> close_after_;
  std::size_t count_ = 0;
  std::uint64_t served_ = 0;
  std::uint64_t seq_ = 0;
  Plan plan_;
  bool plan_dirty_ = false;
  std::size_t writes_queued_ = 0;  // of count_ (same-burst order checks)
  std::uint64_t burst_bytes_;
  BoardStore* store_ = nullptr;
  std::vector<std::uint8_t> wdata_;  // per slot: a queued write's burst (with a store)
  Cycle next_ = kNever;
  Cycle refresh_due_;
  Cycle occ_t_ = 0;
  ChannelCounters c_;
  std::function<void(const Completion&)> on_done_;
  std::ostream* cmd_trace_ = nullptr;
  LastCommand last_;
};

}  // namespace vpsim::memory
