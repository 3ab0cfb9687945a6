// The timed pipeline wrappers (pipelines::TimedPipelines) and the SRAM model
// (rtl::Sram): latency equals the registers, stalls hold a token before the compositor and
// squeeze bubbles before they reach the input, arbitration is oldest-first per bank, an
// issue into a held input is refused, and random traffic moves exactly as in a plain
// register-by-register model.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <numeric>
#include <optional>
#include <random>
#include <vector>

#include "pipelines/timed/timed_pipelines.h"
#include "rtl_models/sram.h"
#include "sim/error.h"

namespace vpsim {
namespace {

using pipelines::PipelineCounters;
using pipelines::StageSpec;
using pipelines::TimedPipelines;
using pipelines::Token;

constexpr auto kNoGrant = [](Token&) {};

Token token(std::uint64_t seq, std::uint32_t bank) {
  Token t;
  t.seq = seq;
  t.ray = static_cast<std::uint32_t>(seq);
  t.bank = bank;
  return t;
}

// A token issued at cycle c leaves at the advance of cycle c + depth.
TEST(TimedPipelines, LatencyIsTheSumOfTheStageRegisters) {
  TimedPipelines tp(1, {{"interpolation", 3}, {"classification", 2}, {"compositing", 3}}, 2, 1);
  EXPECT_EQ(tp.depth(), 8);
  std::vector<Token> out;
  tp.advance(kNoGrant, [&](const Token& t) { out.push_back(t); });
  tp.issue(0, token(7, 0));  // cycle 0
  for (int c = 1; c < 8; ++c) {
    tp.advance(kNoGrant, [&](const Token& t) { out.push_back(t); });
    EXPECT_TRUE(out.empty()) << "cycle " << c;
    EXPECT_EQ(tp.stage_occupancy(0, c < 3 ? 0 : c < 5 ? 1 : 2), 1) << "cycle " << c;
  }
  tp.advance(kNoGrant, [&](const Token& t) { out.push_back(t); });  // cycle 8
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].seq, 7u);
  EXPECT_TRUE(tp.empty());
  EXPECT_EQ(tp.counters(0).entered, 1u);
  EXPECT_EQ(tp.counters(0).retired, 1u);
}

// grant() is called once per token, in the cycle it moves into the compositor: the issue
// cycle plus the registers before the compositor when nothing stalls, one cycle later for
// the younger of two tokens that want one bank's read port together.
TEST(TimedPipelines, GrantComesWhenTheTokenEntersTheCompositor) {
  TimedPipelines tp(2, {{"interpolation", 3}, {"classification", 2}, {"compositing", 3}}, 2, 1);
  std::vector<std::pair<std::uint64_t, int>> grants;  // token, cycle
  int cycle = 0;
  auto grant = [&](Token& t) { grants.push_back({t.seq, cycle}); };
  auto none = [](const Token&) {};
  tp.advance(grant, none);
  tp.issue(0, token(1, 0));  // cycle 0, both on bank 0
  tp.issue(1, token(2, 0));
  for (cycle = 1; cycle < 12; ++cycle) tp.advance(grant, none);
  ASSERT_EQ(grants.size(), 2u);
  EXPECT_EQ(grants[0], (std::pair<std::uint64_t, int>{1, 5}));  // 5 registers before it
  EXPECT_EQ(grants[1], (std::pair<std::uint64_t, int>{2, 6}));  // lost the port once
}

