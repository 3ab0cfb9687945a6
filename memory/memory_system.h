// MemorySystem — the board memory: N DDR channels, each a DdrController with its DdrDevice,
// behind one physical address map, in the memory clock domain.
//
// Ports: send(addr, write, cycle[, data]) takes one burst-sized request (false when the
// channel's queue is full: back-pressure); the completion callback reports each burst as its
// column command issues, with the half clock at which its last beat leaves the data bus (the
// callback may send more requests, with the current cycle).
// tick() visits only channels with an event due, so idle channels cost nothing. Optional
// exports: a request trace in DRAMsim3's text format ("0x<hex address> READ|WRITE <memory
// cycle>") and a command trace ("cycle command channel bank row column"). Counters per
// channel and in total (memory.chN.*, memory.total.*).
//
// Data (attach_store()): the memory then holds real bytes in a BoardStore. A write carries
// its burst at send (copied; the caller's buffer may be reused at once) and commits it when
// its column command issues; a read returns the burst as stored at that moment
// (Completion::data). Requests to one burst are never reordered against each other (read
// vs write), so a read sent after a write returns the written bytes. poke()/peek() are the
// host's untimed access. Without a store the memory is timing-only; timing is the same with
// and without one.
#pragma once

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "memory/memory_config.h"
#include "memory/store/board_store.h"
#include "memory/trace/request_trace.h"
#include "sim/clocked.h"
#include "sim/vcd.h"

namespace vpsim::memory {

class MemorySystem final : public Clocked {
 public:
  explicit MemorySystem(const MemoryConfig& cfg);

  const std::string& name() const override { return name_; }
  const MemoryConfig& config() const { return cfg_; }
  const AddressMap& map() const { return *map_; }
  const ClockDomain& clock() const { return clock_; }
  int channels() const { return cfg_.channels; }
  std::uint64_t burst_bytes() const { return map_->geometry().burst_bytes(); }
  // Bytes of the whole board (all channels).
  std::uint64_t board_bytes() const { return total_bytes_; }

  // Data: creates the BoardStore of the whole board (sparse; a no-op when attached already).
  // Attach before any request is queued.
  void attach_store();
  BoardStore* store() { return store_.get(); }
  const BoardStore* store() const { return store_.get(); }

  // One burst at physical address `addr`, arriving at memory cycle `now`. With a store
  // attached the address must be burst-aligned and a write must carry burst_bytes() of
  // `data` (BadRequest otherwise); without one `data` is ignored.
  // Inline: the checks are a few compares, and the queueing is one call from the sender.
  bool send(std::uint64_t addr, bool write, Cycle now, const std::uint8_t* data = nullptr) {
    if (addr >= total_bytes_) [[unlikely]]
      refuse(addr, write);
    // Two copies of the body: the timing-only one has no data to look at.
    if (store_) [[unlikely]] {
      if ((addr & burst_mask_) || (write && !data)) [[unlikely]]
        refuse(addr, write);
      return admit<true>(addr, write, now, write ? data : nullptr);
    }
    return admit<false>(addr, write, now, nullptr);
  }
  // Untimed host access to the store (NoStore without one): placing a volume, reading an
  // image back. Neither sees nor disturbs queued requests (a queued write still commits at
  // its column command). peek() of a burst never written fails with UnwrittenMemory.
  void poke(std::uint64_t addr, const std::uint8_t* data, std::size_t n);
  void peek(std::uint64_t addr, std::uint8_t* out, std::size_t n) const;
  bool can_accept(std::uint64_t addr) const {
    return !ctrl_[static_cast<std::size_t>(map_->channel_of(addr))]->full();
  }

  // True when a command issued (refresh, activate, precharge or column command).
  bool tick(Cycle t) override;
  // Progress for a deadlock detector: the last tick served a request (issued its column
  // command). Refresh, activate and precharge commands alone are not progress: a memory
  // whose refreshes leave no time for a request issues them forever (docs/memory.md).
  bool advanced(bool) const override { return served_last_; }
  bool served_last_tick() const { return served_last_; }
  Cycle next_event(Cycle now) const override {
    return next_ == kNever ? kNever : std::max(next_, now);
  }
  bool busy() const override { return queued_ != 0; }
  void describe(std::ostream& os) const override;
  // Runs from `now` until every queue is empty; returns the cycle of the last command + 1.
  Cycle drain(Cycle now);

  // The request trace, written as `how` says (RequestTrace; the one-argument form uses the
  // configuration's MemoryConfig::request_trace, by default the DRAMsim3 format of the
  // model's physical addresses).
  void set_request_trace(std::ostream* os, const RequestTrace& how) {
    check_request_trace(how, map_->geometry());
    req_trace_ = os;
    req_trace_how_ = how;
  }
  void set_request_trace(std::ostream* os) { set_request_trace(os, cfg_.request_trace); }
  void set_command_trace(std::ostream* os);
  void set_completion_callback(const std::function<void(const Completion&)>& cb);
  // Waveforms: per channel `queue` (requests queued), `cmd` (a one-cycle pulse of the
  // command code: 1 ACT, 2 PRE, 3 PREA, 4 RD, 5 RDA, 6 WR, 7 WRA, 8 REF, 9 MRS), `bank`,
  // `row`, under scope `<scope>.chN`. Attach before the first request.
  void attach_vcd(VcdWriter& vcd, const std::string& scope = "memory");

  // Brings elapsed-time counters and totals up to cycle `now`; call before reading stats.
  void sync(Cycle now);
  const ChannelCounters& channel_counters(int ch) const {
    return ctrl_[static_cast<std::size_t>(ch)]->counters();
  }
  const ChannelCounters& totals() const { return total_; }
  const DdrController& controller(int ch) const { return *ctrl_[static_cast<std::size_t>(ch)]; }
  void bind_stats(StatsRegistry& r, const std::string& prefix = "memory") const;

 private:
  std::string name_ = "memory";
  MemoryConfig cfg_;
  ClockDomain clock_;
  std::unique_ptr<AddressMap> map_;
  std::uint64_t total_bytes_;
  std::uint64_t burst_mask_;           // burst_bytes() - 1
  std::unique_ptr<BoardStore> store_;  // declared after map_: it refers to it
  std::vector<std::unique_ptr<DdrController>> ctrl_;
  ChannelCounters total_;
  std::ostream* req_trace_ = nullptr;
  RequestTrace req_trace_how_;
  std::uint64_t next_id_ = 0;
  // send() refuses an address beyond the memory and, with a store, an unaligned address or a
  // write without data.
  [[noreturn]] void refuse(std::uint64_t addr, bool write) const;
  // send() after the checks: queues the request (with `data` when kData).
  template <bool kData>
  bool admit(std::uint64_t addr, bool write, Cycle now, const std::uint8_t* data);
  // Caches of what would otherwise be a scan of every channel per query: the earliest
  // channel event (min of next_event(), exact at all times) and the requests queued over
  // all channels. send() and tick() are the only places a channel changes.
  void rescan_next();
  Cycle next_ = kNever;
  std::size_t queued_ = 0;
  bool served_last_ = false;  // the last tick served a request
  struct VcdChannel {
    int queue, cmd, bank, row;
    Cycle pulse = kNever;
  };
  void vcd_flush(Cycle now);
  VcdWriter* vcd_ = nullptr;
  std::vector<VcdChannel> vcd_sig_;
};

// Binds one ChannelCounters under `prefix` (counters plus bandwidth, rates, means).
void bind_channel_counters(StatsRegistry& r, const std::string& prefix, const ChannelCounters& c,
                           Tick tck_ps, int channels);

}  // namespace vpsim::memory
