#include "memory/ddr/ddr_timing.h"

#include <algorithm>

#include "sim/error.h"
#include "sim/params.h"

namespace vpsim::memory {

const std::vector<DdrPart>& ddr_presets() {
  static const std::vector<DdrPart> presets = [] {
    std::vector<DdrPart> v;
    DdrPart e;  // Micron MT46V -75E: DDR-266 CL2, tCK 7.5 ns
    e.name = "DDR-266-75E";
    v.push_back(e);
    DdrPart z = e;  // -75Z: DDR-266 CL2 with slower row timing
    z.name = "DDR-266-75Z";
    z.trcd = 3, z.trp = 3, z.tras = 6, z.trc = 9;
    v.push_back(z);
    DdrPart t;  // -6T: DDR-333 CL2.5, tCK 6 ns
    t.name = "DDR-333-6T";
    t.tck_ps = 6000, t.cl_half = 5;
    t.trcd = 3, t.trp = 3, t.tras = 7, t.trc = 10, t.trfc = 12, t.trrd = 2, t.twr = 3;
    t.trefi = 1300;
    v.push_back(t);
    return v;
  }();
  return presets;
}

const DdrPart& find_ddr_part(const std::string& name) {
  for (const auto& p : ddr_presets())
    if (p.name == name) return p;
  std::string names;
  for (const auto& p : ddr_presets()) names += (names.empty() ? "" : ", ") + p.name;
  fail("UnknownPart", "unknown DDR part '{}' (known: {})", name, names);
}

DdrPart ddr_part_from_params(const Params& p) {
  std::vector<std::string> names;
  for (const auto& d : ddr_presets()) names.push_back(d.name);
  DdrPart part = find_ddr_part(p.choice("part", "DDR-266-75E", names, {"DDR SDRAM part preset"}));
  Params t = p.scope("timing");
  auto ov = [&](const char* key, int& field, const char* what) {
    field = t.get<int>(key, field, {what, "tCK", 0, 100000});
  };
  part.tck_ps = t.get<Tick>("tCK", part.tck_ps, {"clock period", "ps", 1000, 100000});
  ov("CL_half", part.cl_half, "CAS latency in half clocks (CL2.5 = 5)");
  ov("tRCD", part.trcd, "ACT to READ/WRITE");
  ov("tRP", part.trp, "PRECHARGE period");
  ov("tRAS", part.tras, "ACT to PRECHARGE");
  ov("tRC", part.trc, "ACT to ACT, same bank");
  ov("tRFC", part.trfc, "REFRESH to ACT/REFRESH");
  ov("tRRD", part.trrd, "ACT to ACT, different banks");
  ov("tWR", part.twr, "write recovery");
  ov("tMRD", part.tmrd, "LOAD MODE REGISTER to any command");
  ov("tWTR", part.twtr, "internal write to read");
  ov("tCCD", part.tccd, "column to column");
  ov("tREFI", part.trefi, "average refresh interval");
  Params g = p.scope("geometry");
  part.banks = g.get<int>("banks", part.banks, {"banks per device (power of two)", "banks", 1, 64});
  part.rows = g.get<int>("rows", part.rows, {"rows per bank (power of two)", "rows", 1, 1 << 20});
  part.columns =
      g.get<int>("columns", part.columns,
                 {"columns per row (power of two; 512 for a 256 Mb x16 part's 1 KB page)",
                  "columns", 8, 1 << 16});
  if (part.cl_half < 2) fail("BadParam", "CL_half {} is below 1 clock", part.cl_half);
  return part;
}

std::vector<TimingConstraint> build_constraints(const DdrPart& p, int bl) {
  if (bl != 2 && bl != 4 && bl != 8) fail("BadParam", "burst length {} is not 2, 4 or 8", bl);
  const int h = 2;  // half clocks per clock
  const int burst = bl / 2;
  const int col_to_col = std::max(p.tccd, burst);
  const int rd_pre = burst;
  const int wr_pre = p.wl + burst + p.twr;
  using C = DdrCmd;
  std::vector<TimingConstraint> v;
  auto add = [&](C a, C b, Scope s, int clocks, const char* name) {
    v.push_back({a, b, s, clocks * h, name});
  };
  // Same bank.
  add(C::ACT, C::ACT, Scope::Bank, p.trc, "tRC");
  for (C c : {C::RD, C::RDA, C::WR, C::WRA}) add(C::ACT, c, Scope::Bank, p.trcd, "tRCD");
  add(C::ACT, C::PRE, Scope::Bank, p.tras, "tRAS");
  add(C::PRE, C::ACT, Scope::Bank, p.trp, "tRP");
  add(C::RD, C::PRE, Scope::Bank, rd_pre, "RD-PRE (BL/2)");
  add(C::WR, C::PRE, Scope::Bank, wr_pre, "WR-PRE (WL+BL/2+tWR)");
  add(C::RDA, C::ACT, Scope::Bank, rd_pre + p.trp, "RDA-ACT (BL/2+tRP)");
  add(C::WRA, C::ACT, Scope::Bank, wr_pre + p.trp, "WRA-ACT (WL+BL/2+tWR+tRP)");
  // Any bank of the channel (command and data bus, refresh, mode register).
  add(C::ACT, C::ACT, Scope::Channel, p.trrd, "tRRD");
  add(C::ACT, C::PREA, Scope::Channel, p.tras, "tRAS");
  for (C a : {C::RD, C::RDA}) {
    for (C b : {C::RD, C::RDA}) add(a, b, Scope::Channel, col_to_col, "RD-RD (max(tCCD,BL/2))");
    for (C b : {C::WR, C::WRA}) add(a, b, Scope::Channel, p.cl_ceil() + burst, "RD-WR (CL+BL/2)");
  }
  for (C a : {C::WR, C::WRA}) {
    for (C b : {C::WR, C::WRA}) add(a, b, Scope::Channel, col_to_col, "WR-WR (max(tCCD,BL/2))");
    for (C b : {C::RD, C::RDA})
      add(a, b, Scope::Channel, p.wl + burst + p.twtr, "WR-RD (WL+BL/2+tWTR)");
  }
  add(C::RD, C::PREA, Scope::Channel, rd_pre, "RD-PREA (BL/2)");
  add(C::WR, C::PREA, Scope::Channel, wr_pre, "WR-PREA (WL+BL/2+tWR)");
  add(C::PREA, C::ACT, Scope::Channel, p.trp, "tRP");
  for (C b : {C::REF, C::MRS}) {
    add(C::PRE, b, Scope::Channel, p.trp, "tRP");
    add(C::PREA, b, Scope::Channel, p.trp, "tRP");
    add(C::RDA, b, Scope::Channel, rd_pre + p.trp, "RDA-REF (BL/2+tRP)");
    add(C::WRA, b, Scope::Channel, wr_pre + p.trp, "WRA-REF (WL+BL/2+tWR+tRP)");
  }
  for (C b : {C::ACT, C::REF, C::MRS}) add(C::REF, b, Scope::Channel, p.trfc, "tRFC");
  for (C b : {C::ACT, C::REF, C::MRS}) add(C::MRS, b, Scope::Channel, p.tmrd, "tMRD");
  return v;
}

int min_refresh_interval(const DdrPart& p, int bl) {
  const int wr_pre = p.wl + bl / 2 + p.twr;
  return std::max(p.trfc, p.trc) + p.trcd + std::max(p.tras, wr_pre) + p.trp;
}

void check_refresh_interval(const DdrPart& p, int bl) {
  const int need = min_refresh_interval(p, bl);
  if (p.trefi >= need) return;
  fail("BadTiming",
       "memory.timing.tREFI = {} clocks leaves no time to serve a request between refreshes "
       "({}, BL{}): it must be at least max(tRFC, tRC) + tRCD + max(tRAS, WL + BL/2 + tWR) + tRP "
       "= max({}, {}) + {} + max({}, {} + {} + {}) + {} = {} clocks (docs/memory.md, Refresh "
       "bound), or turn refresh off (memory.refresh=false)",
       p.trefi, p.name, bl, p.trfc, p.trc, p.trcd, p.tras, p.wl, bl / 2, p.twr, p.trp, need);
}

}  // namespace vpsim::memory
