// UInt<N>, the VLI field conversions (unsigned integer and unsigned fraction, every pair of
// widths 4..16, every code) and the Rom/Lut tables.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>

#include "rtl_models/rom.h"
#include "rtl_models/uint.h"

namespace vpsim::rtl {
namespace {

// Calls fn.template operator()<N, M>() for every N, M in [Lo, Lo + Count).
template <int Lo, typename Fn, int... Ns, int... Ms>
void for_width_pairs(Fn&& fn, std::integer_sequence<int, Ns...>,
                     std::integer_sequence<int, Ms...> ms) {
  ([&]<int N>() { ((fn.template operator()<Lo + N, Lo + Ms>()), ...); }.template operator()<Ns>(),
   ...);
  (void)ms;
}

constexpr int kLo = 4;
using Widths = std::make_integer_sequence<int, 13>;  // 4..16

TEST(RtlUInt, StorageAndBits) {
  static_assert(sizeof(UInt<4>) == 1 && sizeof(UInt<12>) == 2 && sizeof(UInt<24>) == 4);
  static_assert(sizeof(UInt<33>) == 8);
  EXPECT_EQ(UInt<4>::from_raw(0x1F).raw(), 0xF);  // left bits dropped
  EXPECT_EQ(UInt<12>::max().raw(), 4095);
  EXPECT_TRUE(UInt<8>::from_raw(0x80).bit(7));
  EXPECT_EQ((UInt<16>::from_raw(0xABCD).slice<8, 4>().raw()), 0xBC);
  EXPECT_LT(UInt<8>::from_raw(3), UInt<8>::from_raw(4));
  EXPECT_EQ((UInt<64>::from_raw(~std::uint64_t{0}).raw()), ~std::uint64_t{0});
}

TEST(RtlUInt, UnsignedIntegerWidenNarrowExhaustive) {
  std::uint64_t checks = 0, failures = 0;
  for_width_pairs<kLo>(
      [&]<int N, int M>() {
        for (std::uint64_t x = 0; x < (std::uint64_t{1} << N); ++x) {
          const UInt<M> r = uint_resize<M>(UInt<N>::from_raw(x));
          const std::uint64_t want = x % (std::uint64_t{1} << M);  // zeros left / drop left
          ++checks;
          if (r.raw() != want) ++failures;
          if constexpr (M >= N) {
            if (uint_widen<M>(UInt<N>::from_raw(x)).raw() != x) ++failures;
          } else {
            if (uint_narrow<M>(UInt<N>::from_raw(x)).raw() != want) ++failures;
          }
        }
      },
      Widths{}, Widths{});
  EXPECT_EQ(failures, 0u);
  EXPECT_GT(checks, 1000000u);
}

TEST(RtlUInt, UnsignedFractionWidenNarrowExhaustive) {
  std::uint64_t checks = 0;
  std::string first;
  std::uint64_t failures = 0;
  auto fail = [&](const std::string& what) {
    if (++failures <= 5) first += what + "\n";
  };
  for_width_pairs<kLo>(
      [&]<int N, int M>() {
        const std::uint64_t dn = (std::uint64_t{1} << N) - 1;  // value = code / dn
        const std::uint64_t dm = (std::uint64_t{1} << M) - 1;
        std::uint64_t prev = 0;
        for (std::uint64_t x = 0; x <= dn; ++x) {
          ++checks;
          const std::uint64_t r = ufrac_resize<M>(UInt<N>::from_raw(x)).raw();
          const std::string ctx = std::to_string(N) + "->" + std::to_string(M) +
                                  " x=" + std::to_string(x) + " got " + std::to_string(r);
          // Distance to the exact value x*dm/dn, times dn (exact integers).
          const std::int64_t err =
              static_cast<std::int64_t>(r * dn) - static_cast<std::int64_t>(x * dm);
          if constexpr (M >= N) {
            // Replication = the first M bits of the binary expansion of x/dn:
            // floor(x 2^M / dn), except all-ones (expansion 0.111...) which gives dm.
            const std::uint64_t want = x == dn ? dm : (x << M) / dn;
            if (r != want) fail("widen " + ctx + " want " + std::to_string(want));
            // Within one M-bit LSB of the exact value, exact when N divides M.
            if (err <= -static_cast<std::int64_t>(dn) || err >= static_cast<std::int64_t>(dn))
              fail("widen bound " + ctx);
            if (M % N == 0 && err != 0) fail("widen not exact " + ctx);
            // Narrowing back recovers the code.
            if (ufrac_narrow<N>(UInt<M>::from_raw(r)).raw() != x) fail("round trip " + ctx);
          } else {
            // The nearest M-bit code: |err| <= dn/2, and no code is nearer.
            const std::int64_t h = static_cast<std::int64_t>(dn);
            if (2 * err > h || 2 * err < -h) fail("narrow not nearest " + ctx);
          }
          if (r < prev) fail("not monotonic " + ctx);
          prev = r;
        }
        // Ends map to ends.
        if (ufrac_resize<M>(UInt<N>::from_raw(0)).raw() != 0) fail("zero end");
        if (ufrac_resize<M>(UInt<N>::max()).raw() != dm) fail("one end");
      },
      Widths{}, Widths{});
  EXPECT_EQ(failures, 0u) << first;
  EXPECT_GT(checks, 1000000u);
}

TEST(RtlUInt, UnsignedFractionExamples) {
  EXPECT_EQ((ufrac_widen<10>(UInt<4>::from_raw(0b1011)).raw()), 0b1011101110u);
  EXPECT_EQ((ufrac_widen<16>(UInt<8>::from_raw(0xA5)).raw()), 0xA5A5u);
  EXPECT_EQ((ufrac_widen<12>(UInt<8>::from_raw(0x80)).raw()), 0x808u);
  EXPECT_EQ((ufrac_narrow<8>(UInt<16>::from_raw(0x8080)).raw()), 0x80u);
  EXPECT_EQ((ufrac_narrow<8>(UInt<16>::from_raw(0x807F)).raw()), 0x80u);  // 128.0 - 1/257
  // 0x80FF is 128.494 in 8-bit units: the nearest code is 0x80, although dropping the low
  // byte with a half-LSB carry would give 0x81; 0x8101 is 128.502 -> 0x81.
  EXPECT_EQ((ufrac_narrow<8>(UInt<16>::from_raw(0x80FF)).raw()), 0x80u);
  EXPECT_EQ((ufrac_narrow<8>(UInt<16>::from_raw(0x8101)).raw()), 0x81u);
  EXPECT_EQ((ufrac_narrow<4>(UInt<12>::from_raw(0x7FF)).raw()), 0x7u);  // 7.498
  EXPECT_EQ((ufrac_narrow<4>(UInt<12>::from_raw(0x800)).raw()), 0x8u);  // 7.502
  EXPECT_EQ((ufrac_narrow<32>(UInt<40>::from_raw(0xFFFFFFFFFFull)).raw()), 0xFFFFFFFFu);
}

TEST(RtlRom, CountsReadsNotPeeks) {
  auto rom = Rom<std::uint16_t, 12>::generate([](std::size_t i) { return i * 3; });
  static_assert(Rom<std::uint16_t, 12>::index_bits == 4);
  static_assert(Rom<int, 4096>::index_bits == 12 && Rom<int, 1>::index_bits == 0);
  EXPECT_EQ(rom.read(5), 15);
  EXPECT_EQ(rom.read(UInt<3>::from_raw(7)), 21);   // 8 <= 12: unchecked path
  EXPECT_EQ(rom.read(UInt<4>::from_raw(11)), 33);  // 16 > 12: checked path
  EXPECT_EQ(rom.peek(2), 6);
  EXPECT_EQ(rom.reads(), 3u);
  EXPECT_THROW(rom.read(12), Error);
  EXPECT_THROW(rom.read(UInt<4>::from_raw(12)), Error);
  EXPECT_THROW((void)rom.peek(100), Error);
  EXPECT_EQ(rom.reads(), 3u);
  rom.reset_counters();
  EXPECT_EQ(rom.reads(), 0u);
}

TEST(RtlRom, LutCountsHostWrites) {
  struct Rgba {
    std::uint8_t r, g, b;
    std::uint16_t a;
  };
  Lut<Rgba, 256> lut;
  lut.write(255, Rgba{1, 2, 3, 4095});
  EXPECT_EQ(lut.read(255).a, 4095);
  EXPECT_EQ(lut.read(0).a, 0);  // value-initialised
  EXPECT_THROW(lut.write(256, Rgba{}), Error);
  std::array<Rgba, 256> all{};
  all[7].g = 9;
  lut.load(all);
  EXPECT_EQ(lut.read(7).g, 9);
  EXPECT_EQ(lut.writes(), 257u);
  EXPECT_EQ(lut.reads(), 3u);
  lut.reset_counters();
  EXPECT_EQ(lut.writes() + lut.reads(), 0u);
}

}  // namespace
}  // namespace vpsim::rtl
