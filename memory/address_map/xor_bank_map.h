// XorBankMap "ro-ba^ro-co-ch": like LinearMap, but the bank is the bank field XOR the low
// row bits (permutation-based page interleaving). Rows that are a multiple of `banks`
// apart in the linear map — the stride of a slice read across a volume — land in
// different banks, so their row conflicts become misses that overlap.
#pragma once

#include "memory/address_map/address_map.h"

namespace vpsim::memory {

class XorBankMap : public AddressMap {
 public:
  static constexpr const char* kName = "ro-ba^ro-co-ch";
  using AddressMap::AddressMap;
  const char* name() const override { return kName; }
  std::string describe() const override {
    return AddressMap::describe() + "  bank used = bank field XOR row bits 0.." +
           std::to_string(bank_bits_ - 1) + "\n";
  }

 protected:
  DramAddr split_local(std::uint64_t local) const override {
    DramAddr a;
    std::uint64_t w = local >> byte_bits_;
    a.column = static_cast<int>(w & (std::uint64_t(g_.columns) - 1));
    w >>= col_bits_;
    std::uint64_t bank_mask = std::uint64_t(g_.banks) - 1;
    std::uint64_t row = (w >> bank_bits_) & (std::uint64_t(g_.rows) - 1);
    a.bank = static_cast<int>((w ^ row) & bank_mask);
    a.row = static_cast<int>(row);
    return a;
  }
};

}  // namespace vpsim::memory
