// Sram — an on-chip SRAM: a fixed capacity in words of a fixed width, a number of ports, and
// access counters. The model holds no data (the datapath payload does); it enforces the size
// (a use beyond the capacity is a configuration error naming the SRAM and the shortfall) and
// counts what the hardware would do: reads, writes, port-cycles and the occupancy high-water
// mark in words.
#pragma once

#include <cstdint>
#include <string>

#include "sim/error.h"

namespace vpsim::rtl {

struct SramCounters {
  std::uint64_t reads = 0;       // words read
  std::uint64_t writes = 0;      // words written
  std::uint64_t high_water = 0;  // largest occupancy in words
};

class Sram {
 public:
  Sram() = default;
  Sram(std::string name, std::uint64_t words, int word_bytes, int ports)
      : name_(std::move(name)), words_(words), word_bytes_(word_bytes), ports_(ports) {
    if (words_ == 0 || word_bytes_ <= 0 || ports_ <= 0)
      fail("BadParam", "SRAM '{}': {} words of {} bytes, {} ports is not a memory", name_, words_,
           word_bytes_, ports_);
  }

  const std::string& name() const { return name_; }
  std::uint64_t words() const { return words_; }
  int word_bytes() const { return word_bytes_; }
  std::uint64_t bytes() const { return words_ * std::uint64_t(word_bytes_); }
  int ports() const { return ports_; }

  // Refuses a configuration that needs `need` words: Error("BufferTooSmall") naming `what`.
  void require(std::uint64_t need, const std::string& what) const {
    if (need > words_)
      fail("BufferTooSmall",
           "{} needs {} words ({} bytes) of SRAM '{}', which has {} ({} bytes): short by {} "
           "words ({} bytes)",
           what, need, need * std::uint64_t(word_bytes_), name_, words_, bytes(), need - words_,
           (need - words_) * std::uint64_t(word_bytes_));
  }

  void read(std::uint64_t n) { c_.reads += n; }
  void write(std::uint64_t n) { c_.writes += n; }
  // Current occupancy in words (for the high-water mark).
  void occupancy(std::uint64_t used) {
    if (used > c_.high_water) c_.high_water = used;
  }
  // Cycles the SRAM's ports need for n accesses (one word per port per cycle).
  std::uint64_t port_cycles(std::uint64_t n) const {
    return (n + std::uint64_t(ports_) - 1) / std::uint64_t(ports_);
  }

  const SramCounters& counters() const { return c_; }

 private:
  std::string name_ = "sram";
  std::uint64_t words_ = 1;
  int word_bytes_ = 1;
  int ports_ = 1;
  SramCounters c_;
};

}  // namespace vpsim::rtl
