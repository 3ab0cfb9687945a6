// Rom<Entry, Size> and Lut<Entry, Size>: on-chip tables with access counting.
//
// A Rom's contents are fixed when it is built (seed tables of the reciprocal units); a Lut
// is a Rom the host can load (classification tables, reflectance maps, opacity correction).
// One read port: every read() is one access and is counted; peek() looks without counting
// (tests, dumps). An index outside [0, Size) is a model error ("TableIndex"), never a silent
// wrap — except through read(UInt<N>) with 2^N <= Size, which cannot be out of range and so
// is not checked.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "rtl_models/uint.h"
#include "sim/error.h"

namespace vpsim::rtl {

template <typename Entry, std::size_t Size>
class Rom {
  static_assert(Size >= 1, "Rom: Size >= 1");

 public:
  using entry_type = Entry;
  static constexpr std::size_t size = Size;
  // Address bits: the smallest n with 2^n >= Size.
  static constexpr int index_bits = [] {
    int n = 0;
    while ((std::size_t{1} << n) < Size) ++n;
    return n;
  }();

  Rom() = default;  // value-initialised entries
  explicit Rom(const std::array<Entry, Size>& contents) : data_(contents) {}
  // Entry i = gen(i) for every i.
  template <typename Gen>
  static Rom generate(Gen&& gen) {
    Rom r;
    for (std::size_t i = 0; i < Size; ++i) r.data_[i] = gen(i);
    return r;
  }

  // One counted read access.
  const Entry& read(std::size_t i) {
    if (i >= Size) fail("TableIndex", "table read at {} of a {}-entry table", i, Size);
    ++reads_;
    return data_[i];
  }
  template <int N>
  const Entry& read(UInt<N> i) {
    if constexpr ((std::uint64_t{1} << N) <= Size) {
      ++reads_;
      return data_[i.raw()];
    } else {
      return read(static_cast<std::size_t>(i.raw()));
    }
  }
  // Uncounted look (tests, table dumps).
  const Entry& peek(std::size_t i) const {
    if (i >= Size) fail("TableIndex", "table peek at {} of a {}-entry table", i, Size);
    return data_[i];
  }
  const std::array<Entry, Size>& contents() const { return data_; }

  std::uint64_t reads() const { return reads_; }
  void reset_counters() { reads_ = 0; }

 protected:
  std::array<Entry, Size> data_{};
  std::uint64_t reads_ = 0;
};

template <typename Entry, std::size_t Size>
class Lut : public Rom<Entry, Size> {
 public:
  using Rom<Entry, Size>::Rom;

  // One counted host write.
  void write(std::size_t i, const Entry& e) {
    if (i >= Size) fail("TableIndex", "table write at {} of a {}-entry table", i, Size);
    ++writes_;
    this->data_[i] = e;
  }
  // Whole-table load (counted as Size writes).
  void load(const std::array<Entry, Size>& contents) {
    this->data_ = contents;
    writes_ += Size;
  }

  std::uint64_t writes() const { return writes_; }
  void reset_counters() {
    Rom<Entry, Size>::reset_counters();
    writes_ = 0;
  }

 private:
  std::uint64_t writes_ = 0;
};

}  // namespace vpsim::rtl
