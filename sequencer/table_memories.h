// TableMemories — the on-chip SRAMs of the per-view tables the host loads before the frame:
// the classification lookup tables (VLI: up to four, one of up to 4096 entries and the others
// of up to 256), the opacity-correction table, the gradient-magnitude modulation table and
// the two reflectance cube maps (emissive+diffuse and specular sums).
//
// Only the tables of the units the scene needs are built (SceneUnits); a scene table larger
// than its SRAM is Error("BufferTooSmall") naming the table and the shortfall. Each table is
// replicated per pipeline (one read port per pipeline), so lookups never stall; what the
// model counts is the words the host loads and the lookups the samples make: per sample that
// enters a pipeline, one word of each classification table (interpolate-first), of the
// opacity-correction and modulation tables, and 4 words (bilinear) or 1 of each reflectance
// map; classify-first classifies the voxels the z-interpolator reads, one lookup per table
// and voxel.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipelines/datapath.h"
#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sim/scene.h"

namespace vpsim {
class StatsRegistry;
}

namespace vpsim::sequencer {

struct TableMemory {
  std::string key;  // stats name: chip.sram.<key>
  rtl::Sram sram;
  std::uint64_t loaded = 0;      // words the host writes per view
  std::uint64_t per_sample = 0;  // words read per sample entering a pipeline
  std::uint64_t per_voxel = 0;   // words read per voxel the z-interpolator reads
};

class TableMemories {
 public:
  TableMemories(const Scene& scene, const SceneUnits& units, const pipelines::DatapathConfig& dp,
                const ChipConfig& cfg);
  // Lookups of n samples entering the pipelines / n voxels read by the z-interpolator.
  void samples(std::uint64_t n) {
    for (TableMemory& t : tables_)
      if (t.per_sample) t.sram.read(n * t.per_sample);
  }
  void voxels(std::uint64_t n) {
    for (TableMemory& t : tables_)
      if (t.per_voxel) t.sram.read(n * t.per_voxel);
  }
  // The host's per-view load (words written into every table).
  std::uint64_t load();
  const std::vector<TableMemory>& tables() const { return tables_; }
  void bind(StatsRegistry& r) const;

 private:
  std::vector<TableMemory> tables_;
};

}  // namespace vpsim::sequencer
