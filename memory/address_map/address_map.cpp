#include "memory/address_map/address_map.h"

#include <fmt/format.h>
#include <bit>

#include "memory/address_map/linear_map.h"
#include "memory/address_map/xor_bank_map.h"
#include "sim/error.h"

namespace vpsim::memory {

namespace {
int log2_exact(std::uint64_t v, const char* what) {
  if (v == 0 || !std::has_single_bit(v)) fail("BadParam", "{} = {} is not a power of two", what, v);
  return std::countr_zero(v);
}
}  // namespace

AddressMap::AddressMap(const MapGeometry& g) : g_(g) {
  byte_bits_ = log2_exact(std::uint64_t(g.bytes_per_column), "bus width in bytes");
  burst_bits_ = log2_exact(g.burst_bytes(), "burst bytes");
  if (g.channels < 1) fail("BadParam", "memory.channels = {} is not positive", g.channels);
  channels_ = std::uint64_t(g.channels);
  channel_bits_ = std::has_single_bit(channels_) ? std::countr_zero(channels_) : -1;
  col_bits_ = log2_exact(std::uint64_t(g.columns), "columns");
  bank_bits_ = log2_exact(std::uint64_t(g.banks), "banks");
  row_bits_ = log2_exact(std::uint64_t(g.rows), "rows");
  burst_mask_ = (std::uint64_t{1} << burst_bits_) - 1;
  channel_mask_ = channel_bits_ >= 0 ? (std::uint64_t{1} << channel_bits_) - 1 : 0;
}

std::string AddressMap::describe() const {
  int lo = burst_bits_;
  int col_hi_bits = col_bits_ + byte_bits_ - burst_bits_;
  auto field = [](const char* n, int from, int bits) {
    return bits == 0 ? fmt::format("  {:<12} (none)\n", n)
                     : fmt::format("  {:<12} bits {:>2}..{:<2}\n", n, from, from + bits - 1);
  };
  std::string s = fmt::format("address map {} ({} bytes):\n", name(), g_.total_bytes());
  s += field("byte", 0, byte_bits_);
  s += field("column-low", byte_bits_, burst_bits_ - byte_bits_);
  if (channel_bits_ >= 0) {
    s += field("channel", lo, channel_bits_);
    s += field("column-high", lo + channel_bits_, col_hi_bits);
    s += field("bank", lo + channel_bits_ + col_hi_bits, bank_bits_);
    s += field("row", lo + channel_bits_ + col_hi_bits + bank_bits_, row_bits_);
    return s;
  }
  // Not a power of two: q = address bits from `lo` up; channel = q mod N, and the
  // fields above it are bits of the quotient q / N.
  s += fmt::format("  {:<12} q mod {} (q = address >> {})\n", "channel", channels_, lo);
  auto qfield = [&](const char* n, int from, int bits) {
    return bits == 0 ? fmt::format("  {:<12} (none)\n", n)
                     : fmt::format("  {:<12} bits {:>2}..{:<2} of q / {}\n", n, from,
                                   from + bits - 1, channels_);
  };
  s += qfield("column-high", 0, col_hi_bits);
  s += qfield("bank", col_hi_bits, bank_bits_);
  s += qfield("row", col_hi_bits + bank_bits_, row_bits_);
  return s;
}

const char* default_address_map() {
  return XorBankMap::kName;
}

std::unique_ptr<AddressMap> make_address_map(const std::string& name, const MapGeometry& g) {
  if (name == LinearMap::kName) return std::make_unique<LinearMap>(g);
  if (name == XorBankMap::kName) return std::make_unique<XorBankMap>(g);
  fail("UnknownAddressMap", "unknown address map '{}' (known: {}, {})", name, LinearMap::kName,
       XorBankMap::kName);
}

}  // namespace vpsim::memory
