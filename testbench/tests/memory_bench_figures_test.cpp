// The mem-bench figures docs/memory.md quotes ("mem-bench", "Measured"), asserted: bandwidth,
// efficiency against peak, row-hit rate and refreshes per channel of every pattern on the
// three parts, the 1 KB page, the other configurations and 12 channels.
//
// Tolerance: mem-bench's simulated figures are deterministic — the patterns are fixed (the
// random one draws from mt19937_64 with a fixed seed), the DDR model has no other input and
// no figure involves host time — so each is asserted to the precision the doc quotes it:
// half a unit of its last quoted digit (GB/s to 4 decimals: ±0.00005; a percentage to 2:
// ±0.005; a row-hit rate to 4: ±0.00005), refresh counts exactly. The host speeds in the same
// table (M requests per second) depend on the machine and are not asserted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "testbench/membench/mem_bench.h"

namespace vpsim {
namespace {

void expect_quoted(double measured, double quoted, double half_unit, const std::string& what) {
  EXPECT_LE(std::abs(measured - quoted), half_unit * (1 + 1e-12))
      << what << ": measured " << measured << ", docs/memory.md quotes " << quoted;
}

MemBenchResult bench(const std::string& pattern, std::vector<std::string> overrides) {
  MemBenchOptions o;
  o.repeats = 1;  // the simulated figures come from the first run; no host-speed median needed
  o.overrides = std::move(overrides);
  return measure_mem_bench(pattern, "", o);
}

double percent(const MemBenchResult& r) {
  return 100.0 * r.gbs / r.peak_gbs;
}

// Efficiency of each axis's slabs, from the "x-slabs: ... = 98.47% of peak" lines.
std::vector<double> axis_percent(const MemBenchResult& r) {
  std::vector<double> out;
  for (const std::string& l : r.part_lines) {
    char axis = 0;
    double gbs = 0, pct = 0;
    if (std::sscanf(l.c_str(), "%c-slabs: %lf GB/s = %lf%%", &axis, &gbs, &pct) == 3)
      out.push_back(pct);
  }
  return out;
}

struct Row {
  const char* part;
  const char* pattern;
  double gbs, pct, row_hit;
  unsigned long long refreshes;
  std::vector<double> axes;  // slices: x, y, z of peak (%)
};

void check_row(const Row& row, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> o = {std::string("memory.part=") + row.part};
  o.insert(o.end(), extra.begin(), extra.end());
  const MemBenchResult r = bench(row.pattern, o);
  const std::string what = std::string(row.part) + " " + row.pattern;
  std::printf("%s: %.4f GB/s = %.2f%% of peak, row-hit %.4f, %llu refreshes/ch\n", what.c_str(),
              r.gbs, percent(r), r.row_hit_rate, (unsigned long long)r.refreshes_per_channel);
  expect_quoted(r.gbs, row.gbs, 0.00005, what + " GB/s");
  expect_quoted(percent(r), row.pct, 0.005, what + " % of peak");
  expect_quoted(r.row_hit_rate, row.row_hit, 0.00005, what + " row-hit rate");
  EXPECT_EQ(r.refreshes_per_channel, row.refreshes) << what << " refreshes per channel";
  if (!row.axes.empty()) {
    const std::vector<double> a = axis_percent(r);
    ASSERT_EQ(a.size(), 3u) << what;
    for (int k = 0; k < 3; ++k)
      expect_quoted(a[std::size_t(k)], row.axes[std::size_t(k)], 0.005,
                    what + " " + "xyz"[k] + "-slabs % of peak");
  }
}

// docs/memory.md, mem-bench, Measured: default geometry (512 Mb x16, 2 KB rows, 512 MiB).
TEST(MemBenchFigures, DDR266_75E) {
  check_row({"DDR-266-75E", "seq", 4.2069, 98.60, 0.9883, 1022, {}});
  check_row({"DDR-266-75E", "slices", 4.2030, 98.51, 0.3295, 767, {98.47, 98.46, 98.60}});
  check_row({"DDR-266-75E", "random", 3.8307, 89.78, 0.0003, 561, {}});
}

TEST(MemBenchFigures, DDR266_75Z) {
  check_row({"DDR-266-75Z", "seq", 4.2010, 98.46, 0.9921, 1023, {}});
  check_row({"DDR-266-75Z", "slices", 4.1998, 98.43, 0.3294, 768, {98.47, 98.46, 98.38}});
  check_row({"DDR-266-75Z", "random", 3.7390, 87.63, 0.0003, 575, {}});
}

TEST(MemBenchFigures, DDR333_6T) {
  check_row({"DDR-333-6T", "seq", 5.2554, 98.54, 0.9891, 818, {}});
  check_row({"DDR-333-6T", "slices", 5.2492, 98.42, 0.3297, 614, {98.37, 98.37, 98.53}});
  check_row({"DDR-333-6T", "random", 4.6812, 87.77, 0.0003, 459, {}});
}

// "with -p memory.geometry.columns=512 the figures of the 1 KB part are 4.2018 GB/s, 98.48 %,
// 0.9805, 1023 refreshes for -75E seq and 3.8294 GB/s, 89.75 % for random"
TEST(MemBenchFigures, OneKilobytePage) {
  const MemBenchResult s = bench("seq", {"memory.geometry.columns=512"});
  expect_quoted(s.gbs, 4.2018, 0.00005, "1 KB page seq GB/s");
  expect_quoted(percent(s), 98.48, 0.005, "1 KB page seq % of peak");
  expect_quoted(s.row_hit_rate, 0.9805, 0.00005, "1 KB page seq row-hit rate");
  EXPECT_EQ(s.refreshes_per_channel, 1023u);
  const MemBenchResult r = bench("random", {"memory.geometry.columns=512"});
  expect_quoted(r.gbs, 3.8294, 0.00005, "1 KB page random GB/s");
  expect_quoted(percent(r), 89.75, 0.005, "1 KB page random % of peak");
}

// "Other configurations (DDR-266-75E, one run each)"
TEST(MemBenchFigures, OtherConfigurations) {
  expect_quoted(percent(bench("seq", {"memory.row_policy=closed"})), 98.50, 0.005, "closed seq");
  expect_quoted(percent(bench("slices", {"memory.row_policy=closed"})), 98.51, 0.005,
                "closed slices");
  const MemBenchResult f = bench("slices", {"memory.scheduler=fcfs"});
  expect_quoted(percent(f), 82.42, 0.005, "fcfs slices");
  const std::vector<double> fa = axis_percent(f);  // quoted to one decimal: ±0.05
  ASSERT_EQ(fa.size(), 3u);
  expect_quoted(fa[0], 76.1, 0.05, "fcfs x-slabs");
  expect_quoted(fa[1], 76.3, 0.05, "fcfs y-slabs");
  expect_quoted(fa[2], 98.6, 0.05, "fcfs z-slabs");
  expect_quoted(percent(bench("random", {"memory.scheduler=fcfs"})), 63.01, 0.005, "fcfs random");
  const MemBenchResult l = bench("slices", {"memory.address_map=ro-ba-co-ch"});
  expect_quoted(percent(l), 74.02, 0.005, "ro-ba-co-ch slices");
  const std::vector<double> la = axis_percent(l);
  ASSERT_EQ(la.size(), 3u);
  expect_quoted(la[0], 98.5, 0.05, "ro-ba-co-ch x-slabs");
  expect_quoted(la[1], 49.5, 0.05, "ro-ba-co-ch y-slabs");
  expect_quoted(la[2], 98.5, 0.05, "ro-ba-co-ch z-slabs");
  expect_quoted(percent(bench("seq", {"memory.refresh=false"})), 99.95, 0.005, "no refresh seq");
}

// "12 channels (-p memory.channels=12, DDR-266-75E, peak 12/8 × 4.2667 = 6.4000 GB/s)"
TEST(MemBenchFigures, TwelveChannels) {
  const std::vector<std::string> twelve = {"memory.channels=12"};
  check_row({"DDR-266-75E", "seq", 6.3103, 98.60, 0.9881, 681, {}}, twelve);
  check_row({"DDR-266-75E", "slices", 6.3040, 98.50, 0.3294, 511, {98.46, 98.45, 98.60}}, twelve);
  check_row({"DDR-266-75E", "random", 5.6703, 88.60, 0.0003, 379, {}}, twelve);
  expect_quoted(bench("seq", twelve).peak_gbs, 6.4000, 0.00005, "12-channel peak");
}

}  // namespace
}  // namespace vpsim
