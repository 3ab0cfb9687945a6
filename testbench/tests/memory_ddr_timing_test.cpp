// Gate tests for every DDR timing constraint of every preset and burst length: the
// following command is blocked at t-1 and allowed at t, and the binding rule is the one
// under test. Also CL 2.5 half-clock data timing and the state rules.
#include <gtest/gtest.h>

#include <set>

#include "memory/ddr/ddr_device.h"
#include "sim/error.h"
#include "sim/params.h"

namespace vpsim::memory {
namespace {

bool needs_open(DdrCmd c) {
  return is_column(c) || c == DdrCmd::PRE;
}
bool bank_agnostic(DdrCmd c) {
  return c == DdrCmd::PREA || c == DdrCmd::REF || c == DdrCmd::MRS;
}

struct GateResult {
  bool tight = false;
  std::string detail;
};

// Builds the smallest command history that makes constraint `k` the one that matters,
// then probes the following command.
GateResult probe(const DdrPart& part, int bl, const TimingConstraint& k) {
  DdrDevice dev(part, bl);
  const int bp = 0;
  const int bn = (k.scope == Scope::Bank || bank_agnostic(k.next)) ? 0 : 1;
  const Cycle T = 1000;
  if (needs_open(k.prev) || (needs_open(k.next) && bn == bp && k.prev != DdrCmd::ACT))
    dev.issue(DdrCmd::ACT, bp, 0, 0);
  if (needs_open(k.next) && bn != bp) dev.issue(DdrCmd::ACT, bn, 0, 10);
  dev.issue(k.prev, bp, 0, T);
  Cycle base = T;
  if (k.prev == DdrCmd::ACT && k.next == DdrCmd::ACT && bn == bp)  // tRC: close with RDA
    dev.issue(DdrCmd::RDA, bp, 0, T + static_cast<Cycle>(part.trcd));
  const Cycle want = base + static_cast<Cycle>(k.latency_half / 2);
  GateResult r;
  EXPECT_TRUE(dev.legal(k.next, bn, 0)) << k.name;
  const Cycle e = dev.earliest(k.next, bn);
  EXPECT_GE(e, want) << part.name << " BL" << bl << " " << to_string(k.prev) << "->"
                     << to_string(k.next) << " " << k.name;
  if (e == want && std::string(dev.binding(k.next, bn)) == k.name) {
    r.tight = true;
    EXPECT_FALSE(dev.can_issue(k.next, bn, 0, want - 1)) << k.name;
    EXPECT_TRUE(dev.can_issue(k.next, bn, 0, want)) << k.name;
    DdrDevice early = dev;
    EXPECT_THROW(early.issue(k.next, bn, 0, want - 1), Error) << k.name;
    EXPECT_NO_THROW(dev.issue(k.next, bn, 0, want)) << k.name;
  }
  return r;
}

TEST(DdrTiming, EveryConstraintIsATightGate) {
  for (const DdrPart& part : ddr_presets()) {
    std::vector<bool> shown;
    for (int bl : {2, 4, 8}) {
      auto table = build_constraints(part, bl);
      shown.resize(table.size(), false);
      for (std::size_t i = 0; i < table.size(); ++i)
        if (probe(part, bl, table[i]).tight) shown[i] = true;
    }
    auto table = build_constraints(part, 8);
    for (std::size_t i = 0; i < table.size(); ++i)
      EXPECT_TRUE(shown[i]) << part.name << ": " << to_string(table[i].prev) << "->"
                            << to_string(table[i].next) << " " << table[i].name
                            << " never shown tight";
  }
}

TEST(DdrTiming, PresetFiguresFromTheDatasheets) {
  const auto& e = find_ddr_part("DDR-266-75E");
  const auto& z = find_ddr_part("DDR-266-75Z");
  const auto& t = find_ddr_part("DDR-333-6T");
  EXPECT_EQ(e.tck_ps, 7500u);
  EXPECT_EQ(e.cl_half, 4);
  EXPECT_EQ(std::vector<int>({e.trcd, e.trp, e.tras, e.trc, e.trfc, e.trrd, e.twr, e.trefi}),
            std::vector<int>({2, 2, 6, 8, 10, 2, 2, 1040}));
  EXPECT_EQ(std::vector<int>({z.trcd, z.trp, z.tras, z.trc}), std::vector<int>({3, 3, 6, 9}));
  EXPECT_EQ(t.tck_ps, 6000u);
  EXPECT_EQ(t.cl_half, 5);
  EXPECT_EQ(std::vector<int>({t.trcd, t.trp, t.tras, t.trc, t.trfc, t.trrd, t.twr, t.trefi}),
            std::vector<int>({3, 3, 7, 10, 12, 2, 3, 1300}));
  EXPECT_THROW(find_ddr_part("DDR-400"), Error);
  EXPECT_THROW(build_constraints(e, 16), Error);
}

TEST(DdrTiming, Cl25DataArrivesOnTheHalfClock) {
  DdrDevice d(find_ddr_part("DDR-333-6T"), 8);
  d.issue(DdrCmd::ACT, 2, 7, 0);
  std::uint64_t end = d.issue(DdrCmd::RD, 2, 7, 3);
  EXPECT_EQ(end, 2u * 3 + 5 + 8);  // 2.5 clocks of CAS latency, 4 clocks of data
  EXPECT_EQ(end * 3000, 57000u);   // ps: 9.5 clocks after cycle 0
  // Read to write: ceil(2.5) + 4 = 7 clocks.
  EXPECT_EQ(d.earliest(DdrCmd::WR, 2), 10u);
  DdrDevice e(find_ddr_part("DDR-266-75E"), 8);
  e.issue(DdrCmd::ACT, 0, 0, 0);
  EXPECT_EQ(e.issue(DdrCmd::RD, 0, 0, 2), 2u * 2 + 4 + 8);
  EXPECT_EQ(e.earliest(DdrCmd::WR, 0), 8u);
}

TEST(DdrTiming, StateRules) {
  DdrDevice d(find_ddr_part("DDR-266-75E"), 8);
  EXPECT_THROW(d.issue(DdrCmd::RD, 0, 0, 0), Error);  // bank closed
  d.issue(DdrCmd::ACT, 0, 5, 0);
  EXPECT_THROW(d.issue(DdrCmd::ACT, 0, 6, 100), Error);  // already open
  EXPECT_THROW(d.issue(DdrCmd::RD, 0, 6, 100), Error);   // other row
  EXPECT_THROW(d.issue(DdrCmd::REF, 0, 0, 100), Error);  // bank open
  EXPECT_EQ(d.open_banks(), 1);
  d.issue(DdrCmd::PREA, 0, 0, 100);
  EXPECT_EQ(d.open_banks(), 0);
  EXPECT_NO_THROW(d.issue(DdrCmd::REF, 0, 0, 102));
  EXPECT_EQ(d.earliest(DdrCmd::ACT, 3), 112u);
  EXPECT_STREQ(d.binding(DdrCmd::ACT, 3), "tRFC");
}

TEST(DdrTiming, TimingOverridesFromParams) {
  Params p = Params::from_yaml_string(
      "part: DDR-333-6T\ntiming:\n  tRCD: 4\n  tREFI: 1000\ngeometry:\n  columns: 1024\n");
  DdrPart part = ddr_part_from_params(p);
  EXPECT_EQ(part.row_bytes(), 2048u);  // 512 Mb x16: 2 KB rows
  EXPECT_EQ(part.trcd, 4);
  EXPECT_EQ(part.trefi, 1000);
  EXPECT_EQ(part.trp, 3);
  p.check_all_used();
}

}  // namespace
}  // namespace vpsim::memory