// Two pipelines, one bank: both tokens issued in the same cycle reach the compositor
// together; the older wins, the younger waits one cycle in the last register before the
// compositor. A full pipeline behind it holds its input; one with a bubble squeezes it.
TEST(TimedPipelines, ConflictHoldsTheYoungerTokenAndBackPressuresAFullPipeline) {
  TimedPipelines tp(2, {{"interpolation", 2}, {"compositing", 2}}, 1, 1);
  std::vector<Token> out;
  std::uint64_t seq = 0;
  // Cycle 0..: pipeline 0 gets a token every cycle, pipeline 1 too; tokens of a cycle share
  // the bank, pipeline 0's is older.
  int held_cycles = 0;
  std::vector<std::uint64_t> retired;
  for (int c = 0; c < 12; ++c) {
    tp.advance(kNoGrant, [&](const Token& t) { out.push_back(t); });
    for (const Token& t : out) retired.push_back(t.seq);
    out.clear();
    for (int p = 0; p < 2; ++p) {
      if (tp.can_accept(p)) {
        tp.issue(p, token(seq++, 0));
      } else {
        ++held_cycles;
        EXPECT_THROW(tp.issue(p, token(999, 0)), Error);
      }
    }
  }
  // One bank admits one token per cycle into the compositors: over 12 cycles, with the
  // first arriving at cycle 2 and leaving 2 cycles later, at most 12 - 3 have retired.
  EXPECT_LE(retired.size(), 9u);
  EXPECT_GT(held_cycles, 0);
  EXPECT_GT(tp.counters(1).port_conflicts, 0u);
  // Every token waits behind older ones only: here each cycle's pair arrives together, so
  // the tokens retire in issue order.
  for (std::size_t i = 1; i < retired.size(); ++i) EXPECT_LT(retired[i - 1], retired[i]);
}

TEST(TimedPipelines, BubblesAreSqueezedBeforeTheInputHolds) {
  // Two pipelines on one bank; pipeline 0's tokens are always older (lower numbers), so
  // pipeline 1 loses every conflict. Pipeline 1 gets a token, then a bubble, then tokens
  // every cycle: while held it first takes up the bubble (its input still accepts), then
  // its input holds.
  TimedPipelines tp(2, {{"interpolation", 4}, {"compositing", 1}}, 1, 1);
  std::vector<Token> out;
  std::uint64_t old_seq = 0, young_seq = 1000000;
  tp.advance(kNoGrant, [&](const Token& t) { out.push_back(t); });
  tp.issue(0, token(old_seq++, 0));
  tp.issue(1, token(young_seq++, 0));
  tp.advance(kNoGrant, [&](const Token& t) { out.push_back(t); });
  tp.issue(0, token(old_seq++, 0));  // pipeline 1: a bubble
  int accepted_while_conflicting = 0;
  for (int c = 2; c < 12; ++c) {
    tp.advance(kNoGrant, [&](const Token& t) { out.push_back(t); });
    out.clear();
    ASSERT_TRUE(tp.can_accept(0)) << "cycle " << c;  // always wins its bank
    tp.issue(0, token(old_seq++, 0));
    if (tp.can_accept(1)) {
      if (tp.counters(1).port_conflicts > 0) ++accepted_while_conflicting;
      tp.issue(1, token(young_seq++, 0));
    }
  }
  EXPECT_GT(tp.counters(1).port_conflicts, 0u);
  EXPECT_GT(accepted_while_conflicting, 0);  // the bubble was taken up first
  EXPECT_GT(tp.counters(1).input_held, 0u);  // then the input held
  EXPECT_EQ(tp.counters(0).input_held, 0u);
  EXPECT_EQ(tp.counters(0).port_conflicts, 0u);
}

TEST(TimedPipelines, RefusesImpossibleShapes) {
  EXPECT_THROW(TimedPipelines(0, {{"a", 1}, {"c", 1}}, 1, 1), Error);
  EXPECT_THROW(TimedPipelines(65, {{"a", 1}, {"c", 1}}, 1, 1), Error);  // a valid bit each
  EXPECT_THROW(TimedPipelines(1, {{"a", 1}, {"c", 1}}, 1, 0), Error);
  EXPECT_THROW(TimedPipelines(1, {{"a", 0}, {"c", 1}}, 1, 1), Error);
  EXPECT_THROW(TimedPipelines(1, {{"c", 1}}, 0, 1), Error);  // nothing before the compositor
}

