#include "memory/store/board_store.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>

#include "sim/error.h"

namespace vpsim::memory {

namespace {
// The page table is one pointer per page of the board: 32 MiB of table at this limit.
constexpr std::uint64_t kMaxBoardBytes = std::uint64_t{1} << 38;
}  // namespace

BoardStore::BoardStore(const AddressMap& map)
    : map_(map),
      size_(map.geometry().total_bytes()),
      burst_(map.geometry().burst_bytes()),
      burst_bits_(std::countr_zero(burst_)) {
  if (!std::has_single_bit(burst_) || burst_ > kPageBytes)
    fail("BadParam", "burst of {} bytes: the board store needs a power of two up to {}", burst_,
         kPageBytes);
  if (size_ > kMaxBoardBytes)
    fail("BadParam", "a board of {} bytes is too large for the board store (at most {} bytes)",
         size_, kMaxBoardBytes);
  bitmap_words_ = std::max<std::size_t>(1, (kPageBytes / burst_ + 63) / 64);
  pages_.resize((size_ + kPageBytes - 1) >> kPageBits);
}

std::uint64_t* BoardStore::allocate(std::uint64_t page) {
  auto& p = pages_[page];
  p.reset(new std::uint64_t[kPageWords + bitmap_words_]());  // zeroed: bytes and bitmap
  ++allocated_;
  return p.get();
}

void BoardStore::check_range(std::uint64_t addr, std::size_t n, const char* what) const {
  if (addr > size_ || n > size_ - addr)
    fail("BadAddress", "{} of {} bytes at 0x{:x} reaches beyond the {} bytes of the board", what, n,
         addr, size_);
}

void BoardStore::write(std::uint64_t addr, const std::uint8_t* data, std::size_t n) {
  check_range(addr, n, "write");
  while (n > 0) {
    const std::uint64_t off = addr & (kPageBytes - 1);
    const std::size_t len = static_cast<std::size_t>(std::min<std::uint64_t>(n, kPageBytes - off));
    std::uint64_t* p = pages_[addr >> kPageBits].get();
    if (!p) p = allocate(addr >> kPageBits);
    std::memcpy(reinterpret_cast<std::uint8_t*>(p) + off, data, len);
    for (std::uint64_t b = off >> burst_bits_, e = (off + len - 1) >> burst_bits_; b <= e; ++b)
      p[kPageWords + (b >> 6)] |= std::uint64_t{1} << (b & 63);
    addr += len, data += len, n -= len;
  }
}

void BoardStore::read(std::uint64_t addr, std::uint8_t* out, std::size_t n) const {
  check_range(addr, n, "read");
  const std::uint64_t start = addr;
  const std::size_t total = n;
  while (n > 0) {
    const std::uint64_t off = addr & (kPageBytes - 1);
    const std::size_t len = static_cast<std::size_t>(std::min<std::uint64_t>(n, kPageBytes - off));
    const std::uint64_t* p = pages_[addr >> kPageBits].get();
    for (std::uint64_t b = off >> burst_bits_, e = (off + len - 1) >> burst_bits_; b <= e; ++b)
      if (!p || !((p[kPageWords + (b >> 6)] >> (b & 63)) & 1))
        fail_unwritten(std::max(addr - off + (b << burst_bits_), addr),
                       fmt::format("read of {} bytes at 0x{:x}", total, start));
    std::memcpy(out, reinterpret_cast<const std::uint8_t*>(p) + off, len);
    addr += len, out += len, n -= len;
  }
}

bool BoardStore::written(std::uint64_t addr) const {
  if (addr >= size_) return false;
  return read_burst(addr & ~(burst_ - 1)) != nullptr;
}

std::string BoardStore::locate(std::uint64_t addr) const {
  const DramAddr a = map_.decode(addr);
  return fmt::format("0x{:x} (channel {}, bank {}, row {}, column {})", addr, a.channel, a.bank,
                     a.row, a.column);
}

void BoardStore::fail_unwritten(std::uint64_t addr, std::string_view what) const {
  fail("UnwrittenMemory", "{}: {} was never written", what, locate(addr));
}

}  // namespace vpsim::memory
