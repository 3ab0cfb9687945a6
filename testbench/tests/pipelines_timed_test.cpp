// The timed pipeline wrappers (pipelines::TimedPipelines) and the SRAM model
// (rtl::Sram): latency equals the registers, stalls hold a token before the compositor and
// squeeze bubbles before they reach the input, arbitration is oldest-first per bank, and
// an issue into a held input is refused.
#include <gtest/gtest.h>

#include <vector>

#include "pipelines/timed/timed_pipelines.h"
#include "rtl_models/sram.h"
#include "sim/error.h"

namespace vpsim {
namespace {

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
  EXPECT_THROW(TimedPipelines(1, {{"a", 1}, {"c", 1}}, 1, 0), Error);
  EXPECT_THROW(TimedPipelines(1, {{"a", 0}, {"c", 1}}, 1, 1), Error);
  EXPECT_THROW(TimedPipelines(1, {{"c", 1}}, 0, 1), Error);  // nothing before the compositor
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
