// Memory exports: the DRAMsim3-format request trace, the command trace, completion times,
// and the statistics (per channel, total, JSON, region of interest).
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "memory/memory_system.h"
#include "memory/traffic/stream.h"
#include "sim/error.h"
#include "sim/stats.h"
#include "sim/vcd.h"

namespace vpsim::memory {
namespace {

TEST(MemoryTrace, RequestAndCommandTraces) {
  MemoryConfig c;
  MemorySystem m(c);
  std::ostringstream req, cmd;
  m.set_request_trace(&req);
  m.set_command_trace(&cmd);
  std::vector<Completion> done;
  m.set_completion_callback([&](const Completion& d) { done.push_back(d); });
  // Two bursts in channel 0 (same row), one write in channel 1.
  ASSERT_TRUE(m.send(0x0, false, 0));
  ASSERT_TRUE(m.send(0x80, false, 0));
  ASSERT_TRUE(m.send(0x10, true, 1));
  m.drain(0);
  EXPECT_EQ(req.str(), "0x0 READ 0\n0x80 READ 0\n0x10 WRITE 1\n");
  EXPECT_EQ(cmd.str(), "0 ACT 0 0 0 0\n1 ACT 1 0 0 0\n2 RD 0 0 0 0\n3 WR 1 0 0 0\n6 RD 0 0 0 8\n");
  ASSERT_EQ(done.size(), 3u);
  EXPECT_EQ(done[0].done_half, 2u * 2 + 4 + 8);  // RD at 2: CL 2 + 4 clocks of data
  EXPECT_EQ(done[1].write, true);
  EXPECT_EQ(done[1].done_half, 2u * (3 + 1) + 8);  // WR at 3: WL 1 + 4 clocks of data
  EXPECT_EQ(done[2].done_half, 2u * 6 + 4 + 8);
}

// --mem-trace-map linear: every request's address decodes, under the bit order documented
// for DRAMsim3 ("robarabgcoch") and Ramulator 2 (RoBaRaCoCh) and sliced here by hand, to the
// channel, bank, row and column the model's controller used (its command trace: the k-th
// column command serves the k-th completion). The model's own physical addresses, under the
// default XOR bank map, land in another bank for about 3/4 of random requests.
TEST(MemoryTrace, LinearTraceDecodesToTheModelsBanks) {
  MemoryConfig c;  // default geometry: 8 channels, 4 banks, 8192 rows, 1024 columns, x16 BL8
  ASSERT_STREQ(c.address_map.c_str(), "ro-ba^ro-co-ch");
  MemorySystem m(c);
  std::ostringstream req, cmd;
  m.set_request_trace(&req, {RequestTrace::Map::Linear, RequestTrace::Format::DramSim3});
  m.set_command_trace(&cmd);
  std::vector<std::uint64_t> served;  // request ids in column-command order
  m.set_completion_callback([&](const Completion& d) { served.push_back(d.id); });
  std::mt19937_64 rng(7);
  const int n = 2000;
  std::vector<std::uint64_t> phys;
  Cycle now = 0;
  for (int i = 0; i < n; ++i) {
    const std::uint64_t a = (rng() % m.board_bytes()) & ~std::uint64_t{15};
    const bool write = rng() % 3 == 0;
    while (!m.send(a, write, now)) m.tick(now++);
    phys.push_back(a);
  }
  m.drain(now);
  struct Loc {
    int ch, bank, row, col;
  };
  // The model's locations, from its command trace "cycle CMD channel bank row column".
  std::vector<Loc> model(n, Loc{-1, -1, -1, -1});
  std::istringstream cs(cmd.str());
  std::string line;
  std::size_t k = 0;
  while (std::getline(cs, line)) {
    std::istringstream ls(line);
    std::uint64_t cycle = 0;
    std::string op;
    Loc l{};
    ls >> cycle >> op >> l.ch >> l.bank >> l.row >> l.col;
    if (op != "RD" && op != "WR" && op != "RDA" && op != "WRA") continue;
    ASSERT_LT(k, served.size());
    model[served[k++]] = l;
  }
  ASSERT_EQ(k, std::size_t(n));
  // The test's own decoder of the documented linear layout: byte 0, column-low 1-3,
  // channel 4-6, column-high 7-13, bank 14-15, row 16-28.
  auto decode = [](std::uint64_t a) {
    return Loc{int((a >> 4) & 7), int((a >> 14) & 3), int((a >> 16) & 8191),
               int(((a >> 7) & 127) << 3 | ((a >> 1) & 7))};
  };
  std::istringstream rs(req.str());
  int i = 0, other_bank = 0;
  while (std::getline(rs, line)) {
    ASSERT_LT(i, n);
    std::istringstream ls(line);
    std::string hex, kind;
    Cycle at = 0;
    ls >> hex >> kind >> at;
    const Loc t = decode(std::stoull(hex, nullptr, 16));
    const Loc& w = model[std::size_t(i)];
    EXPECT_EQ(t.ch, w.ch) << "request " << i << ": " << line;
    EXPECT_EQ(t.bank, w.bank) << "request " << i << ": " << line;
    EXPECT_EQ(t.row, w.row) << "request " << i << ": " << line;
    EXPECT_EQ(t.col, w.col) << "request " << i << ": " << line;
    if (decode(phys[std::size_t(i)]).bank != w.bank) ++other_bank;
    ++i;
  }
  EXPECT_EQ(i, n);
  // The XOR map's bank is the bank field XOR two bits folded from the row: uniform over the
  // 4 values for random rows, so 3/4 of the physical addresses name another bank (binomial,
  // n = 2000: sd 0.0097; 5 sd allowed).
  const double frac = double(other_bank) / n;
  std::printf("physical addresses decoded linearly in another bank: %.4f\n", frac);
  EXPECT_NEAR(frac, 0.75, 0.05) << "physical addresses in another bank: " << frac;
}

TEST(MemoryTrace, Ramulator2FormatAndRefusals) {
  MemoryConfig c;
  MemorySystem m(c);
  std::ostringstream req;
  m.set_request_trace(&req, {RequestTrace::Map::Physical, RequestTrace::Format::Ramulator2});
  ASSERT_TRUE(m.send(0x80, false, 0));
  ASSERT_TRUE(m.send(0x10, true, 3));
  m.drain(0);
  EXPECT_EQ(req.str(), "LD 0x80\nST 0x10\n");
  EXPECT_THROW(RequestTrace::parse_map("xor"), Error);
  EXPECT_THROW(RequestTrace::parse_format("dramsim2"), Error);
  MemoryConfig twelve;
  twelve.channels = 12;
  MemorySystem m12(twelve);
  EXPECT_THROW(m12.set_request_trace(&req, {RequestTrace::Map::Linear, RequestTrace::Format::DramSim3}),
               Error);
}

TEST(MemoryTrace, CountersJsonAndRegionOfInterest) {
  MemoryConfig c;
  MemorySystem m(c);
  StatsRegistry reg;
  m.bind_stats(reg);
  SequentialPattern a(0, 16, 8000);
  StreamResult r1 = run_stream(m, a);
  StatsSnapshot s1 = reg.snapshot();
  SequentialPattern b(1 << 20, 16, 16000);
  StreamResult r2 = run_stream(m, b, r1.end);
  StatsSnapshot roi = reg.snapshot() - s1;
  EXPECT_EQ(reg.value(s1, "memory.total.reads"), 8000u);
  EXPECT_EQ(reg.value(s1, "memory.ch2.queue_max"), 16u);  // the stream keeps queues full
  EXPECT_EQ(reg.value(roi, "memory.total.reads"), 16000u);
  EXPECT_EQ(reg.value(roi, "memory.ch3.bytes_read"), 2000u * 16);
  EXPECT_EQ(reg.value(roi, "memory.total.cycles"), r2.elapsed());
  // Bandwidth is bytes over elapsed time, idle included.
  double secs = double(r2.elapsed()) * 7.5e-9;
  EXPECT_NEAR(reg.formula_value(roi, "memory.total.bandwidth"), 16000.0 * 16 / secs * 1e-9, 1e-9);
  EXPECT_NEAR(reg.formula_value(roi, "memory.ch0.bandwidth") * 8,
              reg.formula_value(roi, "memory.total.bandwidth"), 1e-6);
  EXPECT_GT(reg.formula_value(roi, "memory.total.row_hit_rate"), 0.95);
  EXPECT_GT(reg.formula_value(roi, "memory.total.bus_utilisation"), 0.9);
  EXPECT_GT(reg.formula_value(roi, "memory.total.mean_latency"), 4.0);
  auto j = reg.to_json(roi);
  EXPECT_EQ(j["memory"]["total"]["reads"]["unit"], "requests");
  EXPECT_EQ(j["memory"]["ch7"]["reads"]["value"], 2000);
  EXPECT_TRUE(j["memory"]["total"]["latency"]["bins"].is_array());
  std::uint64_t hist = 0;
  for (auto& v : j["memory"]["total"]["latency"]["bins"]) hist += v.get<std::uint64_t>();
  EXPECT_EQ(hist, 16000u);
}

TEST(MemoryTrace, VcdShowsCommandsAndQueues) {
  MemoryConfig c;
  MemorySystem m(c);
  std::ostringstream os;
  {
    VcdWriter vcd(os);
    m.attach_vcd(vcd);
    m.send(0x0, false, 0);
    m.send(0x80, false, 0);
    m.drain(0);
  }
  const std::string s = os.str();
  EXPECT_NE(s.find("$scope module memory $end\n$scope module ch0 $end"), std::string::npos);
  // ch0 signals are ! (queue) \" (cmd) # (bank) $ (row): the queue fills to 2 at 0 ps, ACT
  // (code 1) at 0, back to 0 at 7500 ps, RD (code 4) at 15000 ps with the queue down to 1.
  EXPECT_NE(s.find("b10 !\nb1 \"\n#7500\nb0 \"\n#15000\nb100 \"\nb1 !\n"), std::string::npos) << s;
}

TEST(MemoryTrace, DeadlockReportListsQueues) {
  MemoryConfig c;
  MemorySystem m(c);
  m.send(0x40, false, 0);
  std::ostringstream os;
  m.describe(os);
  EXPECT_NE(os.str().find("channel 4: 1/16 queued"), std::string::npos) << os.str();
  EXPECT_NE(os.str().find("0x40 READ bank 0 row 0 col 0"), std::string::npos) << os.str();
}

}  // namespace
}  // namespace vpsim::memory
