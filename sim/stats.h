// vpsim statistics registry.
//
// Units own their counters as plain std::uint64_t members and bind them here once, at
// setup, under a hierarchical dotted name ("memory.ch3.row_hits") with a unit and a
// description. The hot path only increments the members; nothing here is touched per
// cycle. A snapshot copies every bound value; snapshots subtract, so a region of interest
// is `end - start`. Derived figures (bandwidth, rates) are formulas over a snapshot, so they
// are recomputed correctly for a region of interest. Output is JSON, nested by name.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

namespace vpsim {

struct StatsSnapshot {
  std::vector<std::uint64_t> values;  // one slot per counter, histograms flattened
  StatsSnapshot operator-(const StatsSnapshot& start) const;
};

class StatsRegistry;

// Read access to a snapshot by name, for formulas.
class StatsView {
 public:
  StatsView(const StatsRegistry& r, const StatsSnapshot& s) : r_(r), s_(s) {}
  std::uint64_t operator[](const std::string& name) const;

 private:
  const StatsRegistry& r_;
  const StatsSnapshot& s_;
};

class StatsRegistry {
 public:
  using Formula = std::function<double(const StatsView&)>;

  // Binds a counter. Names must be unique; the referenced integer must outlive the registry.
  void counter(const std::string& name, const std::uint64_t& ref, const std::string& unit,
               const std::string& description);
  // Binds a histogram: bins[i] counts values in [i*bin_width, (i+1)*bin_width); the last bin
  // also holds everything above. The vector must not be resized after binding.
  void histogram(const std::string& name, const std::vector<std::uint64_t>& bins,
                 std::uint64_t bin_width, const std::string& unit, const std::string& description);
  // A derived value computed from a snapshot.
  void formula(const std::string& name, const std::string& unit, const std::string& description,
               Formula f);

  StatsSnapshot snapshot() const;
  std::uint64_t value(const StatsSnapshot& s, const std::string& name) const;
  double formula_value(const StatsSnapshot& s, const std::string& name) const;
  bool has(const std::string& name) const { return index_.count(name) != 0; }

  // {"a": {"b": {"value": 3, "unit": "...", "description": "..."}}}
  nlohmann::json to_json(const StatsSnapshot& s) const;
  std::string to_json_string(const StatsSnapshot& s, int indent = 2) const {
    return to_json(s).dump(indent);
  }
  void write_json(const std::string& path, const StatsSnapshot& s) const;

 private:
  enum class Kind { Counter, Histogram, Formula };
  struct Entry {
    std::string name, unit, description;
    Kind kind = Kind::Counter;
    const std::uint64_t* ref = nullptr;
    const std::vector<std::uint64_t>* bins = nullptr;
    std::uint64_t bin_width = 0;
    std::size_t slot = 0, slots = 0;
    Formula f;
  };
  void add(Entry e);
  std::vector<Entry> entries_;
  std::unordered_map<std::string, std::size_t> index_;
  std::size_t slots_ = 0;
};

// Epoch counters: every `length` cycles of one clock, the increase of each bound counter over
// that epoch (bandwidth over the frame, samples per epoch). The owner calls sample(c) when
// its cycle c reaches next(): the hot path pays one comparison per cycle, nothing else.
// start() takes the baseline at the region's first cycle; finish() closes the last, partial
// epoch, so each counter's epochs sum to its increase over the region.
class EpochSeries {
 public:
  // 0 = off (next() is never reached and nothing is recorded).
  void set_length(std::uint64_t cycles) { length_ = cycles; }
  // Binds a counter (the referenced integer must outlive the series).
  void add(const std::string& name, const std::uint64_t& ref, const std::string& unit,
           const std::string& description);
  void start(std::uint64_t cycle);
  void sample(std::uint64_t cycle);  // closes every epoch that ends at or before `cycle`
  void finish(std::uint64_t cycle);  // closes the epochs up to `cycle`, the last partial
  std::uint64_t next() const { return next_; }
  // {"length": {...}, "count": {...}, "last_length": {...}, "a": {"b": {"unit", "description",
  // "per_epoch": [...]}}}
  nlohmann::json to_json() const;

 private:
  void close_epoch();
  struct Source {
    std::string name, unit, description;
    const std::uint64_t* ref;
    std::uint64_t last = 0;
    std::vector<std::uint64_t> per_epoch;
  };
  std::vector<Source> sources_;
  std::uint64_t length_ = 0, next_ = ~std::uint64_t{0}, begin_ = 0, last_length_ = 0;
  std::size_t rows_ = 0;
};

}  // namespace vpsim