// A plain model of the pipelines, written from the description in timed_pipelines.h: each
// pipeline a row of registers that shift one by one. Callbacks are logged in call order.
class ReferencePipelines {
 public:
  struct Call {
    bool grant = false;  // else retire
    std::uint64_t seq = 0;
    std::uint32_t bank = 0, data = 0;
    bool operator==(const Call&) const = default;
  };
  ReferencePipelines(int n, const std::vector<StageSpec>& stages, int compositor)
      : regs_(static_cast<std::size_t>(n)), accept_(static_cast<std::size_t>(n), true),
        c_(static_cast<std::size_t>(n)) {
    for (int s = 0; s < static_cast<int>(stages.size()); ++s) {
      if (s == compositor) wait_ = depth_ - 1;
      depth_ += stages[static_cast<std::size_t>(s)].latency;
    }
    for (auto& r : regs_) r.resize(static_cast<std::size_t>(depth_));
  }
  void advance(std::vector<Call>& log) {
    const std::size_t d = static_cast<std::size_t>(depth_), w = static_cast<std::size_t>(wait_);
    // The oldest request per bank wins.
    std::vector<bool> lost(regs_.size(), false);
    for (std::size_t p = 0; p < regs_.size(); ++p)
      for (std::size_t q = 0; q < regs_.size(); ++q)
        if (regs_[p][w] && regs_[q][w] && regs_[q][w]->bank == regs_[p][w]->bank &&
            regs_[q][w]->seq < regs_[p][w]->seq)
          lost[p] = true;
    for (std::size_t p = 0; p < regs_.size(); ++p) {
      std::vector<std::optional<Token>>& r = regs_[p];
      if (r[d - 1]) {
        log.push_back({false, r[d - 1]->seq, r[d - 1]->bank, r[d - 1]->data});
        r[d - 1].reset();
        ++c_[p].retired;
      }
      if (!lost[p]) {  // every register moves on
        for (std::size_t i = d - 1; i > 0; --i) r[i] = r[i - 1];
        r[0].reset();
        accept_[p] = true;
        if (r[w + 1]) log.push_back({true, r[w + 1]->seq, r[w + 1]->bank, r[w + 1]->data});
        continue;
      }
      ++c_[p].port_conflicts;
      for (std::size_t i = d - 1; i > w + 1; --i) r[i] = r[i - 1];  // the compositor drains
      r[w + 1].reset();
      std::size_t bubble = w;  // the nearest empty register before the held one, if any
      while (bubble > 0 && r[bubble - 1]) --bubble;
      if (bubble == 0) {
        accept_[p] = false;
        ++c_[p].input_held;
        continue;
      }
      for (std::size_t i = bubble - 1; i > 0; --i) r[i] = r[i - 1];
      r[0].reset();
      accept_[p] = true;
    }
  }
  bool can_accept(int p) const { return accept_[static_cast<std::size_t>(p)]; }
  void issue(int p, const Token& t) {
    regs_[static_cast<std::size_t>(p)][0] = t;
    ++c_[static_cast<std::size_t>(p)].entered;
  }
  bool valid(int p, int r) const {
    return regs_[static_cast<std::size_t>(p)][static_cast<std::size_t>(r)].has_value();
  }
  const PipelineCounters& counters(int p) const { return c_[static_cast<std::size_t>(p)]; }

 private:
  int depth_ = 0, wait_ = 0;
  std::vector<std::vector<std::optional<Token>>> regs_;
  std::vector<bool> accept_;
  std::vector<PipelineCounters> c_;
};

