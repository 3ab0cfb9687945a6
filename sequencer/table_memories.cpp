#include "sequencer/table_memories.h"

#include <fmt/format.h>

#include "sequencer/host/datapath_setup.h"
#include "sim/error.h"
#include "sim/stats.h"

namespace vpsim::sequencer {

TableMemories::TableMemories(const Scene& scene, const SceneUnits& u,
                             const pipelines::DatapathConfig& dp, const ChipConfig& cfg) {
  const int ports = cfg.pipelines;
  auto add = [&](const std::string& key, const std::string& name, std::uint64_t capacity,
                 int word_bytes, std::uint64_t need, const std::string& what) {
    TableMemory t{key, rtl::Sram(name, capacity, word_bytes, ports, 1), need};
    t.sram.require(need, what);
    t.sram.occupancy(need);
    tables_.push_back(std::move(t));
    return tables_.size() - 1;
  };
  // Classification: the scene's tables in leaf order; the one of more than 256 entries (at
  // most one) goes into the large SRAM, the others into the small ones.
  std::vector<int> sizes = {scene.classification.table.size()};
  for (const ClassLeaf& l : scene.classification.more) sizes.push_back(l.table.size());
  while (static_cast<int>(sizes.size()) < u.tables) sizes.push_back(0);  // units: all
  int small = 0;
  bool large_used = false;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const std::uint64_t need = std::uint64_t(sizes[i]);
    // A table of more than small entries, or any table once the small SRAMs are taken, needs
    // the large SRAM.
    const bool large = need > std::uint64_t(cfg.lut_small_entries) || small == cfg.lut_small_count;
    const std::string what =
        fmt::format("classification table {} ({} entries of 8-bit RGB and 12-bit alpha)", i, need);
    if (large && large_used)
      fail("BufferTooSmall",
           "{} needs the large table SRAM, which another table uses: the chip has one table of "
           "{} entries and {} of {} (tables.*)",
           what, cfg.lut_large_entries, cfg.lut_small_count, cfg.lut_small_entries);
    const std::string key = large ? "lut_large" : fmt::format("lut_small{}", small);
    const std::string name =
        large ? "classification table (large)" : fmt::format("classification table {}", key);
    const std::uint64_t cap = std::uint64_t(large ? cfg.lut_large_entries : cfg.lut_small_entries);
    if (large)
      large_used = true;
    else
      ++small;
    lut_table_[i] = add(key, name, cap, 5, need, what);
  }
  if (u.opacity_correction) {
    const std::uint64_t need = std::uint64_t{1} << dp.opacity_index_bits;
    opacity_table_ = add(
        "opacity_table", "opacity-correction table", std::uint64_t(cfg.opacity_entries), 2, need,
        fmt::format("the opacity-correction table (2^{} entries)", dp.opacity_index_bits));
  }
  if (u.magnitude) {
    const std::uint64_t need = std::uint64_t(dp.gm_table_size);
    gm_table_ = add("gm_table", "gradient-magnitude table", std::uint64_t(cfg.gm_entries), 2, need,
                    fmt::format("the gradient-magnitude modulation table ({} entries)", need));
  }
  if (u.shading) {
    const std::uint64_t need = 6 * std::uint64_t(dp.rmap_size) * std::uint64_t(dp.rmap_size);
    rmap_table_ = tables_.size();
    for (const char* m : {"diffuse", "specular"})
      add(fmt::format("rmap_{}", m), fmt::format("{} reflectance map", m),
          std::uint64_t(cfg.rmap_entries), 2, need,
          fmt::format("the {} reflectance map (6 faces of {}x{})", m, dp.rmap_size, dp.rmap_size));
  }
  has_opacity_ = u.opacity_correction;
  has_gm_ = u.magnitude;
  has_rmap_ = u.shading;
}

std::uint64_t TableMemories::load(const DatapathSetup& host) {
  std::uint64_t words = 0;
  auto put = [&](std::size_t table, auto& dst, const auto& src) {
    dst.assign(src.begin(), src.end());
    tables_[table].sram.write(src.size());
    words += src.size();
  };
  for (int l = 0; l < host.leaves; ++l) {
    const pipelines::Classifier& c = l == 0 ? host.classifier : host.leaf_classifier[l - 1];
    std::vector<pipelines::Rgba> entries(static_cast<std::size_t>(c.size()));
    for (int i = 0; i < c.size(); ++i) entries[static_cast<std::size_t>(i)] = c.entry(i);
    put(lut_table_[l], lut_[l], entries);
  }
  if (has_opacity_ && host.correct) put(opacity_table_, opacity_, host.opacity.table());
  if (has_gm_ && host.need_magnitude) put(gm_table_, gm_, host.gmu.table());
  if (has_rmap_ && host.shade) {
    std::vector<std::int64_t> d, s;
    for (const pipelines::Reflectance& r : host.rmap.texels()) {
      d.push_back(r.kd);
      s.push_back(r.ks);
    }
    put(rmap_table_, rmap_diffuse_, d);
    put(rmap_table_ + 1, rmap_specular_, s);
  }
  return words;
}

// The host's writes happen before the frame (chip.load.table_words), so a table's frame
// counters are its lookups and its size in use.
void TableMemories::bind(StatsRegistry& r) const {
  for (const TableMemory& t : tables_) {
    const std::string k = "chip.sram." + t.key;
    r.counter(k + ".reads", t.sram.counters().reads, "words", t.sram.name() + " lookups");
    r.counter(k + ".high_water", t.sram.counters().high_water, "words",
              t.sram.name() + " words in use");
  }
}

}  // namespace vpsim::sequencer
