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
  bool legal(DdrCmd c, int bank, int row) const {
    const int open = open_row_[static_cast<std::size_t>(bank)];
    switch (c) {
      case DdrCmd::ACT:
        return open < 0;
      case DdrCmd::PRE:
        return open >= 0;
      case DdrCmd::PREA:
        return true;
      case DdrCmd::RD:
      case DdrCmd::RDA:
      case DdrCmd::WR:
      case DdrCmd::WRA:
        return open >= 0 && open == row;
      case DdrCmd::REF:
      case DdrCmd::MRS:
        return open_banks_ == 0;
    }
    return false;
  }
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
  // data bus (reads: 2t + CL + BL; writes: 2(t + WL) + BL), otherwise 0. Inline: at the
  // controller's call sites the command is mostly a constant, so the state rules fold away.
  std::uint64_t issue(DdrCmd c, int bank, int row, Cycle t) {
    if (bank < 0 || bank >= part_.banks || !legal(c, bank, row) || earliest(c, bank) > t)
        [[unlikely]]
      refuse(c, bank, row, t);
    const std::uint64_t now = 2 * t;
    const auto b = static_cast<std::size_t>(bank);
    // Raise the earliest time of every following command: the bank's rules, then the
    // channel's (each list in table order, so that the first rule to set a time binds).
    const Span bs = bank_span_[idx(c)], cs = chan_span_[idx(c)];
    Times& bank_at = bank_[b];
    Who& bank_who = bank_who_[b];
    for (const Rule *r = rules_.data() + bs.begin, *e = rules_.data() + bs.end; r != e; ++r) {
      const std::uint64_t at = now + static_cast<std::uint64_t>(r->latency_half);
      if (at > bank_at[r->next]) bank_at[r->next] = at, bank_who[r->next] = r->index;
    }
    for (const Rule *r = rules_.data() + cs.begin, *e = rules_.data() + cs.end; r != e; ++r) {
      const std::uint64_t at = now + static_cast<std::uint64_t>(r->latency_half);
      if (at > chan_[r->next]) chan_[r->next] = at, chan_who_[r->next] = r->index;
    }
    ++counts_[c];
    switch (c) {
      case DdrCmd::ACT:
        open_row_[b] = row;
        ++open_banks_;
        return 0;
      case DdrCmd::PRE:
        open_row_[b] = -1;
        --open_banks_;
        return 0;
      case DdrCmd::PREA:
        for (auto& r : open_row_) r = -1;
        open_banks_ = 0;
        return 0;
      case DdrCmd::RD:
        return now + read_done_half_;
      case DdrCmd::WR:
        return now + write_done_half_;
      case DdrCmd::RDA:
        open_row_[b] = -1;
        --open_banks_;
        return now + read_done_half_;
      case DdrCmd::WRA:
        open_row_[b] = -1;
        --open_banks_;
        return now + write_done_half_;
      case DdrCmd::REF:
      case DdrCmd::MRS:
        return 0;
    }
    return 0;
  }

  const DdrCommandCounts& counts() const { return counts_; }
  const std::vector<TimingConstraint>& constraints() const { return table_; }

 private:
  static std::size_t idx(DdrCmd c) { return static_cast<std::size_t>(c); }
  // The first failing check of issue(), as an error.
  [[noreturn]] void refuse(DdrCmd c, int bank, int row, Cycle t) const;
  // One row of the table as issue() applies it (8 bytes: a command's rules share a cache
  // line).
  struct Rule {
    std::int32_t latency_half;
    std::uint8_t next;   // command index
    std::int16_t index;  // into table_
  };
  struct Span {
    std::uint32_t begin = 0, end = 0;  // into rules_
  };
  using Times = std::array<std::uint64_t, kDdrCmdCount>;
  using Who = std::array<int, kDdrCmdCount>;
  DdrPart part_;
  int bl_;
  std::uint64_t read_done_half_, write_done_half_;  // CL + BL, 2 WL + BL
  std::vector<TimingConstraint> table_;
  // The table by previous command, split by scope: issue() tests no scope per rule. All
  // lists in one array, each a span of it.
  std::vector<Rule> rules_;
  std::array<Span, kDdrCmdCount> bank_span_, chan_span_;
  Times chan_{};
  Who chan_who_{};
  std::vector<Times> bank_;
  std::vector<Who> bank_who_;
  std::vector<int> open_row_;
  int open_banks_ = 0;
  DdrCommandCounts counts_;
};

}  // namespace vpsim::memory
