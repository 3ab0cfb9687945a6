// MemorySystem — the board memory: N DDR channels, each a DdrController with its DdrDevice,
// behind one physical address map, in the memory clock domain.
//
// Ports: send(addr, write, cycle) takes one burst-sized request (false when the channel's
// queue is full: back-pressure); the completion callback reports each burst as its column
// command issues, with the half clock at which its last beat leaves the data bus. tick() visits
// only channels with an event due, so idle channels cost nothing. Optional exports: a request trace
// in DRAMsim3's text format
// ("0x<hex address> READ|WRITE <memory cycle>") and a command trace ("cycle command channel
// bank row column"). Counters per channel and in total (memory.chN.*, memory.total.*).
#pragma once

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "memory/memory_config.h"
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

  // One burst at physical address `addr`, arriving at memory cycle `now`.
  bool send(std::uint64_t addr, bool write, Cycle now);
  bool can_accept(std::uint64_t addr) const {
    return !ctrl_[static_cast<std::size_t>(map_->channel_of(addr))]->full();
  }

  bool tick(Cycle t) override;
  Cycle next_event(Cycle now) const override;
  bool busy() const override { return queued_ != 0; }
  void describe(std::ostream& os) const override;
  // Runs from `now` until every queue is empty; returns the cycle of the last command + 1.
  Cycle drain(Cycle now);

  void set_request_trace(std::ostream* os) { req_trace_ = os; }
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
  std::vector<std::unique_ptr<DdrController>> ctrl_;
  ChannelCounters total_;
  std::ostream* req_trace_ = nullptr;
  std::uint64_t next_id_ = 0;
  // Caches of what would otherwise be a scan of every channel per query: the earliest
  // channel event (min of next_event(), exact at all times) and the requests queued over
  // all channels. send() and tick() are the only places a channel changes.
  void rescan_next();
  Cycle next_ = kNever;
  std::size_t queued_ = 0;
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
