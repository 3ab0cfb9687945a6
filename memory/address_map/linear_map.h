// LinearMap "ro-ba-co-ch": the channel-local offset is split, from the bottom, into
// column, bank and row. Consecutive rows of one channel go to consecutive banks.
#pragma once

#include "memory/address_map/address_map.h"

namespace vpsim::memory {

class LinearMap : public AddressMap {
 public:
  static constexpr const char* kName = "ro-ba-co-ch";
  using AddressMap::AddressMap;
  const char* name() const override { return kName; }

 protected:
  DramAddr split_local(std::uint64_t local) const override {
    DramAddr a;
    std::uint64_t w = local >> byte_bits_;
    a.column = static_cast<int>(w & (std::uint64_t(g_.columns) - 1));
    w >>= col_bits_;
    a.bank = static_cast<int>(w & (std::uint64_t(g_.banks) - 1));
    a.row = static_cast<int>((w >> bank_bits_) & (std::uint64_t(g_.rows) - 1));
    return a;
  }
};

}  // namespace vpsim::memory
