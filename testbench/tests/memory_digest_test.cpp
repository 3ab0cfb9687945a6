// The memory model's behaviour, locked by digests: for a matrix of configurations (8 and 12
// channels, both schedulers, both row policies, DDR-266 and DDR-333, other maps, pages, burst
// lengths, queue depths, bank counts, refresh off) and of traffic (sequential mini-blocks,
// slabs along x, y and z, uniform random reads, bursty reads and writes with data and
// same-burst hazards, a completion callback that sends), a 64-bit FNV-1a digest of the
// command trace, the request trace, every completion (id, address, kind, arrival, done time,
// data), every tick's progress and next event, the waveforms, the deadlock report and every
// counter. A change meant to keep the behaviour (host speed) must leave every digest as it
// is; one that changes the behaviour on purpose updates the table (the failure prints the
// new values).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cstring>
#include <memory>
#include <random>
#include <sstream>
#include <streambuf>
#include <string>
#include <vector>

#include "memory/memory_system.h"
#include "memory/traffic/pattern.h"
#include "sim/params.h"
#include "sim/stats.h"
#include "sim/vcd.h"

namespace vpsim::memory {
namespace {

// FNV-1a over everything written to it, as a stream buffer (traces, waveforms).
class Digest final : public std::streambuf {
 public:
  std::uint64_t value() const { return h_; }
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * 0x100000001B3ull;
  }
  void add(std::uint64_t v) { add(&v, sizeof v); }
  void add(const std::string& s) { add(s.data(), s.size()); }

 protected:
  int_type overflow(int_type c) override {
    if (c != traits_type::eof()) {
      const char ch = traits_type::to_char_type(c);
      add(&ch, 1);
    }
    return c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    add(s, static_cast<std::size_t>(n));
    return n;
  }

