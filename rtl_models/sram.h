// Sram — an on-chip SRAM: a fixed capacity in words of a fixed width, read and write ports
// (one word per port per cycle), and access counters. The model holds no data (the datapath payload
// does); it enforces the size (a use beyond the capacity is a configuration error naming the SRAM
// and the shortfall) and counts what the hardware would do: reads, writes, port-cycles and the
// occupancy high-water mark in words.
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
  Sram(std::string name, std::uint64_t words, int word_bytes, int read_ports, int write_ports)
      : name_(std::move(name)),
        words_(words),
        word_bytes_(word_bytes),
        read_ports_(read_ports),
        write_ports_(write_ports) {
    if (words_ == 0 || word_bytes_ <= 0 || read_ports_ <= 0 || write_ports_ <= 0)
      fail("BadParam",
           "SRAM '{}': {} words of {} bytes, {} read and {} write ports is not a memory", name_,
           words_, word_bytes_, read_ports_, write_ports_);
  }

  const std::string& name() const { return name_; }
  std::uint64_t words() const { return words_; }
  int word_bytes() const { return word_bytes_; }
  std::uint64_t bytes() const { return words_ * std::uint64_t(word_bytes_); }
  int read_ports() const { return read_ports_; }
  int write_ports() const { return write_ports_; }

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
  // Cycles the read / write ports need for n words (one word per port per cycle).
  std::uint64_t read_cycles(std::uint64_t n) const { return ceil_div(n, read_ports_); }
  std::uint64_t write_cycles(std::uint64_t n) const { return ceil_div(n, write_ports_); }

  const SramCounters& counters() const { return c_; }

 private:
  std::string name_ = "sram";
  std::uint64_t words_ = 1;
  int word_bytes_ = 1;
  int read_ports_ = 1, write_ports_ = 1;
  SramCounters c_;
  static std::uint64_t ceil_div(std::uint64_t n, int d) {
    return (n + std::uint64_t(d) - 1) / std::uint64_t(d);
  }
};

}  // namespace vpsim::rtl
