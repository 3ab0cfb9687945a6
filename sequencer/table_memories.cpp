#include "sequencer/table_memories.h"

#include <fmt/format.h>

#include "sequencer/host/datapath_setup.h"
#include "sim/error.h"
#include "sim/stats.h"

namespace vpsim::sequencer {

TableImage table_image(const DatapathSetup& host) {
  TableImage t;
  for (int l = 0; l < host.leaves; ++l) {
    const pipelines::Classifier& c = l == 0 ? host.classifier : host.leaf_classifier[l - 1];
    for (int i = 0; i < c.size(); ++i) t.lut[l].push_back(c.entry(i));
  }
  if (host.correct) t.opacity = host.opacity.table();
  if (host.need_magnitude) t.gm = host.gmu.table();
  if (host.shade)
    for (const pipelines::Reflectance& r : host.rmap.texels()) {
      t.rmap_diffuse.push_back(r.kd);
      t.rmap_specular.push_back(r.ks);
    }
  return t;
}

TableMemories::TableMemories(const DatapathSetup& setup, const SceneUnits& u, const ChipConfig& cfg)
    : leaves_(setup.leaves),
      correct_(setup.correct),
      need_magnitude_(setup.need_magnitude),
      shade_(setup.shade) {
  const pipelines::DatapathConfig& dp = setup.cfg;
  const int ports = cfg.pipelines;
  auto add = [&](const std::string& key, const std::string& name, std::uint64_t capacity,
                 int word_bytes, std::uint64_t need, const std::string& what) {
    TableMemory t{key, rtl::Sram(name, capacity, word_bytes, ports, 1), need};
    t.sram.require(need, what);
    t.sram.occupancy(need);
    tables_.push_back(std::move(t));
    return tables_.size() - 1;
  };
  // Classification: the tables in leaf order; the one of more than 256 entries (at most one)
  // goes into the large SRAM, the others into the small ones.
  std::vector<int> sizes = {setup.classifier.size()};
  for (const pipelines::Classifier& l : setup.leaf_classifier) sizes.push_back(l.size());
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

std::uint64_t TableMemories::load(const TableImage& t) {
  std::uint64_t words = 0;
  auto put = [&](std::size_t table, auto& dst, const auto& src) {
    if (src.size() != tables_[table].loaded)
      fail("ModelError", "{}: {} words loaded into a table of {}", tables_[table].sram.name(),
           src.size(), tables_[table].loaded);
    dst.assign(src.begin(), src.end());
    tables_[table].sram.write(src.size());
    words += src.size();
  };
  for (int l = 0; l < leaves_; ++l) put(lut_table_[l], lut_[l], t.lut[l]);
  if (has_opacity_ && correct_) put(opacity_table_, opacity_, t.opacity);
  if (has_gm_ && need_magnitude_) put(gm_table_, gm_, t.gm);
  if (has_rmap_ && shade_) {
    put(rmap_table_, rmap_diffuse_, t.rmap_diffuse);
    put(rmap_table_ + 1, rmap_specular_, t.rmap_specular);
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
