#include "memory/ddr/ddr_device.h"

#include "sim/error.h"

namespace vpsim::memory {

DdrDevice::DdrDevice(const DdrPart& part, int burst_length)
    : part_(part),
      bl_(burst_length),
      read_done_half_(static_cast<std::uint64_t>(part.cl_half + burst_length)),
      write_done_half_(static_cast<std::uint64_t>(2 * part.wl + burst_length)),
      table_(build_constraints(part, burst_length)) {
  if (part_.banks < 1 || part_.banks > 64) fail("BadParam", "{} banks not supported", part_.banks);
  for (Scope scope : {Scope::Bank, Scope::Channel})
    for (int c = 0; c < kDdrCmdCount; ++c) {
      Span& span = (scope == Scope::Bank ? bank_span_ : chan_span_)[static_cast<std::size_t>(c)];
      span.begin = static_cast<std::uint32_t>(rules_.size());
      for (std::size_t i = 0; i < table_.size(); ++i) {
        const auto& t = table_[i];
        if (t.scope != scope || static_cast<int>(t.prev) != c) continue;
        rules_.push_back(
            {t.latency_half, static_cast<std::uint8_t>(t.next), static_cast<std::int16_t>(i)});
      }
      span.end = static_cast<std::uint32_t>(rules_.size());
    }
  auto nb = static_cast<std::size_t>(part_.banks);
  bank_.assign(nb, Times{});
  Who none;
  none.fill(-1);
  chan_who_ = none;
  bank_who_.assign(nb, none);
  open_row_.assign(nb, -1);
}

const char* DdrDevice::binding(DdrCmd c, int bank) const {
  const auto b = static_cast<std::size_t>(bank);
  int who = chan_[idx(c)] >= bank_[b][idx(c)] ? chan_who_[idx(c)] : bank_who_[b][idx(c)];
  return who < 0 ? "" : table_[static_cast<std::size_t>(who)].name;
}

void DdrDevice::refuse(DdrCmd c, int bank, int row, Cycle t) const {
  if (bank < 0 || bank >= part_.banks) fail("IllegalCommand", "{} to bank {}", to_string(c), bank);
  if (!legal(c, bank, row))
    fail("IllegalCommand", "{} to bank {} row {} at cycle {}: bank has row {} open", to_string(c),
         bank, row, t, open_row(bank));
  fail("TimingViolation", "{} to bank {} at cycle {} violates {} (earliest {})", to_string(c), bank,
       t, binding(c, bank), earliest(c, bank));
}

}  // namespace vpsim::memory
