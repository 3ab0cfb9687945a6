// DdrDevice — the SDRAM of one memory channel: one rank of x16 DDR1 parts sharing a
// command bus and a data bus, with per-bank row state.
//
// Ports: one command per clock (issue()), data bursts on the channel's data bus. Timing is
// enforced from the constraint table of ddr_timing.h: after each command the earliest
// issue time of every following command is raised for the bank or the whole channel, so a
// check is two array loads. Times inside are half clocks, so CL 2.5 data arrives on the
// falling edge exactly; commands issue on rising edges (whole cycles).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "memory/ddr/ddr_timing.h"

namespace vpsim::memory {

struct DdrCommandCounts {
  std::array<std::uint64_t, kDdrCmdCount> issued{};
  std::uint64_t& operator[](DdrCmd c) { return issued[static_cast<int>(c)]; }
  std::uint64_t operator[](DdrCmd c) const { return issued[static_cast<int>(c)]; }
};

class DdrDevice {
 public:
  DdrDevice(const DdrPart& part, int burst_length);

  const DdrPart& part() const { return part_; }
  int burst_length() const { return bl_; }
  int burst_cycles() const { return bl_ / 2; }
  int banks() const { return part_.banks; }

  // Row open in `bank`, or -1 when the bank is precharged.
  int open_row(int bank) const { return open_row_[static_cast<std::size_t>(bank)]; }
  int open_banks() const { return open_banks_; }

  // State rules: ACT needs a precharged bank; RD/WR/RDA/WRA/PRE need an open bank (and
  // `row` open for column commands); REF and MRS need every bank precharged.
  bool legal(DdrCmd c, int bank, int row) const;
  // Earliest cycle the timing table allows `c` to `bank` (ignores state rules).
  Cycle earliest(DdrCmd c, int bank) const {
    std::uint64_t h = std::max(chan_[idx(c)], bank_[static_cast<std::size_t>(bank)][idx(c)]);
    return (h + 1) / 2;
  }
  bool can_issue(DdrCmd c, int bank, int row, Cycle t) const {
    return legal(c, bank, row) && earliest(c, bank) <= t;
  }
  // The rule that sets earliest(c, bank) ("tRCD", ...), or "" when none binds.
  const char* binding(DdrCmd c, int bank) const;

  // Issues a command at cycle t; throws Error("TimingViolation"/"IllegalCommand") when not
  // allowed. For column commands returns the half clock at which the data burst ends on the
  // data bus (reads: 2t + CL + BL; writes: 2(t + WL) + BL), otherwise 0.
  std::uint64_t issue(DdrCmd c, int bank, int row, Cycle t);

  const DdrCommandCounts& counts() const { return counts_; }
  const std::vector<TimingConstraint>& constraints() const { return table_; }

 private:
  static std::size_t idx(DdrCmd c) { return static_cast<std::size_t>(c); }
  struct Rule {
    DdrCmd next;
    int latency_half;
    int index;  // into table_
  };
  using Times = std::array<std::uint64_t, kDdrCmdCount>;
  using Who = std::array<int, kDdrCmdCount>;
  DdrPart part_;
  int bl_;
  std::vector<TimingConstraint> table_;
  // The table by previous command, split by scope: issue() tests no scope per rule.
  std::array<std::vector<Rule>, kDdrCmdCount> bank_rules_, chan_rules_;
  Times chan_{};
  Who chan_who_{};
  std::vector<Times> bank_;
  std::vector<Who> bank_who_;
  std::vector<int> open_row_;
  int open_banks_ = 0;
  DdrCommandCounts counts_;
};

}  // namespace vpsim::memory
