// The board store: bytes by physical address (sparse pages, written bursts, UnwrittenMemory),
// data through the timed DDR path (captured at send, committed at the column command, read
// as stored then; same-burst order), poke/peek, and the timing being the same with and
// without a store.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <map>
#include <random>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "memory/memory_system.h"
#include "memory/store/board_store.h"
#include "memory/traffic/stream.h"
#include "sim/error.h"
#include "sim/params.h"

namespace vpsim::memory {
namespace {

using Bytes = std::vector<std::uint8_t>;

MemoryConfig config(const std::string& yaml) {
  Params p = Params::from_yaml_string(yaml);
  MemoryConfig c = MemoryConfig::from_params(p.scope("memory"));
  p.check_all_used();
  return c;
}

// Runs `f`, expecting a vpsim::Error with `code`; returns its message.
template <class F>
std::string error_of(F&& f, const std::string& code) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no " << code << " error";
  return "";
}

// n bytes that differ from stream to stream (seed) and along the stream (splitmix64).
Bytes bytes(std::uint64_t seed, std::size_t n) {
  Bytes b(n);
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull;
  for (std::size_t i = 0; i < n; i += 8) {
    z += 0x9E3779B97F4A7C15ull;
    std::uint64_t w = z;
    w = (w ^ (w >> 30)) * 0xBF58476D1CE4E5B9ull;
    w = (w ^ (w >> 27)) * 0x94D049BB133111EBull;
    w ^= w >> 31;
    for (std::size_t k = 0; k < 8 && i + k < n; ++k)
      b[i + k] = static_cast<std::uint8_t>(w >> (8 * k));
  }
  return b;
}

std::string where(const AddressMap& map, std::uint64_t addr) {
  const DramAddr d = map.decode(addr);
  return fmt::format("0x{:x} (channel {}, bank {}, row {}, column {})", addr, d.channel, d.bank,
                     d.row, d.column);
}

TEST(BoardStore, RoundTrip) {
  MemoryConfig c;
  auto map = make_address_map(c.address_map, c.geometry());
  BoardStore s(*map);
  EXPECT_EQ(s.size(), std::uint64_t(512) << 20);
  EXPECT_EQ(s.burst_bytes(), 16u);
  const std::uint64_t page = BoardStore::kPageBytes;
  // Within a burst, across bursts, across a page boundary, the top of the board.
  const struct {
    std::uint64_t addr;
    std::size_t n;
  } spans[] = {{0, 16}, {0x1003, 5}, {0x2008, 40}, {3 * page - 20, 100}, {s.size() - 48, 48}};
  for (const auto& sp : spans) {
    const Bytes in = bytes(sp.addr, sp.n);
    s.write(sp.addr, in.data(), sp.n);
    Bytes out(sp.n);
    s.read(sp.addr, out.data(), sp.n);
    EXPECT_EQ(out, in) << std::hex << sp.addr;
    for (std::uint64_t a = sp.addr; a < sp.addr + sp.n; ++a) EXPECT_TRUE(s.written(a)) << a;
  }
  // A burst written in part counts as written; its other bytes read as zero.
  Bytes burst(16);
  s.read(0x1000, burst.data(), 16);
  const Bytes five = bytes(0x1003, 5);
  EXPECT_EQ(Bytes(burst.begin(), burst.begin() + 3), Bytes(3, 0));
  EXPECT_EQ(Bytes(burst.begin() + 3, burst.begin() + 8), five);
  EXPECT_EQ(Bytes(burst.begin() + 8, burst.end()), Bytes(8, 0));
  EXPECT_FALSE(s.written(0x0fff + 0x20));
  EXPECT_FALSE(s.written(0x5000));
  EXPECT_FALSE(s.written(s.size()));
  // Overwriting part of a span keeps the rest.
  const Bytes patch = bytes(99, 7);
  s.write(0x2010, patch.data(), patch.size());
  Bytes out(40);
  s.read(0x2008, out.data(), 40);
  Bytes want = bytes(0x2008, 40);
  std::copy(patch.begin(), patch.end(), want.begin() + 8);
  EXPECT_EQ(out, want);
  // The burst path sees the same bytes.
  ASSERT_NE(s.read_burst(0x2010), nullptr);
  EXPECT_EQ(Bytes(s.read_burst(0x2010), s.read_burst(0x2010) + 16),
            Bytes(want.begin() + 8, want.begin() + 24));
  EXPECT_EQ(s.read_burst(0x5000), nullptr);
  // Beyond the board.
  error_of([&] { s.write(s.size() - 8, patch.data(), 16); }, "BadAddress");
  error_of([&] { s.read(s.size(), out.data(), 1); }, "BadAddress");
}

TEST(BoardStore, SparsePages) {
  // The paper's 2 GB board (32768 rows x 8 channels): one burst written costs one page.
  MemorySystem m(config("memory:\n  geometry:\n    rows: 32768\n"));
  EXPECT_EQ(m.board_bytes(), std::uint64_t(2) << 30);
  EXPECT_EQ(m.store(), nullptr);
  m.attach_store();
  ASSERT_NE(m.store(), nullptr);
  EXPECT_EQ(m.store()->size(), m.board_bytes());
  EXPECT_EQ(m.store()->bytes_allocated(), 0u);
  const Bytes b = bytes(1, 16);
  const std::uint64_t top = m.board_bytes() - 16;
  ASSERT_TRUE(m.send(top, true, 0, b.data()));
  m.drain(0);
  EXPECT_EQ(m.store()->pages_allocated(), 1u);
  EXPECT_EQ(m.store()->bytes_allocated(), BoardStore::kPageBytes);
  Bytes out(16);
  m.peek(top, out.data(), 16);
  EXPECT_EQ(out, b);
  // 32 bytes across a page boundary: two more pages.
  const Bytes two = bytes(2, 32);
  m.poke((std::uint64_t(1) << 30) - 16, two.data(), 32);
  EXPECT_EQ(m.store()->pages_allocated(), 3u);
  // Rewriting allocates nothing.
  m.poke(top, two.data(), 16);
  EXPECT_EQ(m.store()->pages_allocated(), 3u);
}

TEST(BoardStore, UnwrittenReadNamesTheLocation) {
  MemorySystem m{MemoryConfig{}};
  m.attach_store();
  const std::uint64_t addr = 0x1234560;
  Bytes out(16);
  std::string msg = error_of([&] { m.peek(addr, out.data(), 16); }, "UnwrittenMemory");
  EXPECT_NE(msg.find(where(m.map(), addr) + " was never written"), std::string::npos) << msg;
  // Half of the range written: the first unwritten byte is named.
  const Bytes b = bytes(3, 16);
  m.poke(addr, b.data(), 16);
  msg = error_of([&] { m.peek(addr + 8, out.data(), 16); }, "UnwrittenMemory");
  EXPECT_NE(msg.find("read of 16 bytes at 0x1234568: " + where(m.map(), addr + 16)),
            std::string::npos)
      << msg;
  // The timed read: ACT at cycle 5, RD tRCD = 2 later; the message has the memory cycle.
  const std::uint64_t cold = 0x7654320;
  ASSERT_TRUE(m.send(cold, false, 5));
  msg = error_of([&] { m.drain(5); }, "UnwrittenMemory");
  EXPECT_NE(msg.find("at memory cycle 7: " + where(m.map(), cold) + " was never written"),
            std::string::npos)
      << msg;
  const DramAddr d = m.map().decode(cold);
  EXPECT_NE(msg.find(fmt::format("channel {}, bank {}, row {}, column {}", d.channel, d.bank, d.row,
                                 d.column)),
            std::string::npos);
}

struct Done {
  std::uint64_t id;
  bool write;
  std::uint64_t done_half;
  Bytes data;
};

TEST(MemoryData, WritesCommitAtTheColumnCommand) {
  MemorySystem m{MemoryConfig{}};
  m.attach_store();
  const std::uint64_t x = 0x30;  // channel 3, bank 0, row 0, column 0
  const Bytes old_bytes = bytes(10, 16), new_bytes = bytes(11, 16);
  m.poke(x, old_bytes.data(), 16);
  std::vector<Done> done;
  m.set_completion_callback([&](const Completion& c) {
    ASSERT_NE(c.data, nullptr);
    done.push_back({c.id, c.write, c.done_half, Bytes(c.data, c.data + 16)});
  });
  std::ostringstream cmd;
  m.set_command_trace(&cmd);
  // A read queued before the write, the write, a read queued after it.
  Bytes buf = new_bytes;
  ASSERT_TRUE(m.send(x, false, 0));
  ASSERT_TRUE(m.send(x, true, 0, buf.data()));
  std::fill(buf.begin(), buf.end(), 0xEE);  // the caller's buffer is free again at once
  ASSERT_TRUE(m.send(x, false, 0));
  // Tick by tick: the store holds the old bytes until the write's column command issues.
  bool committed = false;
  for (Cycle t = 0; m.busy(); ++t) {
    m.tick(t);
    for (const Done& d : done) committed |= d.write;
    Bytes now(16);
    m.peek(x, now.data(), 16);
    EXPECT_EQ(now, committed ? new_bytes : old_bytes) << "cycle " << t;
  }
  ASSERT_EQ(done.size(), 3u);
  EXPECT_FALSE(done[0].write);
  EXPECT_EQ(done[0].data, old_bytes);
  EXPECT_TRUE(done[1].write);
  EXPECT_EQ(done[1].data, new_bytes);
  EXPECT_FALSE(done[2].write);
  EXPECT_EQ(done[2].data, new_bytes);
  // RD at 2, WR at 2 + CL + BL/2 = 8, RD at 8 + WL + BL/2 + tWTR = 14.
  EXPECT_EQ(cmd.str(), "0 ACT 3 0 0 0\n2 RD 3 0 0 0\n8 WR 3 0 0 0\n14 RD 3 0 0 0\n");
}

// An in-order requester over a list of operations: sends each as soon as the memory takes it
// (reusing one data buffer), ticks, and checks every completion against the data a
// program-order memory would hold: a read returns the last write sent before it.
struct Op {
  std::uint64_t addr;
  bool write;
};

struct StreamCheck {
  std::uint64_t reads = 0, writes = 0, mismatches = 0;
  std::uint64_t read_behind_write = 0, write_behind_read = 0;  // same-burst hazards sent
};

StreamCheck run_checked(MemorySystem& m, const std::vector<Op>& ops,
                        std::map<std::uint64_t, Bytes>& model) {
  StreamCheck k;
  const std::size_t burst = m.burst_bytes();
  std::unordered_map<std::uint64_t, Bytes> expect;  // by request id
  std::unordered_map<std::uint64_t, int> pending_writes, pending_reads;
  std::uint64_t id = 0;
  m.set_completion_callback([&](const Completion& c) {
    auto it = expect.find(c.id);
    EXPECT_NE(it, expect.end());
    EXPECT_NE(c.data, nullptr);
    if (it == expect.end() || !c.data) return;
    if (!std::equal(it->second.begin(), it->second.end(), c.data)) ++k.mismatches;
    --(c.write ? pending_writes : pending_reads)[c.addr];
    expect.erase(it);
  });
  Bytes buf(burst);
  std::size_t i = 0;
  std::uint64_t serial = 0;
  auto prepare = [&] {
    if (i < ops.size() && ops[i].write) buf = bytes(++serial, burst);
  };
  prepare();
  Cycle t = 0;
  while (i < ops.size() || m.busy()) {
    while (i < ops.size() && m.send(ops[i].addr, ops[i].write, t, buf.data())) {
      const Op& o = ops[i];
      if (o.write) {
        model[o.addr] = buf;
        ++k.writes;
        k.write_behind_read += pending_reads[o.addr] > 0;
        ++pending_writes[o.addr];
      } else {
        ++k.reads;
        k.read_behind_write += pending_writes[o.addr] > 0;
        ++pending_reads[o.addr];
      }
      expect[id++] = model.at(o.addr);
      ++i;
      prepare();
    }
    m.tick(t);
    const Cycle nt = i < ops.size() && m.can_accept(ops[i].addr) ? t + 1 : m.next_event(t + 1);
    if (nt == kNever) break;
    t = nt;
  }
  EXPECT_TRUE(expect.empty());
  m.set_completion_callback({});
  return k;
}

TEST(MemoryData, RandomWriteReadStreamsReturnWhatWasWritten) {
  // Random reads and writes on 8 and 12 channels, both schedulers and row policies: a hot set
  // of bursts in a few rows (row hits, requests to one burst queued together) and a cold set
  // over the whole board (every channel, bank and many rows). The first access to a burst is
  // a write. Every read must return the last write sent before it.
  for (int channels : {8, 12})
    for (const char* sched : {"fr-fcfs", "fcfs"})
      for (const char* policy : {"open", "closed"}) {
        MemorySystem m(
            config(fmt::format("memory:\n  channels: {}\n  scheduler: {}\n  row_policy: {}\n",
                               channels, sched, policy)));
        m.attach_store();
        std::mt19937_64 rng(std::uint64_t(channels) * 31 + sched[1] + policy[0]);
        const std::uint64_t burst = m.burst_bytes();
        std::vector<std::uint64_t> hot, cold;
        for (int k = 0; k < 6 * channels; ++k)
          hot.push_back(rng() % (std::uint64_t(channels) * 2 * 2048 / burst) * burst);
        for (int k = 0; k < 600; ++k) cold.push_back(rng() % (m.board_bytes() / burst) * burst);
        std::vector<Op> ops;
        std::unordered_map<std::uint64_t, bool> seen;
        for (int k = 0; k < 40000; ++k) {
          const std::uint64_t a =
              rng() % 10 < 6 ? hot[rng() % hot.size()] : cold[rng() % cold.size()];
          const bool w = !seen[a] || rng() % 10 < 4;
          seen[a] = true;
          ops.push_back({a, w});
        }
        std::map<std::uint64_t, Bytes> model;
        const StreamCheck k = run_checked(m, ops, model);
        const std::string what = fmt::format("{} channels, {} / {}", channels, sched, policy);
        EXPECT_EQ(k.reads + k.writes, ops.size()) << what;
        EXPECT_EQ(k.mismatches, 0u) << what;
        EXPECT_GT(k.read_behind_write, 100u) << what;
        EXPECT_GT(k.write_behind_read, 100u) << what;
        // Every channel was used, and the store holds the last write of every burst.
        for (int ch = 0; ch < channels; ++ch) EXPECT_GT(m.channel_counters(ch).writes, 0u) << what;
        Bytes out(burst);
        for (const auto& [a, b] : model) {
          m.peek(a, out.data(), burst);
          ASSERT_EQ(out, b) << what << " 0x" << std::hex << a;
        }
        std::printf(
            "%s: %llu reads, %llu writes, %llu reads behind a write, %llu writes behind "
            "a read, %zu pages\n",
            what.c_str(), (unsigned long long)k.reads, (unsigned long long)k.writes,
            (unsigned long long)k.read_behind_write, (unsigned long long)k.write_behind_read,
            m.store()->pages_allocated());
      }
}

TEST(MemoryData, RequestsWithAStoreMustCarryData) {
  MemorySystem m{MemoryConfig{}};
  m.attach_store();
  std::string msg = error_of([&] { m.send(0x100, true, 0); }, "BadRequest");
  EXPECT_NE(msg.find("write at 0x100 without data"), std::string::npos) << msg;
  const Bytes b = bytes(4, 16);
  msg = error_of([&] { m.send(0x108, true, 0, b.data()); }, "BadRequest");
  EXPECT_NE(msg.find("not aligned to the 16-byte burst"), std::string::npos) << msg;
  EXPECT_FALSE(m.busy());
  // Timing-only: no data, any address, no data in the completions.
  MemorySystem t{MemoryConfig{}};
  std::vector<const std::uint8_t*> data;
  t.set_completion_callback([&](const Completion& c) { data.push_back(c.data); });
  EXPECT_TRUE(t.send(0x100, true, 0));
  EXPECT_TRUE(t.send(0x108, false, 0));
  EXPECT_TRUE(t.send(0x200, true, 0, b.data()));            // data is ignored without a store
  msg = error_of([&] { t.attach_store(); }, "BadRequest");  // requests are queued
  t.drain(0);
  EXPECT_EQ(data, std::vector<const std::uint8_t*>(3, nullptr));
  EXPECT_EQ(t.store(), nullptr);
}

TEST(MemoryData, PokeAndPeek) {
  MemorySystem m{MemoryConfig{}};
  Bytes out(64);
  const Bytes in = bytes(5, 1000);
  error_of([&] { m.poke(0, in.data(), 16); }, "NoStore");
  error_of([&] { m.peek(0, out.data(), 16); }, "NoStore");
  m.attach_store();
  m.attach_store();  // a no-op: the data stays
  m.poke(0x3000 - 7, in.data(), in.size());
  Bytes back(in.size());
  const MemorySystem& cm = m;
  cm.peek(0x3000 - 7, back.data(), back.size());
  EXPECT_EQ(back, in);
  // A timed read of poked bytes returns them.
  Bytes got;
  m.set_completion_callback([&](const Completion& c) { got.assign(c.data, c.data + 16); });
  ASSERT_TRUE(m.send(0x3000, false, 0));
  m.drain(0);
  EXPECT_EQ(got, Bytes(in.begin() + 7, in.begin() + 23));
  error_of([&] { m.poke(m.board_bytes() - 8, in.data(), 9); }, "BadAddress");
  error_of([&] { cm.peek(m.board_bytes(), out.data(), 1); }, "BadAddress");
}

TEST(MemoryData, ACompletionCallbackMaySend) {
  // A copy engine: each read of A completes with its bytes, and the callback sends the write
  // of them to B at once (same cycle). The memory drains, and B holds A.
  MemorySystem m{MemoryConfig{}};
  m.attach_store();
  const std::uint64_t a = 0x10000, b = 0x200000, n = 64 * 16;
  const Bytes src = bytes(7, n);
  m.poke(a, src.data(), n);
  Cycle now = 0;
  int copies = 0;
  m.set_completion_callback([&](const Completion& c) {
    if (c.write) return;
    ASSERT_TRUE(m.send(b + (c.addr - a), true, now, c.data));
    ++copies;
  });
  for (std::uint64_t off = 0; off < n; off += 16) ASSERT_TRUE(m.send(a + off, false, 0));
  for (; m.busy(); ++now) {
    m.tick(now);
    ASSERT_LT(now, 10000u);
  }
  m.sync(now);
  EXPECT_EQ(copies, 64);
  EXPECT_EQ(m.totals().reads, 64u);
  EXPECT_EQ(m.totals().writes, 64u);
  Bytes out(n);
  m.peek(b, out.data(), n);
  EXPECT_EQ(out, src);
}

// A fixed mixed stream: the command trace and completion times, with or without a store.
struct Timing {
  std::string commands;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> done;  // id, done_half
  std::uint64_t row_hits;
};

Timing timed(const MemoryConfig& c, bool store) {
  MemorySystem m(c);
  // Random bursts, 30% writes, over 32 KB per channel; with a store the region is placed
  // first (untimed) so that every read finds data.
  const std::uint64_t region = std::uint64_t(c.channels) * 32768;
  if (store) {
    m.attach_store();
    const Bytes placed = bytes(6, region);
    m.poke(0, placed.data(), placed.size());
  }
  Timing r;
  std::ostringstream cmd;
  m.set_command_trace(&cmd);
  m.set_completion_callback([&](const Completion& d) {
    EXPECT_EQ(d.data != nullptr, store);
    r.done.push_back({d.id, d.done_half});
  });
  RandomPattern p(region, m.burst_bytes(), 30000, 0.3, 11);
  std::uint64_t serial = 0;
  const WriteData fill = [&](std::uint64_t, std::uint8_t* out) {
    const Bytes b = bytes(++serial, 16);
    std::copy(b.begin(), b.end(), out);
  };
  run_stream(m, p, 0, store ? fill : WriteData{});
  r.commands = cmd.str();
  r.row_hits = m.totals().row_hits;
  return r;
}

TEST(MemoryData, StoreDoesNotChangeTiming) {
  for (int channels : {8, 12}) {
    const MemoryConfig c = config(fmt::format("memory:\n  channels: {}\n", channels));
    const Timing a = timed(c, false), b = timed(c, true);
    EXPECT_EQ(a.done.size(), 30000u);
    EXPECT_TRUE(a.commands == b.commands) << channels << " channels: command traces differ";
    EXPECT_EQ(a.done, b.done) << channels;
    EXPECT_EQ(a.row_hits, b.row_hits);
  }
}

}  // namespace
}  // namespace vpsim::memory
