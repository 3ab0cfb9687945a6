// DDR1 SDRAM parts and their timing constraints, as data.
//
// A DdrPart holds the datasheet figures of one speed grade in clocks of the part's clock
// (CL in half clocks, so CL 2.5 is exact). build_constraints() turns a part and a burst
// length into the table the device model enforces: each entry says that command `next`
// may not issue earlier than `latency` half-clocks after command `prev`, either on the
// same bank (Scope::Bank) or on any bank of the channel (Scope::Channel). A new DDR flavour
// is a new preset, not new code. The DDR1 rules (MEMORY_NOTES.md):
//   read -> precharge BL/2; write -> precharge WL + BL/2 + tWR; write -> read
//   WL + BL/2 + tWTR; read -> write ceil(CL) + BL/2; auto-precharge adds tRP (and tWR for
//   writes); no tRTP, no tFAW. The parts have tRAS lockout, so tRC covers RDA -> ACT.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "memory/ddr/ddr_command.h"
#include "sim/clock.h"

namespace vpsim {
class Params;
}

namespace vpsim::memory {

struct DdrPart {
  std::string name;
  Tick tck_ps = 7500;
  int cl_half = 4;  // CAS latency in half clocks: CL2 = 4, CL2.5 = 5
  int trcd = 2, trp = 2, tras = 6, trc = 8, trfc = 10, trrd = 2, twr = 2, tmrd = 2;
  int twtr = 1, tccd = 1, wl = 1;  // write latency: 1 tCK on DDR1
  int trefi = 1040;
  // Geometry of the 512 Mb x16 part (MT46V32M16): 4 banks x 8192 rows x 1024 columns, a
  // 2 KB page, 64 MiB per channel (the 256 Mb part has 512 columns, a 1 KB page).
  int banks = 4, rows = 8192, columns = 1024, width_bits = 16;

  int cl_ceil() const { return (cl_half + 1) / 2; }
  int bytes_per_beat() const { return width_bits / 8; }
  std::uint64_t row_bytes() const {
    return std::uint64_t(columns) * std::uint64_t(bytes_per_beat());
  }
};

// Presets: "DDR-266-75E", "DDR-266-75Z", "DDR-333-6T".
const std::vector<DdrPart>& ddr_presets();
const DdrPart& find_ddr_part(const std::string& name);
// The part named by p["part"], with any timing field overridden by p["timing.<field>"].
DdrPart ddr_part_from_params(const Params& p);

enum class Scope : std::uint8_t { Bank, Channel };

struct TimingConstraint {
  DdrCmd prev, next;
  Scope scope;
  int latency_half;  // in half clocks
  const char* name;  // the datasheet rule, e.g. "tRCD"
};

std::vector<TimingConstraint> build_constraints(const DdrPart& part, int burst_length);

// The shortest AUTO REFRESH interval that still serves a request between two refreshes, in
// clocks: max(tRFC, tRC) + tRCD + max(tRAS, WL + BL/2 + tWR) + tRP (docs/memory.md, "Refresh
// bound", derives it from the table above).
int min_refresh_interval(const DdrPart& part, int burst_length);
// Fails with BadTiming when refresh is on and part.trefi is below min_refresh_interval():
// such a memory would issue refresh commands forever and never serve a request.
void check_refresh_interval(const DdrPart& part, int burst_length);

}  // namespace vpsim::memory
