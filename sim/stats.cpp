#include "sim/stats.h"

#include <fstream>

#include "sim/error.h"

namespace vpsim {

StatsSnapshot StatsSnapshot::operator-(const StatsSnapshot& start) const {
  if (start.values.size() != values.size())
    fail("StatsMismatch", "snapshots of different registries ({} vs {} slots)", values.size(),
         start.values.size());
  StatsSnapshot d;
  d.values.resize(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) d.values[i] = values[i] - start.values[i];
  return d;
}

std::uint64_t StatsView::operator[](const std::string& name) const {
  return r_.value(s_, name);
}

void StatsRegistry::add(Entry e) {
  if (e.name.empty() || e.name.front() == '.' || e.name.back() == '.')
    fail("BadStatName", "bad statistic name '{}'", e.name);
  if (index_.count(e.name)) fail("DuplicateStat", "statistic '{}' bound twice", e.name);
  // A name may not be both a leaf and a group ("a.b" and "a.b.c").
  for (const auto& o : entries_) {
    const std::string& s = o.name.size() < e.name.size() ? o.name : e.name;
    const std::string& l = o.name.size() < e.name.size() ? e.name : o.name;
    if (l.compare(0, s.size(), s) == 0 && l[s.size()] == '.')
      fail("DuplicateStat", "statistic '{}' is also a group of '{}'", s, l);
  }
  e.slot = slots_;
  slots_ += e.slots;
  index_[e.name] = entries_.size();
  entries_.push_back(std::move(e));
}

void StatsRegistry::counter(const std::string& name, const std::uint64_t& ref,
                            const std::string& unit, const std::string& description) {
  Entry e;
  e.name = name, e.unit = unit, e.description = description, e.kind = Kind::Counter;
  e.ref = &ref;
  e.slots = 1;
  add(std::move(e));
}

void StatsRegistry::histogram(const std::string& name, const std::vector<std::uint64_t>& bins,
                              std::uint64_t bin_width, const std::string& unit,
                              const std::string& description) {
  if (bins.empty() || bin_width == 0)
    fail("BadStatName", "histogram '{}' needs bins and a bin width", name);
  Entry e;
  e.name = name, e.unit = unit, e.description = description, e.kind = Kind::Histogram;
  e.bins = &bins;
  e.bin_width = bin_width;
  e.slots = bins.size();
  add(std::move(e));
}

void StatsRegistry::formula(const std::string& name, const std::string& unit,
                            const std::string& description, Formula f) {
  Entry e;
  e.name = name, e.unit = unit, e.description = description, e.kind = Kind::Formula;
  e.f = std::move(f);
  add(std::move(e));
}

StatsSnapshot StatsRegistry::snapshot() const {
  StatsSnapshot s;
  s.values.resize(slots_);
  for (const auto& e : entries_) {
    if (e.kind == Kind::Counter) s.values[e.slot] = *e.ref;
    if (e.kind == Kind::Histogram)
      for (std::size_t i = 0; i < e.slots; ++i) s.values[e.slot + i] = (*e.bins)[i];
  }
  return s;
}

std::uint64_t StatsRegistry::value(const StatsSnapshot& s, const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) fail("UnknownStat", "no statistic named '{}'", name);
  const Entry& e = entries_[it->second];
  if (e.kind != Kind::Counter) fail("UnknownStat", "statistic '{}' is not a counter", name);
  return s.values.at(e.slot);
}

double StatsRegistry::formula_value(const StatsSnapshot& s, const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) fail("UnknownStat", "no statistic named '{}'", name);
  const Entry& e = entries_[it->second];
  if (e.kind == Kind::Counter) return static_cast<double>(s.values.at(e.slot));
  if (e.kind != Kind::Formula) fail("UnknownStat", "statistic '{}' is not a formula", name);
  return e.f(StatsView(*this, s));
}

nlohmann::json StatsRegistry::to_json(const StatsSnapshot& s) const {
  nlohmann::json root = nlohmann::json::object();
  for (const auto& e : entries_) {
    nlohmann::json* node = &root;
    std::size_t pos = 0;
    while (true) {
      std::size_t dot = e.name.find('.', pos);
      if (dot == std::string::npos) break;
      node = &(*node)[e.name.substr(pos, dot - pos)];
      pos = dot + 1;
    }
    nlohmann::json leaf = {{"unit", e.unit}, {"description", e.description}};
    if (e.kind == Kind::Counter) leaf["value"] = s.values.at(e.slot);
    if (e.kind == Kind::Formula) leaf["value"] = e.f(StatsView(*this, s));
    if (e.kind == Kind::Histogram) {
      leaf["bin_width"] = e.bin_width;
      std::vector<std::uint64_t> b(s.values.begin() + static_cast<long>(e.slot),
                                   s.values.begin() + static_cast<long>(e.slot + e.slots));
      leaf["bins"] = b;
    }
    (*node)[e.name.substr(pos)] = std::move(leaf);
  }
  return root;
}

void StatsRegistry::write_json(const std::string& path, const StatsSnapshot& s) const {
  std::ofstream f(path);
  if (!f) fail("CantWrite", "cannot write statistics to '{}'", path);
  f << to_json_string(s) << "\n";
}

void EpochSeries::add(const std::string& name, const std::uint64_t& ref, const std::string& unit,
                      const std::string& description) {
  for (const Source& s : sources_)
    if (s.name == name) fail("DuplicateStat", "epoch counter '{}' bound twice", name);
  sources_.push_back(Source{name, unit, description, &ref, 0, {}});
}

void EpochSeries::start(std::uint64_t cycle) {
  rows_ = 0;
  last_length_ = 0;
  begin_ = cycle;
  for (Source& s : sources_) {
    s.last = *s.ref;
    s.per_epoch.clear();
  }
  next_ = length_ > 0 ? cycle + length_ : ~std::uint64_t{0};
}

void EpochSeries::close_epoch() {
  for (Source& s : sources_) {
    s.per_epoch.push_back(*s.ref - s.last);
    s.last = *s.ref;
  }
  ++rows_;
}

void EpochSeries::sample(std::uint64_t cycle) {
  while (cycle >= next_) {
    close_epoch();
    last_length_ = length_;
    begin_ = next_;
    next_ += length_;
  }
}

void EpochSeries::finish(std::uint64_t cycle) {
  if (length_ == 0) return;
  sample(cycle);
  if (cycle > begin_) {
    close_epoch();
    last_length_ = cycle - begin_;
    begin_ = cycle;
  }
  next_ = ~std::uint64_t{0};
}

nlohmann::json EpochSeries::to_json() const {
  nlohmann::json root = nlohmann::json::object();
  root["length"] = {{"value", length_},
                    {"unit", "cycles"},
                    {"description", "epoch length (0 = no epoch counters)"}};
  root["count"] = {{"value", rows_}, {"unit", "epochs"}, {"description", "epochs recorded"}};
  root["last_length"] = {{"value", last_length_},
                         {"unit", "cycles"},
                         {"description", "length of the last epoch (the frame's end cuts it)"}};
  for (const Source& s : sources_) {
    nlohmann::json* node = &root;
    std::size_t pos = 0;
    for (std::size_t dot; (dot = s.name.find('.', pos)) != std::string::npos; pos = dot + 1)
      node = &(*node)[s.name.substr(pos, dot - pos)];
    (*node)[s.name.substr(pos)] = {{"unit", s.unit + " per epoch"},
                                   {"description", s.description},
                                   {"per_epoch", s.per_epoch}};
  }
  return root;
}

}  // namespace vpsim
