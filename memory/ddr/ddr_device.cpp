#include "memory/ddr/ddr_device.h"

#include "sim/error.h"

namespace vpsim::memory {

DdrDevice::DdrDevice(const DdrPart& part, int burst_length)
    : part_(part), bl_(burst_length), table_(build_constraints(part, burst_length)) {
  if (part_.banks < 1 || part_.banks > 64) fail("BadParam", "{} banks not supported", part_.banks);
  for (std::size_t i = 0; i < table_.size(); ++i) {
    const auto& t = table_[i];
    auto& rules = t.scope == Scope::Bank ? bank_rules_ : chan_rules_;
    rules[idx(t.prev)].push_back({t.next, t.latency_half, static_cast<int>(i)});
  }
  auto nb = static_cast<std::size_t>(part_.banks);
  bank_.assign(nb, Times{});
  Who none;
  none.fill(-1);
  chan_who_ = none;
  bank_who_.assign(nb, none);
  open_row_.assign(nb, -1);
}

bool DdrDevice::legal(DdrCmd c, int bank, int row) const {
  int open = open_row_[static_cast<std::size_t>(bank)];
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

const char* DdrDevice::binding(DdrCmd c, int bank) const {
  const auto b = static_cast<std::size_t>(bank);
  int who = chan_[idx(c)] >= bank_[b][idx(c)] ? chan_who_[idx(c)] : bank_who_[b][idx(c)];
  return who < 0 ? "" : table_[static_cast<std::size_t>(who)].name;
}

std::uint64_t DdrDevice::issue(DdrCmd c, int bank, int row, Cycle t) {
  if (bank < 0 || bank >= part_.banks) fail("IllegalCommand", "{} to bank {}", to_string(c), bank);
  if (!legal(c, bank, row))
    fail("IllegalCommand", "{} to bank {} row {} at cycle {}: bank has row {} open", to_string(c),
         bank, row, t, open_row(bank));
  if (earliest(c, bank) > t)
    fail("TimingViolation", "{} to bank {} at cycle {} violates {} (earliest {})", to_string(c),
         bank, t, binding(c, bank), earliest(c, bank));
  const std::uint64_t now = 2 * t;
  const auto b = static_cast<std::size_t>(bank);
  Times& bank_at = bank_[b];
  Who& bank_who = bank_who_[b];
  for (const Rule& r : bank_rules_[idx(c)]) {
    const std::uint64_t at = now + static_cast<std::uint64_t>(r.latency_half);
    const std::size_t n = idx(r.next);
    if (at > bank_at[n]) bank_at[n] = at, bank_who[n] = r.index;
  }
  for (const Rule& r : chan_rules_[idx(c)]) {
    const std::uint64_t at = now + static_cast<std::uint64_t>(r.latency_half);
    const std::size_t n = idx(r.next);
    if (at > chan_[n]) chan_[n] = at, chan_who_[n] = r.index;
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
      return now + static_cast<std::uint64_t>(part_.cl_half + bl_);
    case DdrCmd::WR:
      return now + static_cast<std::uint64_t>(2 * part_.wl + bl_);
    case DdrCmd::RDA:
      open_row_[b] = -1;
      --open_banks_;
      return now + static_cast<std::uint64_t>(part_.cl_half + bl_);
    case DdrCmd::WRA:
      open_row_[b] = -1;
      --open_banks_;
      return now + static_cast<std::uint64_t>(2 * part_.wl + bl_);
    case DdrCmd::REF:
    case DdrCmd::MRS:
      return 0;
  }
  return 0;
}

}  // namespace vpsim::memory
