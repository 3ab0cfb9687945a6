// AddressMap — which bits of a physical byte address choose channel, bank, row and column.
//
// Swappable by name ("memory.address_map"). Every map interleaves channels at burst
// granularity. A physical address is split at the burst into
//     q = phys / burst_bytes,   byte-in-burst = phys mod burst_bytes
// and q into channel = q mod N and the channel-local burst q / N, so the channel-local byte
// offset `local` is (q / N) * burst_bytes + byte-in-burst. For a power-of-two N this is bit
// slicing,
//     [ row | bank | column-high | channel | column-low + byte ]
// where column-low + byte is one burst (bus width x BL bytes); for any other N (e.g. 12)
// the channel is the residue and everything above it the quotient. `local` is split into
// column, bank and row; maps differ in that split. compose() is the inverse: it builds the
// physical address of byte `local` of channel `channel`, which is how the mini-block
// layouts place data. docs/memory.md lists the bits.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace vpsim::memory {

struct DramAddr {
  int channel = 0, bank = 0, row = 0, column = 0;  // column in bus-width words
};

struct MapGeometry {
  int channels = 8;
  int banks = 4, rows = 8192, columns = 1024;
  int bytes_per_column = 2;  // bus width in bytes
  int burst_length = 8;
  std::uint64_t burst_bytes() const {
    return std::uint64_t(bytes_per_column) * std::uint64_t(burst_length);
  }
  std::uint64_t row_bytes() const {
    return std::uint64_t(bytes_per_column) * std::uint64_t(columns);
  }
  std::uint64_t channel_bytes() const {
    return row_bytes() * std::uint64_t(banks) * std::uint64_t(rows);
  }
  std::uint64_t total_bytes() const { return channel_bytes() * std::uint64_t(channels); }
};

class AddressMap {
 public:
  explicit AddressMap(const MapGeometry& g);
  virtual ~AddressMap() = default;
  virtual const char* name() const = 0;

  DramAddr decode(std::uint64_t phys) const {
    DramAddr a = split_local(local_of(phys));
    a.channel = channel_of(phys);
    return a;
  }
  int channel_of(std::uint64_t phys) const {
    const std::uint64_t q = phys >> burst_bits_;
    return static_cast<int>(channel_bits_ >= 0 ? q & channel_mask_ : q % channels_);
  }
  std::uint64_t compose(int channel, std::uint64_t local) const {
    const std::uint64_t q = local >> burst_bits_;
    const std::uint64_t hi = channel_bits_ >= 0 ? q << channel_bits_ : q * channels_;
    return ((hi + std::uint64_t(channel)) << burst_bits_) | (local & burst_mask_);
  }
  std::uint64_t local_of(std::uint64_t phys) const {
    const std::uint64_t q = phys >> burst_bits_;
    const std::uint64_t lq = channel_bits_ >= 0 ? q >> channel_bits_ : q / channels_;
    return (lq << burst_bits_) | (phys & burst_mask_);
  }
  const MapGeometry& geometry() const { return g_; }
  // One line per field: which physical address bits hold it.
  virtual std::string describe() const;

 protected:
  // Column, bank and row of channel-local byte `local`.
  virtual DramAddr split_local(std::uint64_t local) const = 0;
  MapGeometry g_;
  int burst_bits_, col_bits_, bank_bits_, row_bits_, byte_bits_;
  int channel_bits_;  // log2(N) when N is a power of two, else -1 (channel by residue)
  std::uint64_t burst_mask_, channel_mask_, channels_;
};

// Names: "ro-ba-co-ch" (linear) and "ro-ba^ro-co-ch" (bank XOR row, the default).
std::unique_ptr<AddressMap> make_address_map(const std::string& name, const MapGeometry& g);
const char* default_address_map();

}  // namespace vpsim::memory
