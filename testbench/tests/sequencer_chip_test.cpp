// The cycle-accurate chip (sequencer::Chip): conservation of samples, bytes and cycles;
// configuration refusals; deadlock report.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "sequencer/chip.h"
#include "sim/error.h"
#include "sim/params.h"
#include "sim/vcd.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

using sequencer::Cause;
using sequencer::Chip;
using sequencer::ChipConfig;
using sequencer::SceneUnits;
using sequencer::UnitCycles;

Scene small_scene(std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {"volume.phantom.size=[64,64,64]", "camera.image=[96,96]"};
  o.insert(o.end(), extra.begin(), extra.end());
  return default_scene(o);
}

struct ChipRun {
  sequencer::FrameReport r;
  std::unique_ptr<Chip> chip;
};

ChipRun run_chip(const Scene& s, const ChipConfig& cfg) {
  ChipRun x;
  x.chip = std::make_unique<Chip>(s, cfg, pipelines::DatapathConfig{});
  x.r = x.chip->run();
  return x;
}

void expect_sums(const UnitCycles& u, std::uint64_t total, const char* what) {
  EXPECT_EQ(u.total(), total) << what;
}

TEST(SequencerChip, ConservationOfSamplesBytesAndCycles) {
  const Scene s = small_scene();
  ChipConfig cfg;
  ChipRun x = run_chip(s, cfg);
  const Chip& c = *x.chip;
  const auto& r = x.r;
  EXPECT_GT(r.cycles, 0u);
  // Every sample position counted exactly once.
  EXPECT_EQ(r.samples + r.skipped_ert + r.skipped_leap, r.positions);
  // The inside samples are exactly the functional model's.
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  EXPECT_EQ(r.samples, f.stats.samples);
  // Bytes read = fetch units x unit bytes = mini-blocks x mini-block bytes, and the memory saw
  // exactly those reads in the frame.
  const auto& st = c.stats();
  const auto v = [&](const char* n) { return st.value(c.frame_stats(), n); };
  const auto& g = c.plan().grid;
  EXPECT_EQ(v("chip.voxel_stepper.bytes"),
            v("chip.voxel_stepper.mini_blocks") * std::uint64_t(g.mini_block_bytes));
  EXPECT_EQ(v("chip.voxel_stepper.bytes"), v("memory.total.bytes_read"));
  EXPECT_EQ(v("chip.voxel_stepper.fetch_units"), c.plan().units);
  EXPECT_EQ(v("chip.pixel_writer.pixels"), std::uint64_t(96 * 96));
  EXPECT_EQ(v("chip.pixel_writer.bytes"), v("memory.total.bytes_written"));
  // Every stamp is a 16-byte colour burst (32-bit RGBA8 pixels) and a 16-byte depth burst.
  EXPECT_EQ(v("chip.pixel_writer.stamps"), std::uint64_t(48 * 48));
  EXPECT_EQ(v("chip.pixel_writer.bytes"), v("chip.pixel_writer.stamps") * 32);
  // Unit categories sum to the frame's cycles.
  expect_sums(c.voxel_stepper().cycles, r.cycles, "voxel stepper");
  expect_sums(c.zinterp().cycles, r.cycles, "z-interpolator");
  expect_sums(c.sample_stepper().cycles, r.cycles, "sample stepper");
  expect_sums(c.pixel_writer().cycles, r.cycles, "pixel writer");
  for (const auto& p : c.sample_stepper().pipeline) expect_sums(p, r.cycles, "pipeline");
  std::uint64_t busy = 0;
  for (const auto& p : c.sample_stepper().pipeline) busy += p[Cause::Busy];
  EXPECT_EQ(busy, r.samples);
  std::printf("%s", c.table(r).c_str());
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

TEST(SequencerChip, StatsJsonHasTheFrameCounters) {
  const Scene s = default_scene({"volume.phantom.size=[32,32,32]", "camera.image=[48,48]"});
  const std::string path = std::string(VPSIM_BINARY_DIR) + "/sequencer_chip_stats.json";
  CycleOptions o;
  o.stats_json = path;
  o.quiet = true;
  const CycleRun r = run_cycle(s, ChipConfig{}, o);
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& c = j["chip"];
  EXPECT_EQ(c["cycles"]["value"].get<std::uint64_t>(), r.report.cycles);
  EXPECT_EQ(c["samples"]["processed"]["value"].get<std::uint64_t>(), r.report.samples);
  for (const char* unit : {"voxel_stepper", "zinterp", "sample_stepper", "pipe0", "pixel_writer"}) {
    std::uint64_t sum = 0;
    for (int i = 0; i < sequencer::kCauses; ++i)
      sum += c[unit][sequencer::cause_name(static_cast<Cause>(i))]["value"].get<std::uint64_t>();
    EXPECT_EQ(sum, r.report.cycles) << unit;
  }
  EXPECT_GT(j["memory"]["total"]["bytes_read"]["value"].get<std::uint64_t>(), 0u);
  EXPECT_GT(c["ddr_efficiency"]["value"].get<double>(), 0.0);
  EXPECT_NE(r.table.find("pixel writer"), std::string::npos);
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

TEST(SequencerChip, ShippedConfigIsTheDefaults) {
  const ChipConfig d;
  const ChipConfig c = ChipConfig::load(
      (std::filesystem::path(VPSIM_SOURCE_ROOT) / "sequencer" / "configs" / "vp1000.yaml")
          .string());
  EXPECT_EQ(c.describe(), d.describe());
  SceneUnits all;
  all.gradients = all.magnitude = all.shading = all.opacity_correction = all.filters = true;
  const auto cs = c.stages(all), ds = d.stages(all);
  ASSERT_EQ(cs.size(), ds.size());
  for (std::size_t i = 0; i < cs.size(); ++i) {
    EXPECT_EQ(cs[i].name, ds[i].name);
    EXPECT_EQ(cs[i].latency, ds[i].latency) << cs[i].name;
  }
  EXPECT_EQ(c.banks(), d.banks());
  EXPECT_EQ(c.voxel_slice_write_ports, d.voxel_slice_write_ports);
  EXPECT_EQ(c.voxel_slice_read_ports, d.voxel_slice_read_ports);
  EXPECT_EQ(c.request_queue, d.request_queue);
  EXPECT_EQ(c.zinterp_voxels_per_cycle, d.zinterp_voxels_per_cycle);
  EXPECT_EQ(c.memory.controller.queue_depth, d.memory.controller.queue_depth);
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// Only what the scene needs: an unshaded MIP scene has no gradient, shading or
// opacity-correction stage and no reflectance-map or opacity-table SRAM, and their counters
// are absent; units: all builds them all on the same scene.
TEST(SequencerChip, OnlyTheUnitsTheSceneNeedsAreBuilt) {
  const Scene s = small_scene(
      {"shading.enabled=false", "blend.mode=mip", "classification.order=interpolate_first"});
  ChipRun lean = run_chip(s, ChipConfig{});
  ChipRun all = run_chip(s, ChipConfig::load("", {"units=all"}));
  auto names = [](const Chip& c) {
    std::string n;
    for (const auto& st : c.sample_stepper().pipes.stages()) n += st.name + " ";
    return n;
  };
  EXPECT_EQ(names(*lean.chip), "interpolation classification compositing ");
  EXPECT_EQ(names(*all.chip),
            "interpolation gradient classification opacity_correction filters shading "
            "compositing ");
  const StatsRegistry& ls = lean.chip->stats();
  EXPECT_TRUE(ls.has("chip.sram.lut_large.reads"));
  for (const char* k : {"chip.sram.opacity_table.reads", "chip.sram.rmap_diffuse.reads",
                        "chip.sram.rmap_specular.reads", "chip.sram.gm_table.reads"}) {
    EXPECT_FALSE(ls.has(k)) << k;
    EXPECT_TRUE(all.chip->stats().has(k)) << k;
  }
  // Interpolate-first: one lookup per table per sample that entered a pipeline.
  EXPECT_EQ(ls.value(lean.chip->frame_stats(), "chip.sram.lut_large.reads"), lean.r.samples);
  // The units change when, never what: same samples; the all-units chip also fetches the
  // central-difference margin.
  EXPECT_EQ(all.r.samples, lean.r.samples);
  EXPECT_GT(all.chip->voxel_stepper().bytes_read, lean.chip->voxel_stepper().bytes_read);
  EXPECT_GT(all.chip->sample_stepper().pipes.depth(), lean.chip->sample_stepper().pipes.depth());
}

TEST(SequencerChip, TableThatDoesNotFitItsSramIsRefusedWithTheShortfall) {
  const Scene s = small_scene();  // a 4096-entry table
  try {
    Chip chip(s, ChipConfig::load("", {"tables.lut_large_entries=2048"}),
              pipelines::DatapathConfig{});
    FAIL() << "a 4096-entry table was accepted by a 2048-entry SRAM";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.code(), "BufferTooSmall") << m;
    EXPECT_NE(m.find("classification table 0 (4096 entries"), std::string::npos) << m;
    EXPECT_NE(m.find("short by 2048 words"), std::string::npos) << m;
  }
  // The reflectance maps of a larger datapath map.
  pipelines::DatapathConfig dp;
  dp.rmap_size = 64;
  try {
    Chip chip(s, ChipConfig{}, dp);
    FAIL() << "64x64 reflectance maps were accepted by 6144-entry SRAMs";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("diffuse reflectance map"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// --vcd: pipeline valid/stall and per-stage occupancy, the units' states, in the window only.
TEST(SequencerChip, VcdHasPipelineValidStallAndStagesInTheWindow) {
  const Scene s = small_scene({"shading.enabled=false"});
  // One accumulator bank per set, so the stall signal toggles.
  Chip chip(s, ChipConfig::load("", {"buffers.accumulator_banks=1"}), pipelines::DatapathConfig{});
  std::ostringstream os, mem;
  {
    VcdWriter w(os), m(mem);
    sequencer::VcdOptions vo;
    vo.writer = &w;
    vo.memory_writer = &m;
    vo.start = 2000;
    vo.end = 3000;
    chip.run(vo);
  }
  const std::string v = os.str();
  for (const char* sig : {"valid", "stall", "state", "outstanding"})
    EXPECT_NE(v.find(std::string(" ") + sig + " $end"), std::string::npos) << sig;
  EXPECT_NE(v.find("$scope module interpolation $end"), std::string::npos);
  EXPECT_NE(v.find("$scope module compositing $end"), std::string::npos);
  EXPECT_EQ(v.find("$scope module shading $end"), std::string::npos);  // unshaded: not built
  // Timestamps (ps) lie inside the window: frame cycles 2000..3000 at 4 ns, after the load.
  const Tick start_ps = chip.clock().time_of(chip.clock().cycle_at_or_after(chip.load().end_ps));
  std::istringstream in(v);
  std::string line;
  int stamps = 0, stall_changes = 0;
  std::string stall_code;
  Tick first = 0, last = 0;
  while (std::getline(in, line)) {
    if (line.rfind("$var", 0) == 0 && line.find(" stall $end") != std::string::npos &&
        stall_code.empty()) {
      std::istringstream f(line);
      std::string var, type, width;
      f >> var >> type >> width >> stall_code;
    }
    if (!line.empty() && line[0] == '#' && line != "#0") {  // #0: the initial values
      const Tick t = std::stoull(line.substr(1));
      if (stamps++ == 0) first = t;
      last = t;
    }
    if (!stall_code.empty() && line.size() == 1 + stall_code.size() && line.substr(1) == stall_code)
      ++stall_changes;
  }
  EXPECT_GT(stamps, 10);
  EXPECT_GE(first, start_ps + 2000 * 4000);
  EXPECT_LT(last, start_ps + 3000 * 4000);
  EXPECT_GT(stall_changes, 1);
  EXPECT_FALSE(mem.str().empty());
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// Which units a scene needs (SceneUnits::of), feature by feature; the chip takes them from
// its programming (SceneUnits::of the DatapathSetup), which must agree with the scene's.
TEST(SequencerChip, SceneUnitsFollowTheFeaturesTheSceneUses) {
  using U = SceneUnits;
  auto of = [](std::vector<std::string> o) {
    const Scene s = small_scene(o);
    const U u = U::of(s, false), p = U::of(sequencer::chip_setup(s, {}), false);
    EXPECT_EQ(
        std::tuple(u.gradients, u.magnitude, u.shading, u.opacity_correction, u.filters, u.tables),
        std::tuple(p.gradients, p.magnitude, p.shading, p.opacity_correction, p.filters, p.tables));
    return p;
  };
  const U shaded = of({});  // the default scene: shaded, front to back, one table
  EXPECT_TRUE(shaded.gradients && shaded.shading && shaded.opacity_correction);
  EXPECT_FALSE(shaded.magnitude || shaded.filters);
  EXPECT_EQ(shaded.tables, 1);
  const U plain = of({"shading.enabled=false"});
  EXPECT_FALSE(plain.gradients || plain.shading || plain.magnitude || plain.filters);
  EXPECT_TRUE(plain.opacity_correction);
  // A gradient-magnitude filter needs gradients and the magnitude, not shading.
  const U gm = of({"shading.enabled=false", "filters.gradient_magnitude=[0.1,1.0]"});
  EXPECT_TRUE(gm.gradients && gm.magnitude && gm.filters);
  EXPECT_FALSE(gm.shading);
  // An alpha filter needs the filter stage only.
  const U alpha = of({"shading.enabled=false", "filters.sample_alpha=[0.1,1.0]"});
  EXPECT_TRUE(alpha.filters);
  EXPECT_FALSE(alpha.gradients || alpha.magnitude);
  // Opacity modulation needs the magnitude (and so gradients).
  const U mod = of({"shading.enabled=false", "gradient_modulation.opacity=true"});
  EXPECT_TRUE(mod.gradients && mod.magnitude);
  // No opacity correction under MIP, MinIP, sum-and-count, or when switched off.
  for (const char* m : {"mip", "minip", "sum_and_count"})
    EXPECT_FALSE(of({std::string("blend.mode=") + m}).opacity_correction) << m;
  EXPECT_TRUE(of({"blend.mode=back_to_front"}).opacity_correction);
  EXPECT_FALSE(of({"opacity_correction.enabled=false"}).opacity_correction);
  // One classification table per field classified.
  const Scene multi =
      load_scene(std::filesystem::path(VPSIM_SOURCE_ROOT) / "testbench" / "regress_bittrue" /
                 "phantom_multifield_modulation" / "scene.yaml");
  EXPECT_EQ(U::of(multi, false).tables, multi.classification.leaves());
  EXPECT_GE(multi.classification.leaves(), 2);
  // units: all is every unit and all four tables.
  const U all = U::of(small_scene({"shading.enabled=false", "blend.mode=mip"}), true);
  EXPECT_TRUE(all.gradients && all.magnitude && all.shading && all.opacity_correction &&
              all.filters);
  EXPECT_EQ(all.tables, 4);
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// A volume that does not fit the board memory is refused naming the board's size.
TEST(SequencerChip, VolumeThatDoesNotFitTheBoardIsRefused) {
  const Scene s = default_scene({"volume.phantom.kind=sphere", "volume.phantom.size=[256,256,256]",
                                 "volume.phantom.bits=16", "camera.image=[400,400]"});
  // 8 channels of 4 MiB (1024 rows of 512 columns x 4 banks x 2 bytes): a 32 MiB board, the
  // volume alone is 32 MiB.
  try {
    Chip chip(s, ChipConfig::load("", {"memory.geometry.rows=1024", "memory.geometry.columns=512"}),
              pipelines::DatapathConfig{});
    FAIL() << "a 32 MiB volume was placed on a 32 MiB board beside its image buffers";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.code(), "TooLarge") << m;
    EXPECT_NE(m.find("256x256x256 voxels of 16 bits"), std::string::npos) << m;
    EXPECT_NE(m.find("board memory of 32.0 MiB (8 channels of 4.0 MiB)"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace vpsim

namespace vpsim {
namespace {

// What the chip cannot store or compute is refused naming the datapath parameter.
TEST(SequencerChip, DatapathsTheChipCannotHoldAreRefused) {
  const Scene s = small_scene();
  const Scene sum = small_scene({"blend.mode=sum_and_count", "shading.enabled=false"});
  struct Case {
    const Scene* scene;
    const char* param;
    const char* names;
  };
  for (const Case& c :
       {Case{&s, "exact_output=1", "exact_output"},
        Case{&s, "exact_classification=1", "exact_classification"},
        Case{&s, "exact_shading=1", "exact_shading"}, Case{&sum, "sum_bits=40", "sum_bits 40"}}) {
    pipelines::DatapathConfig dp;
    pipelines::set_datapath_param(dp, c.param);
    try {
      Chip chip(*c.scene, ChipConfig{}, dp);
      ADD_FAILURE() << c.param << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), "BadDatapath") << c.param;
      EXPECT_NE(std::string(e.what()).find(c.names), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace vpsim