 private:
  std::uint64_t h_ = 0xCBF29CE484222325ull;
};

// `overrides`: "key=value ..." under memory.
MemoryConfig config(const std::string& overrides) {
  Params p;
  std::istringstream is(overrides);
  for (std::string kv; is >> kv;) p.set_override("memory." + kv);
  MemoryConfig c = MemoryConfig::from_params(p.scope("memory"));
  p.check_all_used();
  return c;
}

// One request of a traffic: sent no earlier than `at`, in order.
struct Req {
  std::uint64_t addr;
  bool write;
  Cycle at;
};

std::vector<Req> from_pattern(Pattern& p) {
  std::vector<Req> v;
  Req r{0, false, 0};
  while (p.next(r.addr, r.write)) v.push_back(r);
  return v;
}

// Traffic kinds (all burst-aligned, so that a store may be attached).
std::vector<Req> traffic(const std::string& kind, const MemorySystem& m) {
  const std::uint64_t burst = m.burst_bytes();
  std::vector<Req> v;
  if (kind == "seq" || kind == "slices") {
    // A 64 x 32 x 32 volume (32 x 16 x 16 mini-blocks) of 16-bit voxels, 32-bit for a
    // 32-byte burst.
    const int bits = burst > 16 ? 32 : 16;
    auto layout = make_block_layout("skewed", m.map(), volume_grid(64, 32, 32, bits), 0);
    for (int axis = kind == "seq" ? 2 : 0; axis < 3; ++axis) {
      SlicePattern p(*layout, axis, 4, kind == "seq" ? -1 : 5);
      for (const Req& r : from_pattern(p)) v.push_back(r);
    }
    return v;
  }
  std::mt19937_64 rng(kind.size() * 977 + std::uint64_t(m.channels()));
  if (kind == "random") {
    RandomPattern p(m.board_bytes(), burst, 8000, 0.0, rng());
    return from_pattern(p);
  }
  // "mixed": bursts of requests with idle gaps; a hot set of bursts in a few rows (row
  // hits, reads and writes to one burst queued together) and a cold set over the board.
  std::vector<std::uint64_t> hot, cold;
  const std::uint64_t row_span = std::uint64_t(m.channels()) * 2 * 2048 / burst;
  for (int k = 0; k < 5 * m.channels(); ++k) hot.push_back(rng() % row_span * burst);
  for (int k = 0; k < 400; ++k) cold.push_back(rng() % (m.board_bytes() / burst) * burst);
  Cycle at = 0;
  for (int k = 0; k < 8000; ++k) {
    if (rng() % 50 == 0) at += rng() % 600;
    if (rng() % 4 == 0) at += rng() % 8;
    const std::uint64_t a = rng() % 10 < 6 ? hot[rng() % hot.size()] : cold[rng() % cold.size()];
    v.push_back({a, rng() % 10 < 4, at});
  }
  return v;
}

// Runs `kind` on a fresh memory of `cfg` and digests everything observable.
std::uint64_t run(const MemoryConfig& cfg, const std::string& kind, bool store, bool vcd_on) {
  MemorySystem m(cfg);
  if (store) m.attach_store();
  const std::vector<Req> reqs = traffic(kind, m);
  Digest d;
  std::ostream trace(&d);
  m.set_command_trace(&trace);
  m.set_request_trace(&trace);
  std::unique_ptr<VcdWriter> vcd;
  if (vcd_on) {
    vcd = std::make_unique<VcdWriter>(trace);
    m.attach_vcd(*vcd);
  }
  StatsRegistry reg;
  m.bind_stats(reg);
  const std::uint64_t burst = m.burst_bytes();
  std::vector<std::uint8_t> buf(burst);
  auto fill = [&](std::uint64_t addr, std::uint64_t salt) {
    for (std::size_t i = 0; i < burst; ++i)
      buf[i] = static_cast<std::uint8_t>((addr >> (i % 8)) ^ (salt * 131 + i * 7));
  };
  // Reads of bursts never written are refused by the store: write each burst first.
  if (store)
    for (const Req& r : reqs) {
      fill(r.addr, 0);
      m.poke(r.addr, buf.data(), burst);
    }
  Cycle now = 0;
  std::uint64_t echoes = 0;
  m.set_completion_callback([&](const Completion& c) {
    d.add(c.id), d.add(c.addr), d.add(std::uint64_t(c.write)), d.add(c.arrive);
    d.add(c.done_half);
    if (c.data) d.add(c.data, burst);
    // Every 7th read completion sends a write of its burst at once (a copy engine).
    if (kind == "mixed" && !c.write && c.id % 7 == 0) {
      fill(c.addr, c.id);
      d.add(std::uint64_t(m.send(c.addr, true, now, buf.data())));
      ++echoes;
    }
  });
  std::size_t next = 0;
  std::uint64_t salt = 1;
  const Cycle report_at = 2000;
  bool reported = false;
  for (Cycle t = 0; next < reqs.size() || m.busy();) {
    now = t;
    while (next < reqs.size() && reqs[next].at <= t) {
      const Req& r = reqs[next];
      if (r.write) fill(r.addr, ++salt);
      if (!m.send(r.addr, r.write, t, buf.data())) break;
      ++next;
    }
    d.add(std::uint64_t(m.tick(t)));
    if (!reported && t >= report_at) {
      m.describe(trace);
      reported = true;
    }
    const Cycle ne = m.next_event(t + 1);
    d.add(ne);
    Cycle nt = ne;
    if (next < reqs.size()) {
      const Req& r = reqs[next];
      nt = std::min(nt, r.at > t ? r.at : (m.can_accept(r.addr) ? t + 1 : ne));
    }
    if (nt == kNever) {
      EXPECT_FALSE(next < reqs.size() || m.busy()) << kind << ": stalled at " << t;
      break;
    }
    t = nt;
    EXPECT_LT(t, Cycle(10000000)) << kind;
    if (t >= Cycle(10000000)) break;
  }
  d.add(echoes);
  if (vcd) vcd->flush();
  trace.flush();
  m.sync(now + 1);
  d.add(reg.to_json_string(reg.snapshot()));
  for (int ch = 0; ch < m.channels(); ++ch) {
    const DdrCommandCounts& n = m.controller(ch).device().counts();
    for (std::uint64_t k : n.issued) d.add(k);
  }
  return d.value();
}

struct Case {
  const char* overrides;
  std::uint64_t seq, slices, random, mixed;
};

// The configurations. The last column runs with a board store (and VCD for the first rows).
const Case kCases[] = {
    {"part=DDR-266-75E channels=8 scheduler=fr-fcfs row_policy=open", 0xedf9bc60914fd0f0,
     0x8653131b355b60d8, 0xcc6830f2573cd315, 0x69c23b9ec6e5f2fc},
    {"part=DDR-266-75E channels=8 scheduler=fr-fcfs row_policy=closed", 0xce036b6af775b42e,
     0x5d19c54a138c4927, 0x385444e17333ebae, 0xd5add0e25c25ca69},
    {"part=DDR-266-75E channels=8 scheduler=fcfs row_policy=open", 0x451ab90b5071c93a,
     0x8e0cf34046440723, 0xe95e187a0b9ff37b, 0xcad6fdea9ea9cb42},
    {"part=DDR-266-75E channels=8 scheduler=fcfs row_policy=closed", 0x9b81712f6d5cf494,
     0x0b508c908c500a30, 0xd86099214894a1ce, 0xe62564a77d6512b8},
    {"part=DDR-266-75E channels=12 scheduler=fr-fcfs row_policy=open", 0xdec31d65e7f908d9,
     0x098a6b6c599bb0f9, 0x1469fc7a29345487, 0x57328847da931f1b},
    {"part=DDR-266-75E channels=12 scheduler=fr-fcfs row_policy=closed", 0xa6cd32b4e7faef97,
     0xeb8418bd5f03b4af, 0x6a3a2aff4c838d99, 0xca2b0fb8193ec8c0},
    {"part=DDR-266-75E channels=12 scheduler=fcfs row_policy=open", 0x6a90f5f040803ab9,
     0xa87b73b170cf63de, 0x938d0a24603b3e9c, 0x5168801bbc885aa8},
    {"part=DDR-266-75E channels=12 scheduler=fcfs row_policy=closed", 0xa26fdfd06bf3cb7f,
     0xc5ad671b45525dd0, 0x11f1f3ff82ee8d07, 0x008baa4e1f04dd70},
    {"part=DDR-333-6T channels=8 scheduler=fr-fcfs row_policy=open", 0x64d36cca6c27e284,
     0xefbff4958d9ce613, 0x7532b09d77977324, 0x1545c96de5083a5a},
    {"part=DDR-333-6T channels=8 scheduler=fr-fcfs row_policy=closed", 0xf387175b3e13834f,
     0x6e6380f9e6cdf9bf, 0x17cb32f772d5b2f9, 0x0635fc2327a5c84e},
    {"part=DDR-333-6T channels=8 scheduler=fcfs row_policy=open", 0x1e58bf5586804ad9,
     0xa6c12f7bb82351dc, 0x77224af4fad46886, 0x68c13834b58cf363},
    {"part=DDR-333-6T channels=8 scheduler=fcfs row_policy=closed", 0xb950c7bd3dbcbcee,
     0xd23e7e5e4eb80b4c, 0xb5b2ba9d9f1a85a7, 0xd75c26766d7b6346},
    {"part=DDR-333-6T channels=12 scheduler=fr-fcfs row_policy=open", 0x37e6348d975fa847,
     0x14e59acf8fc5d587, 0x2015a19eb87760a0, 0xfde2ccd687e6226d},
    {"part=DDR-333-6T channels=12 scheduler=fr-fcfs row_policy=closed", 0x5ec79ca391126796,
     0x6c6a0d018a1b3173, 0x117cc9e4832ad110, 0xab0903c1acfc4321},
    {"part=DDR-333-6T channels=12 scheduler=fcfs row_policy=open", 0x4716d0636a2e4f24,
     0xfe17bb1ad9e73114, 0x45ffaa897883d899, 0xb5fe565dc852ea22},
    {"part=DDR-333-6T channels=12 scheduler=fcfs row_policy=closed", 0xff612bdc8d93a704,
     0xf0b87ec897778b5b, 0xd4c2f75b0df82e5b, 0x596b021ae5819854},
    {"address_map=ro-ba-co-ch", 0x642ed9e777857ac5, 0xc2d7a79304481e71, 0x73da84159641ca6c,
     0x2d3f9ad5a1361193},
    {"address_map=ro-ba-co-ch channels=12", 0xfa3501b9353d1ee5, 0xf4b71bea67d0c60b,
     0xd60c1814f26ac2a7, 0x7d57b901193c0bbc},
    {"geometry.columns=512", 0x132fdbe29881ff51, 0x413de048156c786f, 0x5f346acbbdbea110,
     0xfab4ac80c572ae1b},
    {"geometry.rows=32768", 0x57a2c07200800541, 0x8653131b355b60d8, 0xfc85359a9601bc2f,
     0x9e41fea4606aab63},
    {"geometry.banks=8", 0x51179aff44b201d9, 0xda21f0473968fff5, 0x0ffe2d5bfc26c3ae,
     0x72d1d4b23d2eb40c},
    {"geometry.banks=2 row_policy=closed", 0x968442e4da487409, 0x37bacff2093c41b0,
     0xbb97fa65e761fc35, 0x2bc57e0de9631aa2},
    {"burst_length=4", 0xb5a683f5db6dfa80, 0x29e6de46cc75b024, 0xd0b2d15ff5f778d9,
     0xf3740f4904c9d083},
    {"burst_length=2 channels=3", 0xa2925625d62c1c9e, 0x34b375d33199a5d7, 0xce5f17fb1e313148,
     0x92a89172ab5a9181},
    {"channel_width=32 channels=5", 0xa7e87e6a5003bc25, 0x7b7ab4dbb4bfd96e, 0xd4f131320b4e5dd2,
     0x9752673315e06995},
    {"queue_depth=4 scheduler=fcfs", 0x58b6bd793c8ceaa9, 0xb50c50ec0a458aa9, 0xecdacd4f392ef8d8,
     0x7e13122243cd2e7f},
    {"queue_depth=1", 0xa06f1830f9c2da15, 0xd51a08153536ed31, 0x6804f35bcd8070cd,
     0x331f43672cbddcc3},
    {"queue_depth=64 channels=16", 0x22da7f6bf5966390, 0x69d811ba4fcc022d, 0x577966eee5906747,
     0xe15b4356118d06f2},
    {"refresh=false", 0x4deedba2d1b77746, 0x0022b8aa6646caba, 0x29619818ea398c7c,
     0x0ba3a003ff415d7a},
    {"part=DDR-266-75Z", 0xf7c3cdeee87d0585, 0x1ccc5acd7318dc6c, 0x6c5991666021b4b9,
     0xadaf1018743df6b0},
    {"timing.tWTR=2 timing.tRRD=3 timing.CL_half=6 timing.tREFI=300", 0x741b5e702be40eb7,
     0x25e44f5cda558508, 0xbae5eaf6c32645b8, 0x0678d5b550acb45b},
};

TEST(MemoryDigest, BehaviourIsUnchanged) {
  std::string table;
  bool same = true;
  int row = 0;
  for (const Case& c : kCases) {
    const MemoryConfig cfg = config(c.overrides);
    const bool vcd = row++ < 4;
    const std::uint64_t got[4] = {run(cfg, "seq", false, vcd), run(cfg, "slices", false, false),
                                  run(cfg, "random", false, false), run(cfg, "mixed", true, vcd)};
    const std::uint64_t want[4] = {c.seq, c.slices, c.random, c.mixed};
    for (int k = 0; k < 4; ++k) same &= got[k] == want[k];
    table += fmt::format("    {{\"{}\", 0x{:016x}, 0x{:016x}, 0x{:016x}, 0x{:016x}}},\n",
                         c.overrides, got[0], got[1], got[2], got[3]);
  }
  EXPECT_TRUE(same) << "memory behaviour changed; digests now:\n" << table;
}

}  // namespace
}  // namespace vpsim::memory
