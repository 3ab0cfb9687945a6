// The memory system (8 channels, and 12 for a channel count that is not a power of two):
// address map bits, mini-block layouts, peak sequential bandwidth with refresh, random-read
// row-hit rate against its closed form, and channel balance of slice and oblique footprint
// reads.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numeric>
#include <set>

#include "memory/memory_system.h"
#include "memory/traffic/stream.h"
#include "sim/error.h"
#include "sim/params.h"

namespace vpsim::memory {
namespace {

MemoryConfig config(const std::string& yaml) {
  Params p = Params::from_yaml_string(yaml);
  MemoryConfig c = MemoryConfig::from_params(p.scope("memory"));
  p.check_all_used();
  return c;
}

TEST(AddressMap, BitsAndRoundTrip) {
  MemoryConfig c;
  auto lin = make_address_map("ro-ba-co-ch", c.geometry());
  // Default geometry (512 Mb x16: 1024 columns, 2 KB rows): bits 0..3 burst, 4..6 channel,
  // 7..13 column-high, 14..15 bank, 16..28 row.
  std::uint64_t a = (std::uint64_t(5) << 16) | (std::uint64_t(2) << 14) | (std::uint64_t(3) << 7) |
                    (std::uint64_t(6) << 4) | 0x6;
  DramAddr d = lin->decode(a);
  EXPECT_EQ(d.channel, 6);
  EXPECT_EQ(d.bank, 2);
  EXPECT_EQ(d.row, 5);
  EXPECT_EQ(d.column, 3 * 8 + 3);
  auto x = make_address_map("ro-ba^ro-co-ch", c.geometry());
  EXPECT_EQ(x->decode(a).bank, 2 ^ (5 & 3) ^ ((5 >> 2) & 3));  // row folded: 01 ^ 01
  EXPECT_EQ(c.geometry().total_bytes(), std::uint64_t(512) << 20);
  EXPECT_EQ(MemorySystem(c).board_bytes(), std::uint64_t(512) << 20);
  for (std::uint64_t local : {0ull, 16ull, 1024ull, 4096ull, 123456ull * 16})
    for (int ch = 0; ch < 8; ++ch) {
      std::uint64_t p = x->compose(ch, local);
      EXPECT_EQ(x->decode(p).channel, ch);
      EXPECT_EQ(x->local_of(p), local);
    }
  EXPECT_NE(lin->describe().find("channel      bits  4..6"), std::string::npos) << lin->describe();
  EXPECT_NE(lin->describe().find("row          bits 16..28"), std::string::npos) << lin->describe();
  EXPECT_THROW(make_address_map("nope", c.geometry()), Error);
}

TEST(AddressMap, BoardSizeFollowsTheGeometry) {
  // 512 Mb x16 parts by default: 64 MiB per channel, 512 MiB on 8 channels; the 256 Mb
  // part's 1 KB page (512 columns) halves it, 32768 rows give the paper's 2 GB board.
  EXPECT_EQ(MemorySystem(MemoryConfig{}).board_bytes(), std::uint64_t(512) << 20);
  EXPECT_EQ(MemoryConfig{}.geometry().channel_bytes(), std::uint64_t(64) << 20);
  EXPECT_EQ(MemoryConfig{}.geometry().row_bytes(), 2048u);
  EXPECT_EQ(MemorySystem(config("memory:\n  geometry:\n    columns: 512\n")).board_bytes(),
            std::uint64_t(256) << 20);
  EXPECT_EQ(MemorySystem(config("memory:\n  geometry:\n    rows: 32768\n")).board_bytes(),
            std::uint64_t(2048) << 20);
  EXPECT_EQ(MemorySystem(config("memory:\n  channels: 12\n")).board_bytes(), std::uint64_t(768)
                                                                                 << 20);
}

TEST(AddressMap, TwelveChannelsDecodeByResidue) {
  MemoryConfig c = config("memory:\n  channels: 12\n");
  EXPECT_EQ(c.geometry().total_bytes(), std::uint64_t(12 * 64) << 20);
  auto lin = make_address_map("ro-ba-co-ch", c.geometry());
  // q = address >> 4; channel = q mod 12; q / 12 holds column-high (bits 0..6), bank
  // field (7..8) and row (9..21).
  const std::uint64_t lq = (std::uint64_t(5) << 9) | (std::uint64_t(2) << 7) | 3;
  const std::uint64_t a = ((lq * 12 + 11) << 4) | 0x6;
  DramAddr d = lin->decode(a);
  EXPECT_EQ(d.channel, 11);
  EXPECT_EQ(d.bank, 2);
  EXPECT_EQ(d.row, 5);
  EXPECT_EQ(d.column, 3 * 8 + 3);
  EXPECT_EQ(lin->local_of(a), (lq << 4) | 0x6);
  auto x = make_address_map("ro-ba^ro-co-ch", c.geometry());
  EXPECT_EQ(x->decode(a).bank, 2 ^ (5 & 3) ^ ((5 >> 2) & 3));
  DramAddr last = x->decode(c.geometry().total_bytes() - 1);  // top byte of the last channel
  EXPECT_EQ(last.channel, 11);
  EXPECT_EQ(last.row, 8191);
  EXPECT_EQ(last.column, 1023);
  EXPECT_NE(lin->describe().find("channel      q mod 12"), std::string::npos) << lin->describe();
  EXPECT_NE(lin->describe().find("row          bits  9..21 of q / 12"), std::string::npos)
      << lin->describe();
  // docs/memory.md's example: 0x1_43B6 -> q = 5179 = 12 * 431 + 7; Q = 431 = 0b11_0101111:
  // column-high 47, bank field 3, row 0; byte 6 of the burst -> column 379.
  DramAddr e = x->decode(0x143B6);
  EXPECT_EQ(e.channel, 7);
  EXPECT_EQ(e.bank, 3);
  EXPECT_EQ(e.row, 0);
  EXPECT_EQ(e.column, 379);
}

TEST(AddressMap, EveryChannelCountRoundTrips) {
  // 1..16 channels, both maps: compose and decode are inverse, consecutive bursts visit the
  // channels in turn, and for a power of two the address is the bit slicing of the default
  // 8-channel table (channel field above the burst, the channel-local offset around it).
  for (int n = 1; n <= 16; ++n)
    for (const char* name : {"ro-ba-co-ch", "ro-ba^ro-co-ch"}) {
      MemoryConfig c = config("memory:\n  channels: " + std::to_string(n) + "\n");
      auto m = make_address_map(name, c.geometry());
      const std::uint64_t total = c.geometry().total_bytes();
      const std::uint64_t span = c.geometry().channel_bytes();
      const std::uint64_t locals[] = {0, 6, 16, 1040, 4096, 123456 * 16 + 9, span - 16, span - 1};
      for (std::uint64_t local : locals)
        for (int ch = 0; ch < n; ++ch) {
          const std::uint64_t p = m->compose(ch, local);
          ASSERT_LT(p, total) << n << " " << name;
          EXPECT_EQ(m->channel_of(p), ch);
          EXPECT_EQ(m->decode(p).channel, ch);
          ASSERT_EQ(m->local_of(p), local) << n << " " << name << " ch " << ch;
          if (std::has_single_bit(unsigned(n))) {
            const int cb = std::countr_zero(unsigned(n));
            EXPECT_EQ(p, ((local >> 4) << (4 + cb)) | (std::uint64_t(ch) << 4) | (local & 15));
          }
        }
      std::uint64_t seed = 12345;
      for (int i = 0; i < 2000; ++i) {  // decode then compose gives the address back
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        const std::uint64_t p = (seed >> 11) % total;
        DramAddr d = m->decode(p);
        EXPECT_EQ(m->compose(d.channel, m->local_of(p)), p);
        EXPECT_EQ(d.channel, int((p >> 4) % std::uint64_t(n)));
        EXPECT_LT(d.row, c.geometry().rows);
      }
      for (std::uint64_t b = 0; b < 64; ++b)
        EXPECT_EQ(m->channel_of(b * 16 + 3), int(b % std::uint64_t(n)));
    }
}

TEST(Layout, MiniBlocksAndStampsAreBijectiveBursts) {
  for (int n : {12, 3}) {  // channel counts that are not a power of two, both layouts
    MemoryConfig cn = config("memory:\n  channels: " + std::to_string(n) + "\n");
    auto map = make_address_map(cn.address_map, cn.geometry());
    for (const char* name : {"skewed", "linear"})
      for (int bits : {16, 32}) {
        auto lay = make_block_layout(name, *map, volume_grid(50, 14, 6, bits), 0);
        auto next = make_block_layout(name, *map, image_grid(30, 22, 32), lay->local_span());
        if (std::string(name) == "skewed") {  // y step: coprime to N, nearest 0.382 N
          EXPECT_EQ(lay->channel_of(0, 1, 0), n == 12 ? 5 : 1);
          EXPECT_EQ(lay->channel_of(1, 0, 1), 2);
        }
        std::set<std::uint64_t> seen;
        for (const BlockLayout* l : {lay.get(), next.get()}) {
          const auto& g = l->grid();
          for (int z = 0; z < g.nz; ++z)
            for (int y = 0; y < g.ny; ++y)
              for (int x = 0; x < g.nx; ++x)
                for (int k = 0; k < l->bursts_per_block(); ++k) {
                  std::uint64_t a = l->burst_address(x, y, z, k);
                  // A linear block's bursts run on through the channels; its channel is
                  // that of burst 0.
                  if (k == 0 || std::string(name) == "skewed") {
                    EXPECT_EQ(map->decode(a).channel, l->channel_of(x, y, z));
                  }
                  if (l == lay.get()) {
                    EXPECT_LT(map->local_of(a), lay->local_span()) << n << " " << name;
                  }
                  EXPECT_TRUE(seen.insert(a).second) << n << " " << name;
                }
        }
      }
  }
  MemoryConfig c;
  auto map = make_address_map(c.address_map, c.geometry());
  for (int bits : {16, 32}) {
    auto lay = make_block_layout("skewed", *map, volume_grid(20, 14, 6, bits), 0);
    std::set<std::uint64_t> seen;
    const auto& g = lay->grid();
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x)
          for (int k = 0; k < lay->bursts_per_block(); ++k) {
            std::uint64_t a = lay->burst_address(x, y, z, k);
            EXPECT_EQ(map->decode(a).channel, lay->channel_of(x, y, z));
            EXPECT_TRUE(seen.insert(a).second);
          }
    EXPECT_EQ(lay->bursts_per_block(), bits / 16);
  }
  auto stamps = make_block_layout("skewed", *map, image_grid(64, 64, 64), 1 << 20);
  EXPECT_EQ(stamps->bursts_per_block(), 2);
  // 8-bit mini-blocks are one BL4 burst; with BL8 they are refused.
  EXPECT_THROW(make_block_layout("skewed", *map, volume_grid(8, 8, 8, 8), 0), Error);
  MemoryConfig c4 = config("memory:\n  burst_length: 4\n");
  auto map4 = make_address_map(c4.address_map, c4.geometry());
  EXPECT_EQ(make_block_layout("skewed", *map4, volume_grid(8, 8, 8, 8), 0)->bursts_per_block(), 1);
}

struct SeqFigures {
  double gbs, peak;
  std::uint64_t refreshes;
  Cycle elapsed;
  int trefi;
};

SeqFigures sequential(const std::string& part, std::uint64_t blocks, int channels = 8,
                      bool refresh = true) {
  MemoryConfig c = config("memory:\n  part: " + part + "\n  channels: " + std::to_string(channels) +
                          "\n  refresh: " + (refresh ? "true" : "false") + "\n");
  MemorySystem m(c);
  auto lay = make_block_layout("skewed", m.map(), volume_grid(256, 256, 256, 16), 0);
  SlicePattern p(*lay, 2, 0, static_cast<int>(blocks / (128 * 128)));
  StreamResult r = run_stream(m, p);
  const auto& t = m.totals();
  EXPECT_EQ(t.reads, r.requests);
  double secs = double(r.elapsed()) * double(c.part.tck_ps) * 1e-12;
  // Every refresh that came due was issued, except one due during the final burst's drain,
  // which is still pending at the end.
  for (int ch = 0; ch < channels; ++ch) {
    if (!refresh) break;
    std::uint64_t pending = m.controller(ch).next_refresh() <= r.end ? 1 : 0;
    EXPECT_EQ(m.channel_counters(ch).refreshes + pending, r.elapsed() / Cycle(c.part.trefi)) << ch;
    if (pending) {
      EXPECT_LE(r.end - m.controller(ch).next_refresh(), 16u) << ch;
    }
  }
  return {double(t.bytes_read) / secs * 1e-9, c.peak_gbs(), m.channel_counters(0).refreshes,
          r.elapsed(), c.part.trefi};
}

TEST(MemorySystem, SequentialMiniBlocksReachPeakWithRefresh) {
  // 24 z-slabs of a 256^3 16-bit volume: 393216 mini-blocks, one BL8 burst each.
  SeqFigures f = sequential("DDR-266-75E", 24 * 128 * 128);
  EXPECT_NEAR(f.peak, 4.2667, 1e-3);
  EXPECT_GE(f.gbs, 0.97 * f.peak) << f.gbs << " GB/s";
  EXPECT_GT(f.refreshes, 150u);
  RecordProperty("ddr266_gbs", std::to_string(f.gbs));
  std::printf("DDR-266-75E: %.4f GB/s = %.2f%% of %.4f, %llu refreshes in %llu cycles\n", f.gbs,
              100 * f.gbs / f.peak, f.peak, (unsigned long long)f.refreshes,
              (unsigned long long)f.elapsed);
  SeqFigures g = sequential("DDR-333-6T", 24 * 128 * 128);
  EXPECT_NEAR(g.peak, 5.3333, 1e-3);
  EXPECT_GE(g.gbs, 0.97 * g.peak) << g.gbs << " GB/s";
  std::printf("DDR-333-6T: %.4f GB/s = %.2f%% of %.4f, %llu refreshes in %llu cycles\n", g.gbs,
              100 * g.gbs / g.peak, g.peak, (unsigned long long)g.refreshes,
              (unsigned long long)g.elapsed);
  SeqFigures z = sequential("DDR-266-75Z", 24 * 128 * 128);
  EXPECT_GE(z.gbs, 0.97 * z.peak) << z.gbs << " GB/s";
  // docs/memory.md quotes "-75E 4.2072 GB/s = 98.61 %, DDR-333 5.2555 GB/s = 98.54 %". The
  // stream and the DDR model are deterministic (no random input, no host time), so the
  // figures are asserted to the doc's rounding: half a unit of the last quoted digit.
  EXPECT_NEAR(f.gbs, 4.2072, 0.00005);
  EXPECT_NEAR(100 * f.gbs / f.peak, 98.61, 0.005);
  EXPECT_NEAR(g.gbs, 5.2555, 0.00005);
  EXPECT_NEAR(100 * g.gbs / g.peak, 98.54, 0.005);
}

// "Sequential efficiency: what is lost is refresh" (docs/memory.md), derived from the timing
// table and checked against the stream with refresh off. While a channel streams, a column
// command issues every BL/2 clocks. A refresh due at D stops new commands; the last RD was
// within BL/2 clocks before D, so RD -> PREA (BL/2) lets PREA issue at D, then tRP to REF,
// tRFC to ACT, tRCD to the next RD: the column commands stop for exactly tRP + tRFC + tRCD
// clocks more than the streaming rate needs (14 for -75E, 18 for DDR-333), unless an ACT less
// than tRAS before D holds the PREA back, which adds at most tRAS − 1 more. So
//     eff(refresh on) / eff(refresh off) = 1 − L / tREFI,  L ∈ [tRP + tRFC + tRCD, + tRAS − 1],
// and the count of refreshes in a run is elapsed / tREFI to within one per channel, which
// widens the band by one refresh interval over the run (tREFI / elapsed, relative).
TEST(MemorySystem, SequentialEfficiencyLostIsRefresh) {
  for (const char* part : {"DDR-266-75E", "DDR-333-6T"}) {
    const SeqFigures on = sequential(part, 24 * 128 * 128);
    const SeqFigures off = sequential(part, 24 * 128 * 128, 8, false);
    const DdrPart p = config(std::string("memory:\n  part: ") + part + "\n").part;
    const double l_min = p.trp + p.trfc + p.trcd, l_max = l_min + p.tras - 1;
    const double slack = double(p.trefi) / double(on.elapsed);
    const double ratio = on.gbs / off.gbs;
    std::printf(
        "%s: %.4f GB/s with refresh, %.4f without: ratio %.5f, band [%.5f, %.5f] (%.0f..%.0f "
        "clocks per tREFI %d)\n",
        part, on.gbs, off.gbs, ratio, 1 - l_max / p.trefi * (1 + slack),
        1 - l_min / p.trefi * (1 - slack), l_min, l_max, p.trefi);
    EXPECT_GE(ratio, 1 - l_max / p.trefi * (1 + slack)) << part;
    EXPECT_LE(ratio, 1 - l_min / p.trefi * (1 - slack)) << part;
  }
}

TEST(MemorySystem, SequentialMiniBlocksOnTwelveChannelsReachPeak) {
  // 12 channels: 128 mini-blocks per x-run is not a multiple of 12, so runs start in a
  // different channel on every line; the peak is 12/8 of the 8-channel one.
  SeqFigures f = sequential("DDR-266-75E", 24 * 128 * 128, 12);
  EXPECT_NEAR(f.peak, 12.0 / 8.0 * 4.2667, 1e-3);
  EXPECT_GE(f.gbs, 0.97 * f.peak) << f.gbs << " GB/s";
  std::printf("12 x DDR-266-75E: %.4f GB/s = %.2f%% of %.4f, %llu refreshes in %llu cycles\n",
              f.gbs, 100 * f.gbs / f.peak, f.peak, (unsigned long long)f.refreshes,
              (unsigned long long)f.elapsed);
  SeqFigures g = sequential("DDR-333-6T", 24 * 128 * 128, 12);
  EXPECT_GE(g.gbs, 0.97 * g.peak) << g.gbs << " GB/s";
  std::printf("12 x DDR-333-6T: %.4f GB/s = %.2f%% of %.4f\n", g.gbs, 100 * g.gbs / g.peak, g.peak);
  // Quoted in docs/memory.md: "12 × DDR-266-75E (6.3106 GB/s, 98.60 %) and 12 × DDR-333-6T
  // (7.8828 GB/s, 98.54 %)"; deterministic, so to the doc's rounding.
  EXPECT_NEAR(f.gbs, 6.3106, 0.00005);
  EXPECT_NEAR(100 * f.gbs / f.peak, 98.60, 0.005);
  EXPECT_NEAR(g.gbs, 7.8828, 0.00005);
  EXPECT_NEAR(100 * g.gbs / g.peak, 98.54, 0.005);
}

// Efficiency (% of peak) of the x, y and z slabs as docs/memory.md quotes it (to 2 decimals).
void slab_reads(int channels, const std::array<double, 3>& quoted) {
  MemoryConfig c = config("memory:\n  channels: " + std::to_string(channels) + "\n");
  MemorySystem m(c);
  auto lay = make_block_layout("skewed", m.map(), volume_grid(256, 256, 256, 16), 0);
  Cycle t = 0;
  for (int axis = 0; axis < 3; ++axis) {
    std::uint64_t bytes0 = m.totals().bytes_read;
    SlicePattern p(*lay, axis, 60, 8);
    StreamResult r = run_stream(m, p, t);
    double secs = double(r.elapsed()) * 7.5e-9;
    double gbs = double(m.totals().bytes_read - bytes0) / secs * 1e-9;
    EXPECT_GE(gbs, 0.97 * c.peak_gbs()) << channels << " channels, axis " << axis;
    std::printf("%d channels, axis %d slabs: %.4f GB/s = %.2f%% of peak\n", channels, axis, gbs,
                100 * gbs / c.peak_gbs());
    // Deterministic: asserted to the doc's rounding (half a unit of the second decimal).
    EXPECT_NEAR(100 * gbs / c.peak_gbs(), quoted[std::size_t(axis)], 0.005)
        << channels << " channels, axis " << axis;
    t = r.end;
  }
}

TEST(MemorySystem, SlabReadsAlongEveryAxisReachPeak) {
  // 8 slabs of mini-blocks along x, y and z: the bank-XOR map keeps x- and y-slabs (no row
  // hits at all) at the bus limit by overlapping activations in all four banks.
  // "8: x 98.48 %, y 98.45 %, z 98.58 %; 12: x 98.46 %, y 98.40 %, z 98.58 %"
  slab_reads(8, {98.48, 98.45, 98.58});
  slab_reads(12, {98.46, 98.40, 98.58});
}

TEST(MemorySystem, RandomReadRowHitRateMatchesClosedForm) {
  // FCFS, open page: a request hits iff the previous request to its bank chose the same
  // row, except the first request to each bank after a refresh (PREA closed it). Uniform
  // addresses over R rows per bank, R = region / (channels * banks * row bytes):
  // E[hits] = (requests - banks * refreshes) / R. For the 1 KB page (512 columns) and the
  // default 2 KB page (1024 columns).
  for (int columns : {512, 1024})
    for (std::uint64_t region_kb : {512u, 2048u}) {
      MemoryConfig c = config("memory:\n  scheduler: fcfs\n  geometry:\n    columns: " +
                              std::to_string(columns) + "\n");
      MemorySystem m(c);
      const std::uint64_t n = 200000;
      RandomPattern p(region_kb * 1024, 16, n);
      run_stream(m, p);
      const auto& t = m.totals();
      const double rows_per_bank = double(region_kb * 1024) / 8 / 4 / double(c.part.row_bytes());
      const double expect = (double(n) - 4.0 * double(t.refreshes)) / rows_per_bank / double(n);
      const double got = double(t.row_hits) / double(n);
      const double sigma = std::sqrt(expect * (1 - expect) / double(n));
      EXPECT_NEAR(got, expect, 4 * sigma) << region_kb << " KB, " << columns << " columns";
      std::printf(
          "random %llu KB, %d columns (R = %.0f), fcfs/open: row-hit %.5f, closed form %.5f (4 "
          "sigma %.5f)\n",
          (unsigned long long)region_kb, columns, rows_per_bank, got, expect, 4 * sigma);
    }
}

// Bytes per channel of a set of mini-blocks; returns busiest / mean.
struct Balance {
  std::vector<double> bytes;
  explicit Balance(int n) : bytes(std::size_t(n), 0.0) {}
  double ratio() const {
    double mean = std::accumulate(bytes.begin(), bytes.end(), 0.0) / double(bytes.size());
    return *std::max_element(bytes.begin(), bytes.end()) / mean;
  }
};

void slice_balance(int channels) {
  MemoryConfig c = config("memory:\n  channels: " + std::to_string(channels) + "\n");
  auto map = make_address_map(c.address_map, c.geometry());
  auto lay = make_block_layout("skewed", *map, volume_grid(256, 256, 256, 16), 0);
  auto lin = make_block_layout("linear", *map, volume_grid(256, 256, 256, 16), 0);
  for (int axis = 0; axis < 3; ++axis) {
    double worst = 0, worst_lin = 0;
    for (int s = 0; s < 128; ++s) {  // every slab on its own
      Balance b(channels), bl(channels);
      for (int i = 0; i < 128; ++i)
        for (int j = 0; j < 128; ++j) {
          int xyz[3];
          xyz[axis] = s, xyz[(axis + 1) % 3] = i, xyz[(axis + 2) % 3] = j;
          b.bytes[std::size_t(lay->channel_of(xyz[0], xyz[1], xyz[2]))] += 16;
          bl.bytes[std::size_t(lin->channel_of(xyz[0], xyz[1], xyz[2]))] += 16;
        }
      worst = std::max(worst, b.ratio());
      worst_lin = std::max(worst_lin, bl.ratio());
    }
    EXPECT_LE(worst, 1.05) << channels << " channels, axis " << axis;
    std::printf("%d channels, axis %d slabs: busiest/mean skewed %.4f, linear %.4f\n", channels,
                axis, worst, worst_lin);
    if (axis == 0 && channels == 8) {
      EXPECT_GT(worst_lin, 4.0);  // unskewed: an x-slab sits in one channel
    }
  }
}

TEST(MemorySystem, ChannelBalanceOfSliceReadsAlongEveryAxis) {
  slice_balance(8);
  slice_balance(12);  // 128 blocks per line: 8 channels get one block more than the other 4
}

void oblique_balance(int channels) {
  // A section of 64 x 32 rays of an oblique view meets voxel slice z in a parallelogram:
  // x in [x0 + sx*z + a*y, +64), y in [y0 + sy*z, +32) (voxels, y = 0..31 within the
  // section). The hardware reads the 2x2 interpolation neighbourhood of every ray, so the
  // footprint in a slab of mini-blocks (two voxel slices) is the set of blocks those
  // neighbourhoods touch. The ratio is taken per (section, slab) and the worst counts;
  // footprints clipped by the volume edge are left out (they are small and ragged).
  MemoryConfig c = config("memory:\n  channels: " + std::to_string(channels) + "\n");
  auto map = make_address_map(c.address_map, c.geometry());
  auto lay = make_block_layout("skewed", *map, volume_grid(256, 256, 256, 16), 0);
  struct View {
    double sx, sy, a;
  } views[3] = {{0.364, 0.0, 0.0}, {0.577, 0.268, 0.268}, {-0.839, 0.466, -0.577}};
  std::vector<std::uint8_t> mark(128 * 128);
  for (const View& v : views) {
    double worst = 0;
    std::size_t worst_n = 0, footprints = 0;
    for (int x0 = 32; x0 < 224; x0 += 48)
      for (int y0 = 32; y0 < 224; y0 += 40)
        for (int bz = 0; bz < 128; ++bz) {
          Balance b(channels);
          std::fill(mark.begin(), mark.end(), 0);
          bool clipped = false;
          std::size_t n = 0;
          for (int z = 2 * bz; z < 2 * bz + 2 && !clipped; ++z)
            for (int y = 0; y < 32 && !clipped; ++y)
              for (int x = 0; x < 64; ++x) {
                double vx = x0 + v.sx * (z - 128) + v.a * y + x, vy = y0 + v.sy * (z - 128) + y;
                int ix = int(std::floor(vx)), iy = int(std::floor(vy));
                if (ix < 0 || iy < 0 || ix > 254 || iy > 254) {
                  clipped = true;
                  break;
                }
                for (int dy = 0; dy < 2; ++dy)
                  for (int dx = 0; dx < 2; ++dx) {
                    int bx = (ix + dx) / 2, by = (iy + dy) / 2;
                    auto& m = mark[std::size_t(by * 128 + bx)];
                    if (m) continue;
                    m = 1, ++n;
                    b.bytes[std::size_t(lay->channel_of(bx, by, bz))] += 16;
                  }
              }
          if (clipped) continue;
          ++footprints;
          if (b.ratio() > worst) worst = b.ratio(), worst_n = n;
        }
    EXPECT_GT(footprints, 1000u);
    EXPECT_LE(worst, 1.05) << channels << " channels, " << v.sx << " " << v.sy << " " << v.a;
    std::printf(
        "%d channels, oblique (%.3f, %.3f, %.3f): %zu footprints, worst busiest/mean %.4f (%zu "
        "blocks)\n",
        channels, v.sx, v.sy, v.a, footprints, worst, worst_n);
  }
}

TEST(MemorySystem, ChannelBalanceOfObliqueFootprints) {
  oblique_balance(8);
  oblique_balance(12);
}

}  // namespace
}  // namespace vpsim::memory
