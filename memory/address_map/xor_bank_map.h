// XorBankMap "ro-ba^ro-co-ch": like LinearMap, but the bank is the bank field XOR the row
// folded onto bank-width chunks (row[1:0] ^ row[3:2] ^ ... for 4 banks; permutation-based
// page interleaving). Rows any power-of-two stride apart — the stride of a slice read
// across a volume — then land in different banks, so their row conflicts become misses
// whose ACTIVATEs overlap instead of serialising on one bank's tRC.
#pragma once

#include <vector>

#include "memory/address_map/address_map.h"

namespace vpsim::memory {

class XorBankMap : public AddressMap {
 public:
  static constexpr const char* kName = "ro-ba^ro-co-ch";
  explicit XorBankMap(const MapGeometry& g) : AddressMap(g), fold_(std::size_t(g.rows)) {
    const std::uint64_t bank_mask = std::uint64_t(g.banks) - 1;
    for (std::size_t row = 0; row < fold_.size(); ++row) {
      std::uint64_t f = 0;
      for (std::uint64_t r = row; r; r >>= bank_bits_) f ^= r & bank_mask;
      fold_[row] = static_cast<std::uint8_t>(f);
    }
  }
  const char* name() const override { return kName; }
  std::string describe() const override {
    return AddressMap::describe() + "  bank used = bank field XOR the row folded into " +
           std::to_string(bank_bits_) + "-bit chunks\n";
  }

 protected:
  DramAddr split_local(std::uint64_t local) const override {
    DramAddr a;
    std::uint64_t w = local >> byte_bits_;
    a.column = static_cast<int>(w & (std::uint64_t(g_.columns) - 1));
    w >>= col_bits_;
    std::uint64_t bank_mask = std::uint64_t(g_.banks) - 1;
    std::uint64_t row = (w >> bank_bits_) & (std::uint64_t(g_.rows) - 1);
    a.bank = static_cast<int>((w ^ fold_[row]) & bank_mask);
    a.row = static_cast<int>(row);
    return a;
  }

 private:
  std::vector<std::uint8_t> fold_;  // per row: the row folded onto bank-width chunks
};

}  // namespace vpsim::memory
