// TableMemories — the on-chip SRAMs of the per-view tables the host loads before the frame:
// the classification lookup tables (VLI: up to four, one of up to 4096 entries and the others
// of up to 256), the opacity-correction table, the gradient-magnitude modulation table and
// the two reflectance cube maps (emissive+diffuse and specular sums).
//
// Only the tables of the units the programming needs are built (SceneUnits); a table larger
// than its SRAM is Error("BufferTooSmall") naming the table and the shortfall. The SRAMs hold
// their words: before the frame the tables are written into them (load) from a TableImage,
// which the command processor's DMA engine decodes from the stream's table DMA (docs/
// command-stream.md, "DMA spaces"; a chip driven directly takes the host's, table_image), and
// the datapath units read every entry they use from here, counted per lookup:
// per sample, one word of each classification table (interpolate-first), of the
// opacity-correction and modulation tables, and 4 texels (bilinear) or 1 of each reflectance
// map (a sample with a zero gradient reads and discards them); classify-first classifies each
// voxel the z-interpolator reads, one lookup per table.
// Each table is replicated per pipeline (one read port per pipeline), so lookups never stall.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipelines/classifier.h"
#include "pipelines/datapath.h"
#include "pipelines/reflectance_map.h"
#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/depth_inputs.h"
#include "sim/scene.h"

namespace vpsim {
class StatsRegistry;
}

namespace vpsim::sequencer {

struct DatapathSetup;

// The per-view tables as their SRAMs hold them: classification entries as the expander makes
// them (U1.color_frac RGBA, Classifier::entry_of), opacity-correction entries U1.color_frac,
// modulation factors U1.12, reflectance-map texels U4.rmap_frac (docs/datapath.md).
struct TableImage {
  std::vector<pipelines::Rgba> lut[4];  // by leaf
  std::vector<std::int64_t> opacity, gm, rmap_diffuse, rmap_specular;
  // Space leaping (space_leaping.block): the bitmap's bytes (one per block, 0 or 1; empty
  // when the option is off) and the host CPU seconds its build took (0 when it came by DMA).
  std::vector<std::uint8_t> leap;
  double leap_host_seconds = 0.0;
  // The depth unit's input buffers (empty when the programming reads none); the host places
  // them in board memory, not in an SRAM of their own (DepthStamps).
  DepthInputs depth;
};
// The host's tables of `host` (a chip driven without the command stream).
TableImage table_image(const DatapathSetup& host);

struct TableMemory {
  std::string key;  // stats name: chip.sram.<key>
  rtl::Sram sram;
  std::uint64_t loaded = 0;  // words the host writes per view
};

class TableMemories {
 public:
  // The SRAMs for the tables of `setup` (its classifiers' sizes, its datapath widths).
  TableMemories(const DatapathSetup& setup, const SceneUnits& units, const ChipConfig& cfg);
  // The per-view load: writes the tables of `t` that the programming uses into their SRAMs;
  // returns the words.
  std::uint64_t load(const TableImage& t);

  // Lookups (one counted read each). Classification table of leaf l at index i.
  const pipelines::Rgba& lut(int leaf, std::size_t i) {
    const std::size_t l = static_cast<std::size_t>(leaf);
    tables_[lut_table_[l]].sram.read(1);
    return lut_[l][i];
  }
  std::int64_t opacity(std::size_t i) {
    tables_[opacity_table_].sram.read(1);
    return opacity_[i];
  }
  std::int64_t gm(std::size_t i) {
    tables_[gm_table_].sram.read(1);
    return gm_[i];
  }
  // Texel i of both reflectance maps (emissive+diffuse sum, specular sum); the reads are
  // counted per sample by count_texels.
  pipelines::Reflectance texel(std::size_t i) const {
    return {rmap_diffuse_[i], rmap_specular_[i]};
  }
  void count_texels(std::uint64_t n) {
    tables_[rmap_table_].sram.read(n);
    tables_[rmap_table_ + 1].sram.read(n);
  }
  // A lookup whose value is known not to matter (an inert sample), counted only.
  void count_opacity() { tables_[opacity_table_].sram.read(1); }
  void count_lut(int leaf) { tables_[lut_table_[static_cast<std::size_t>(leaf)]].sram.read(1); }
  // A classification table's contents (no access: for the model's caches of what a lookup
  // returns).
  const std::vector<pipelines::Rgba>& lut_words(int leaf) const {
    return lut_[static_cast<std::size_t>(leaf)];
  }
  void count_gm() { tables_[gm_table_].sram.read(1); }
  const std::vector<TableMemory>& tables() const { return tables_; }
  void bind(StatsRegistry& r) const;

 private:
  std::vector<TableMemory> tables_;
  std::size_t lut_table_[4] = {0, 0, 0, 0};  // tables_ index of each leaf's SRAM
  std::size_t opacity_table_ = 0, gm_table_ = 0, rmap_table_ = 0;
  bool has_opacity_ = false, has_gm_ = false, has_rmap_ = false;
  int leaves_ = 1;
  bool correct_ = false, need_magnitude_ = false, shade_ = false;
  std::vector<pipelines::Rgba> lut_[4];
  std::vector<std::int64_t> opacity_, gm_, rmap_diffuse_, rmap_specular_;
};

}  // namespace vpsim::sequencer