// Random shapes (pipelines up to 64, a compositor anywhere after the first stage, up to 130
// banks) and random traffic (issue rates, issue orders across the pipelines, bank patterns
// from one shared bank to banks that agree modulo 64): every cycle the callbacks come in the
// reference model's order with its tokens, and every register, input, occupancy and counter
// is the reference model's. Every other shape moves with advance_rows, whose calls are the
// reference's with every retirement first (each kind in the reference's order).
TEST(TimedPipelines, RandomTrafficMovesAsThePlainModel) {
  std::mt19937_64 rng(2026);
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  std::uint64_t conflicts = 0, held = 0;  // of all shapes: the traffic does hold tokens
  for (int shape = 0; shape < 300; ++shape) {
    const int n = shape % 50 == 49 ? 64 : shape % 50 == 48 ? 63 : uniform(1, 6);
    std::vector<StageSpec> stages(static_cast<std::size_t>(uniform(2, 5)));
    for (StageSpec& s : stages) s.latency = uniform(1, 4);
    const int compositor = uniform(1, static_cast<int>(stages.size()) - 1);
    const int banks = std::vector<int>{1, 2, 3, 4, 8, 130}[static_cast<std::size_t>(uniform(0, 5))];
    const int rate = uniform(30, 100);  // percent of the free inputs that get a token
    const int pattern = uniform(0, 2);  // banks: random, consecutive, or k and k + 64
    TimedPipelines tp(n, stages, compositor, banks);
    ReferencePipelines ref(n, stages, compositor);
    std::vector<ReferencePipelines::Call> got, want;
    auto grant = [&](const Token& t) { got.push_back({true, t.seq, t.bank, t.data}); };
    auto retire = [&](const Token& t) { got.push_back({false, t.seq, t.bank, t.data}); };
    auto each = [](auto& call) {
      return [&call](const Token* row, std::uint64_t m) {
        for (; m; m &= m - 1) call(row[std::countr_zero(m)]);
      };
    };
    const bool rows = shape % 2 == 1;
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::uint64_t seq = 0, in_flight = 0;
    for (int cycle = 0; cycle < 200; ++cycle) {
      got.clear();
      want.clear();
      if (rows)
        tp.advance_rows(each(grant), each(retire));
      else
        tp.advance(grant, retire);
      ref.advance(want);
      if (rows)
        std::stable_partition(want.begin(), want.end(), [](const auto& c) { return !c.grant; });
      ASSERT_EQ(got, want) << "shape " << shape << ", cycle " << cycle;
      for (const auto& c : want) in_flight -= c.grant ? 0 : 1;
      std::shuffle(order.begin(), order.end(), rng);
      for (const int p : order) {
        ASSERT_EQ(tp.can_accept(p), ref.can_accept(p)) << "shape " << shape << ", cycle " << cycle;
        if (!tp.can_accept(p) || uniform(1, 100) > rate) continue;
        Token t;
        t.seq = seq;
        t.data = static_cast<std::uint32_t>(seq * 7 + 1);
        t.bank = static_cast<std::uint32_t>(
            pattern == 0   ? uniform(0, banks - 1)
            : pattern == 1 ? int(seq % std::uint64_t(banks))
                           : std::min(banks - 1, uniform(0, 1) * 64 + uniform(0, 1)));
        ++seq;
        tp.issue(p, t);
        ref.issue(p, t);
        ++in_flight;
      }
      ASSERT_EQ(tp.in_flight(), in_flight);
      ASSERT_EQ(tp.empty(), in_flight == 0);
      for (int p = 0; p < n; ++p) {
        for (int r = 0; r < tp.depth(); ++r)
          ASSERT_EQ(tp.valid(p, r), ref.valid(p, r))
              << "shape " << shape << ", cycle " << cycle << ", pipe " << p << ", register " << r;
        int first = 0;
        for (int s = 0; s < static_cast<int>(stages.size()); ++s) {
          int occupied = 0;
          for (int r = first; r < first + stages[static_cast<std::size_t>(s)].latency; ++r)
            occupied += ref.valid(p, r) ? 1 : 0;
          first += stages[static_cast<std::size_t>(s)].latency;
          ASSERT_EQ(tp.stage_occupancy(p, s), occupied);
        }
        const PipelineCounters &a = tp.counters(p), &b = ref.counters(p);
        ASSERT_EQ(a.entered, b.entered);
        ASSERT_EQ(a.retired, b.retired);
        ASSERT_EQ(a.input_held, b.input_held);
        ASSERT_EQ(a.port_conflicts, b.port_conflicts);
        if (cycle == 199) {
          conflicts += a.port_conflicts;
          held += a.input_held;
        }
      }
    }
  }
  EXPECT_GT(conflicts, 10000u);
  EXPECT_GT(held, 1000u);
}

TEST(Sram, RequireNamesTheSramAndTheShortfall) {
  const rtl::Sram s("z-slice buffer", 100, 8, 4, 2);
  EXPECT_NO_THROW(s.require(100, "a slice"));
  try {
    s.require(130, "two slices");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "BufferTooSmall");
    const std::string m = e.what();
    EXPECT_NE(m.find("two slices needs 130 words (1040 bytes) of SRAM 'z-slice buffer'"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("short by 30 words (240 bytes)"), std::string::npos) << m;
  }
  EXPECT_EQ(s.read_cycles(9), 3u);   // 4 read ports
  EXPECT_EQ(s.write_cycles(9), 5u);  // 2 write ports
  EXPECT_THROW(rtl::Sram("x", 0, 8, 1, 1), Error);
  EXPECT_THROW(rtl::Sram("x", 8, 8, 0, 1), Error);
}

}  // namespace
}  // namespace vpsim
