// BoardStore — the bytes of the board memory, by physical address.
//
// Sparse: the board is cut into 64 KiB pages, allocated (zeroed) on the first write that
// touches them, so a 512 MB or 2 GB board costs only what is written (plus one pointer per
// page of the board for the page table). Every page keeps a bitmap of the bursts
// (burst_bytes granules of the address map) ever written; reading a burst never written is a
// model error, UnwrittenMemory, naming the physical address and its channel, bank, row and
// column. A burst written only in part counts as written; its other bytes read as zero (or
// as they were).
//
// The timed path (DdrController) moves one whole burst-aligned burst at a time with
// write_burst() / read_burst(): a page lookup by shift, a bitmap test by shift and mask and a
// burst-sized copy. write() / read() are the host's untimed access (any length, any
// alignment).
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "memory/address_map/address_map.h"

namespace vpsim::memory {

class BoardStore {
 public:
  static constexpr int kPageBits = 16;
  static constexpr std::uint64_t kPageBytes = std::uint64_t{1} << kPageBits;

  // The board of `map` (map.geometry().total_bytes()); the map must outlive the store.
  explicit BoardStore(const AddressMap& map);

  std::uint64_t size() const { return size_; }
  std::uint64_t burst_bytes() const { return burst_; }

  // Host access, untimed. write() marks every burst it touches as written; read() fails
  // with UnwrittenMemory if any burst it touches was never written. Both fail with
  // BadAddress beyond size().
  void write(std::uint64_t addr, const std::uint8_t* data, std::size_t n);
  void read(std::uint64_t addr, std::uint8_t* out, std::size_t n) const;
  // Was the burst holding byte `addr` ever written?
  bool written(std::uint64_t addr) const;

  // Pages allocated, and the bytes they hold (pages_allocated() x kPageBytes; the written
  // bitmaps add 1/(8 x burst_bytes) of that).
  std::size_t pages_allocated() const { return allocated_; }
  std::uint64_t bytes_allocated() const { return std::uint64_t(allocated_) * kPageBytes; }

  // The timed path: one whole burst at a burst-aligned address below size() (the caller
  // has checked both). write_burst() stores it and returns the stored bytes; read_burst()
  // returns the stored bytes, or nullptr when the burst was never written. The pointer is
  // valid until the next write to the store.
  const std::uint8_t* write_burst(std::uint64_t addr, const std::uint8_t* data) {
    std::uint64_t* p = pages_[addr >> kPageBits].get();
    if (!p) [[unlikely]]
      p = allocate(addr >> kPageBits);
    const std::uint64_t off = addr & (kPageBytes - 1);
    const std::uint64_t b = off >> burst_bits_;
    p[kPageWords + (b >> 6)] |= std::uint64_t{1} << (b & 63);
    std::uint8_t* dst = reinterpret_cast<std::uint8_t*>(p) + off;
    if (burst_ == 16)
      std::memcpy(dst, data, 16);
    else
      std::memcpy(dst, data, burst_);
    return dst;
  }
  const std::uint8_t* read_burst(std::uint64_t addr) const {
    const std::uint64_t* p = pages_[addr >> kPageBits].get();
    if (!p) return nullptr;
    const std::uint64_t off = addr & (kPageBytes - 1);
    const std::uint64_t b = off >> burst_bits_;
    if (!((p[kPageWords + (b >> 6)] >> (b & 63)) & 1)) return nullptr;
    return reinterpret_cast<const std::uint8_t*>(p) + off;
  }

  // "0x<address> (channel c, bank b, row r, column k)": where a byte lives.
  std::string locate(std::uint64_t addr) const;
  // Throws UnwrittenMemory: "<what>: 0x... (channel, bank, row, column) was never written".
  [[noreturn]] void fail_unwritten(std::uint64_t addr, std::string_view what) const;

 private:
  static constexpr std::uint64_t kPageWords = kPageBytes / 8;
  std::uint64_t* allocate(std::uint64_t page);
  void check_range(std::uint64_t addr, std::size_t n, const char* what) const;

  const AddressMap& map_;
  std::uint64_t size_, burst_;
  int burst_bits_;
  std::size_t bitmap_words_;  // per page: one bit per burst
  // Per page of the board: kPageWords words of bytes, then the written bitmap; null until
  // the first write.
  std::vector<std::unique_ptr<std::uint64_t[]>> pages_;
  std::size_t allocated_ = 0;
};

}  // namespace vpsim::memory
