// Tests of sim/ statistics, parameters and the VCD writer.
#include <gtest/gtest.h>

#include <sstream>

#include "sim/error.h"
#include "sim/params.h"
#include "sim/stats.h"
#include "sim/vcd.h"

namespace vpsim {
namespace {

TEST(Stats, HierarchicalJsonAndRegionOfInterest) {
  std::uint64_t reads = 0, cycles = 0;
  std::vector<std::uint64_t> lat(4, 0);
  StatsRegistry r;
  r.counter("mem.ch0.reads", reads, "requests", "reads served");
  r.counter("mem.cycles", cycles, "cycles", "elapsed memory cycles");
  r.histogram("mem.ch0.latency", lat, 10, "cycles", "read latency");
  r.formula("mem.ch0.reads_per_cycle", "1/cycle", "reads per cycle", [](const StatsView& v) {
    return v["mem.cycles"] ? double(v["mem.ch0.reads"]) / double(v["mem.cycles"]) : 0.0;
  });
  reads = 5, cycles = 10, lat[1] = 2;
  StatsSnapshot start = r.snapshot();
  reads = 25, cycles = 30, lat[1] = 7, lat[3] = 1;
  StatsSnapshot roi = r.snapshot() - start;
  EXPECT_EQ(r.value(roi, "mem.ch0.reads"), 20u);
  EXPECT_DOUBLE_EQ(r.formula_value(roi, "mem.ch0.reads_per_cycle"), 1.0);
  auto j = r.to_json(roi);
  EXPECT_EQ(j["mem"]["ch0"]["reads"]["value"], 20);
  EXPECT_EQ(j["mem"]["ch0"]["reads"]["unit"], "requests");
  EXPECT_EQ(j["mem"]["ch0"]["latency"]["bins"][1], 5);
  EXPECT_EQ(j["mem"]["ch0"]["latency"]["bins"][3], 1);
  EXPECT_DOUBLE_EQ(j["mem"]["ch0"]["reads_per_cycle"]["value"].get<double>(), 1.0);
  EXPECT_THROW(r.counter("mem.ch0.reads", reads, "", ""), Error);
  EXPECT_THROW(r.counter("mem.ch0", reads, "", ""), Error);  // already a group
  EXPECT_THROW(r.value(roi, "mem.nope"), Error);
}

TEST(Params, DeclaredAtUseWithDefaultsRangesAndUnknownKeys) {
  Params p = Params::from_yaml_string(
      "memory:\n  channels: 4\n  part: DDR-333-6T\n  scheduler: frfcfs\ntypo_key: 3\n", "hw.yaml");
  Params m = p.scope("memory");
  EXPECT_EQ(m.get<int>("channels", 8, {"memory channels", "channels", 1, 64}), 4);
  EXPECT_EQ(m.get<int>("queue_depth", 16, {"request queue depth", "requests", 1, 1024}), 16);
  EXPECT_EQ(m.choice("part", "DDR-266-75E", {"DDR-266-75E", "DDR-333-6T"}, {"part"}), "DDR-333-6T");
  EXPECT_THROW(m.choice("scheduler", "fcfs", {"fcfs", "fr-fcfs"}, {"scheduler"}), Error);
  try {
    p.check_all_used();
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "UnknownKey");
    EXPECT_NE(std::string(e.what()).find("typo_key"), std::string::npos);
  }
  EXPECT_THROW(m.require<int>("banks", {"banks"}), Error);
  p.set_override("memory.channels=100");
  EXPECT_THROW(m.get<int>("channels", 8, {"memory channels", "channels", 1, 64}), Error);
  p.set_override("memory.channels=x");
  EXPECT_THROW(m.get<int>("channels", 8, {"memory channels", "channels", 1, 64}), Error);
  EXPECT_NE(p.help().find("memory.queue_depth"), std::string::npos);
  EXPECT_THROW(Params::from_yaml_string("a: 1\na: 2\n"), Error);
}

TEST(Vcd, WritesOnlyChanges) {
  std::ostringstream os;
  {
    VcdWriter w(os);
    int a = w.add_signal("top.mem", "busy", 1);
    int b = w.add_signal("top.mem", "queue", 8);
    w.change(a, 0, 1);
    w.change(b, 7500, 3);
    w.change(b, 15000, 3);  // unchanged: not written
    w.change(a, 15000, 0);
    EXPECT_THROW(w.change(a, 10, 1), Error);
  }
  std::string s = os.str();
  EXPECT_NE(s.find("$scope module top $end\n$scope module mem $end"), std::string::npos) << s;
  EXPECT_NE(s.find("$var wire 8 \" queue $end"), std::string::npos) << s;
  EXPECT_NE(s.find("#7500\nb11 \"\n#15000\n0!\n"), std::string::npos) << s;
}

}  // namespace
}  // namespace vpsim
