// Sram — an on-chip SRAM: a fixed capacity in words of a fixed width, read and write ports
// (one word per port per cycle), and access counters. It enforces the size (a use beyond the
// capacity is a configuration error naming the SRAM and the shortfall) and counts what the
// hardware would do: reads, writes, port-cycles and the occupancy high-water mark in words.
//
// DataSram<Word> — the same SRAM holding its words. Every word carries an owner tag (0: holds
// nothing, never written or released); a unit writes a word with the tag of what it stores
// (a slab, a slice, a section) and reads it naming the tag it expects. A read of a word that
// was never written, was released, holds another owner's data, or has a write in flight
// (read-before-write) is a model error, Error("ModelError"), naming the SRAM, the unit, the
// word, the cycle and what the word holds: a bug of the model (or an injected fault), never
// a silent value.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/clock.h"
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
    if (need > words_) throw Error("BufferTooSmall", shortfall(need, what));
  }
  std::string shortfall(std::uint64_t need, const std::string& what) const {
    return fmt::format(
        "{} needs {} words ({} bytes) of SRAM '{}', which has {} ({} bytes): short by {} words "
        "({} bytes)",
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

// Where model errors go: by default each is thrown at once as Error("ModelError"); with
// keep_going (fault-injection runs only) they are counted, the first is kept, and the model
// goes on with whatever the word holds, as the hardware would.
struct ModelErrors {
  bool keep_going = false;
  std::uint64_t count = 0;
  std::string first;
  void report(const std::string& message) {
    if (!keep_going) throw Error("ModelError", message);
    if (count++ == 0) first = message;
  }
};

// Reports a model error to `errors`, or throws it when there is no sink.
inline void report_model_error(ModelErrors* errors, const std::string& message) {
  if (errors)
    errors->report(message);
  else
    throw Error("ModelError", message);
}

// Owner tag of a word: 0 = nothing; bit 31 = a read-for-update is waiting for its write.
inline constexpr std::uint32_t kNoOwner = 0;
inline constexpr std::uint32_t kWritePending = 0x80000000u;

template <class Word>
class DataSram : public Sram {
  struct Cell {
    std::uint32_t tag = kNoOwner;
    Word w{};
  };

 public:
  DataSram() = default;
  // `reader` names the unit(s) that read it and `owner` what a tag stands for in messages
  // (tag t = owner t - 1: "slab 12").
  DataSram(const Sram& geometry, std::string reader, std::string owner)
      : Sram(geometry),
        unit_(std::move(reader)),
        owner_(std::move(owner)),
        cells_(static_cast<std::size_t>(geometry.words())),
        size_(cells_.size()) {}

  // The cycle reported in model errors (the chip's current core cycle) and where they go.
  void set_clock(const Cycle* now) { now_ = now; }
  void set_errors(ModelErrors* e) { errors_ = e; }

  void write(std::uint64_t addr, const Word& w, std::uint32_t tag) {
    Accesses a(*this);
    a.write(addr, w, tag);
    a.done();
  }
  // A run of writes, words [first, first + n) with `tag`, their data filled in place through
  // run[i] (one range check and one count for the run).
  class WriteRun {
   public:
    Word& operator[](std::uint64_t i) {
      Cell& c = cells_[i];
      c.tag = tag_;
      return c.w;
    }

   private:
    friend class DataSram;
    WriteRun(Cell* cells, std::uint32_t tag) : cells_(cells), tag_(tag) {}
    Cell* cells_;
    std::uint32_t tag_;
  };
  WriteRun write_run(std::uint64_t first, std::uint64_t n, std::uint32_t tag) {
    if (n > 0) {
      cell(first, "write");
      cell(first + n - 1, "write");
    }
    Sram::write(n);
    return WriteRun(cells_.data() + first, tag);
  }
  // The word at `addr`, which must hold `tag`'s data.
  const Word& read(std::uint64_t addr, std::uint32_t tag) {
    const Word& w = peek(addr, tag);
    Sram::read(1);
    return w;
  }
  // Four reads of one cycle (a sample's 2 x 2 records): when every address is inside the SRAM
  // and every word holds `tag`'s data, their words (counted as four reads) and true; else
  // false and nothing is done (the caller then makes the four reads one by one, which report
  // what is wrong as they always do).
  bool read4(const std::uint64_t (&addr)[4], std::uint32_t tag, const Word* (&out)[4]) {
    if (std::max(std::max(addr[0], addr[1]), std::max(addr[2], addr[3])) >= size_) return false;
    return read4_inside(addr, tag, out);
  }
  // read4 of four addresses the caller knows to be inside the SRAM (below words()): the bounds
  // test, which they would pass, is not made.
  bool read4_inside(const std::uint64_t (&addr)[4], std::uint32_t tag, const Word* (&out)[4]) {
    const Cell* c = cells_.data();
    const Cell &c0 = c[addr[0]], &c1 = c[addr[1]], &c2 = c[addr[2]], &c3 = c[addr[3]];
    if (((c0.tag ^ tag) | (c1.tag ^ tag) | (c2.tag ^ tag) | (c3.tag ^ tag)) != 0) return false;
    out[0] = &c0.w;
    out[1] = &c1.w;
    out[2] = &c2.w;
    out[3] = &c3.w;
    Sram::read(4);
    return true;
  }
  // The same check without counting an access: for a model's own copies of words it has
  // already counted (a decoded slab), so that the counters stay the hardware's reads.
  const Word& peek(std::uint64_t addr, std::uint32_t tag) {
    const Cell& c = cell(addr, "read");
    if (c.tag != tag) [[unlikely]]
      mismatch(addr, tag, c.tag);
    return c.w;
  }
  // A read whose write-back follows (read-modify-write): until write() the word is pending,
  // and any other read of it is a read-before-write model error.
  const Word& read_for_update(std::uint64_t addr, std::uint32_t tag) {
    Accesses a(*this);
    const Word& w = a.read_for_update(addr, tag);
    a.done();
    return w;
  }
  // A cycle's accesses made in a loop (a row of pipelines' grants or retirements): each is
  // the DataSram access of its name, with the same bounds test, tag test and model error,
  // but with the cells and size held here (in registers: the SRAM's own would be loaded
  // again after every store of a word) and the reads and writes counted at done(), which the
  // caller makes after the loop. Nothing reads the counts in between; an access beyond the
  // SRAM throws whatever the error policy (as it always did), and then no count of the
  // frame is reported.
  class Accesses {
   public:
    explicit Accesses(DataSram& s) : s_(s), cells_(s.cells_.data()), size_(s.size_) {}
    const Word& read_for_update(std::uint64_t addr, std::uint32_t tag) {
      Cell& c = cell(addr, "read");
      if (c.tag != tag) [[unlikely]]
        s_.mismatch(addr, tag, c.tag);
      c.tag |= kWritePending;
      ++reads_;
      return c.w;
    }
    void write(std::uint64_t addr, const Word& w, std::uint32_t tag) { fill(addr, tag) = w; }
    // A write whose data the caller fills in place (the returned word, until the next access).
    Word& fill(std::uint64_t addr, std::uint32_t tag) {
      Cell& c = cell(addr, "write");
      c.tag = tag;
      ++writes_;
      return c.w;
    }
    void done() {
      s_.Sram::read(reads_);
      s_.Sram::write(writes_);
    }

   private:
    Cell& cell(std::uint64_t addr, const char* what) {
      if (addr >= size_) [[unlikely]]
        s_.beyond(addr, what);
      return cells_[static_cast<std::size_t>(addr)];
    }
    DataSram& s_;
    Cell* cells_;
    std::uint64_t size_;
    std::uint64_t reads_ = 0, writes_ = 0;
  };
  // Whether word `addr` holds `tag`'s data (no access: for checks that are not reads).
  bool holds(std::uint64_t addr, std::uint32_t tag) const {
    return addr < cells_.size() && cells_[static_cast<std::size_t>(addr)].tag == tag;
  }
  std::uint32_t tag(std::uint64_t addr) const { return cells_[static_cast<std::size_t>(addr)].tag; }
  // Words [first, first + n) hold nothing from now on.
  void release(std::uint64_t first, std::uint64_t n) {
    for (std::uint64_t a = first; a < first + n && a < cells_.size(); ++a)
      cells_[static_cast<std::size_t>(a)].tag = kNoOwner;
  }
  const std::string& unit() const { return unit_; }

 private:
  Cell& cell(std::uint64_t addr, const char* what) {
    if (addr >= size_) [[unlikely]]
      beyond(addr, what);
    return cells_[static_cast<std::size_t>(addr)];
  }
  // Beyond the SRAM: never carried on, whatever the error policy (there is no word).
  [[noreturn]] void beyond(std::uint64_t addr, const char* what) const {
    fail("ModelError", "{}: {} of word {} of SRAM '{}' (cycle {}), which has {} words", unit_, what,
         addr, name(), now_ ? *now_ : 0, cells_.size());
  }
  std::string describe(std::uint32_t tag) const {
    if (tag == kNoOwner) return "nothing (never written, or released)";
    const std::string what = fmt::format("the data of {} {}", owner_, (tag & ~kWritePending) - 1);
    return tag & kWritePending ? what + " with its write-back still in flight (read before write)"
                               : what;
  }
  void mismatch(std::uint64_t addr, std::uint32_t want, std::uint32_t have) const {
    const std::string m = fmt::format(
        "{}: read of word {} of SRAM '{}' at cycle {} expected the data of {} {} but the word "
        "holds {}",
        unit_, addr, name(), now_ ? *now_ : 0, owner_, want - 1, describe(have));
    report_model_error(errors_, m);
  }
  std::string unit_ = "unit", owner_ = "owner";
  std::vector<Cell> cells_;
  std::uint64_t size_ = 0;  // cells_.size(), kept for the bounds test of every access
  const Cycle* now_ = nullptr;
  ModelErrors* errors_ = nullptr;
};

}  // namespace vpsim::rtl
