#include "sequencer/chip_config.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "sequencer/host/datapath_setup.h"
#include "sim/error.h"
#include "sim/params.h"

namespace vpsim::sequencer {

namespace {
// The whole of `v` as a decimal integer; -1 when it is not one (the callers' ranges are
// positive).
int whole_int(const std::string& v) {
  std::size_t end = 0;
  int n = -1;
  try {
    n = std::stoi(v, &end);
  } catch (const std::exception&) {
    end = 0;
  }
  return end == v.size() && !v.empty() ? n : -1;
}
}  // namespace

ChipConfig ChipConfig::from_params(const Params& p) {
  ChipConfig c;
  c.pipelines = p.get<int>("pipelines", 4, {"number of pipelines", "pipelines", 1, 64});
  c.core_mhz = p.get<double>("core_mhz", 250.0, {"core clock", "MHz", 1.0, 5000.0});
  auto section = [&](const char* key, const char* what) {
    const std::string v = p.get<std::string>(
        key, "auto",
        {fmt::format("section {} in rays, even, or auto (the largest that fits the buffers)", what),
         "rays"});
    if (v == "auto") return 0;
    const int n = whole_int(v);
    if (n < 2 || n > 4096 || n % 2)
      fail("BadParam",
           "{} = '{}': a section size is auto or an even number of rays in [2, 4096] (sections "
           "are whole 2x2 stamps)",
           key, v);
    return n;
  };
  c.section_width = section("section.width", "width (along x_s)");
  c.section_height = section("section.height", "height (along y_s)");
  c.voxel_slice_bytes = p.get<int>("buffers.voxel_slice_bytes", 160 * 1024,
                                   {"voxel slice buffer size", "bytes", 16, 1 << 30});
  c.slabs_ahead =
      p.get<int>("buffers.slabs_ahead", 3,
                 {"k: mini-block slabs fetched ahead (buffer holds k+1)", "slabs", 0, 64});
  c.zslice_entries = p.get<int>("buffers.zslice_entries", 20480,
                                {"z-interpolated slice buffer, both halves", "voxels", 2, 1 << 26});
  c.accumulator_rays = p.get<int>("buffers.accumulator_rays", 4096,
                                  {"rays per ray-accumulator set (two sets)", "rays", 4, 1 << 24});
  c.request_queue = p.get<int>("voxel_stepper.request_queue", 64,
                               {"outstanding voxel read bursts", "bursts", 1, 1 << 20});
  c.voxel_issue_per_cycle = p.get<int>("voxel_stepper.issue_per_cycle", 2,
                                       {"read bursts sent per core cycle", "bursts", 1, 64});
  c.zinterp_voxels_per_cycle =
      p.get<int>("zinterp.voxels_per_cycle", 16, {"z-interpolation throughput", "voxels", 1, 4096});
  c.pixel_issue_per_cycle = p.get<int>("pixel_writer.issue_per_cycle", 1,
                                       {"stamp writes sent per core cycle", "stamps", 1, 64});
  c.stepper_positions_per_cycle = p.get<int>(
      "sample_stepper.positions_per_cycle", 0,
      {"sample positions examined per cycle (terminated rays are skipped among them; 0 = 2 x "
       "pipelines)",
       "positions", 0, 4096});
  c.accumulator_banks =
      p.get<int>("buffers.accumulator_banks", 0,
                 {"SRAM banks per ray-accumulator set, one read and one write port each (0 = two "
                  "per pipeline)",
                  "banks", 0, 1024});
  c.voxel_slice_write_ports = p.get<int>(
      "buffers.voxel_slice_write_ports", 2,
      {"voxel slice buffer write ports (one arriving burst each per cycle)", "ports", 1, 64});
  c.voxel_slice_read_ports =
      p.get<int>("buffers.voxel_slice_read_ports", 8,
                 {"voxel slice buffer read ports (one word each per cycle, for the "
                  "z-interpolator)",
                  "ports", 1, 256});
  auto table = [&](const char* k, int d, const char* what) {
    return p.get<int>(std::string("tables.") + k, d, {what, "entries", 1, 1 << 24});
  };
  c.lut_large_entries =
      table("lut_large_entries", 4096, "classification table SRAM that may hold 4096 entries");
  c.lut_small_entries = table("lut_small_entries", 256, "each other classification table SRAM");
  c.lut_small_count = p.get<int>("tables.lut_small_count", 3,
                                 {"classification table SRAMs of the small size", "tables", 0, 3});
  c.opacity_entries = table("opacity_entries", 4096, "opacity-correction table SRAM");
  c.gm_entries = table("gm_entries", 256, "gradient-magnitude modulation table SRAM");
  c.rmap_entries = table("rmap_entries", 6144, "each reflectance cube map SRAM (6 faces)");
  auto lat = [&](const char* k, int d, const char* what) {
    return p.get<int>(std::string("latency.") + k, d, {what, "cycles", 1, 1000});
  };
  c.latency.gradient = lat("gradient", 4, "gradient estimation, correction and magnitude");
  c.latency.interpolation = lat("interpolation", 3, "bilinear interpolation");
  c.latency.classification = lat("classification", 1, "lookup tables and combining units");
  c.latency.opacity_correction = lat("opacity_correction", 1, "opacity-correction table");
  c.latency.shading = lat("shading", 6, "illumination");
  c.latency.filters = lat("filters", 1, "sample filters");
  c.latency.compositing = lat("compositing", 3, "compositing");
  const std::string units = p.choice(
      "units", "needed", {"needed", "all"},
      {"needed: build only the units the scene uses; all: build every unit (for measuring the "
       "difference)"});
  c.all_units = units == "all";
  c.deadlock_limit = p.get<unsigned long long>(
      "deadlock_limit", 200000,
      {"driver steps without progress before the deadlock report", "steps", 10, 1e12});
  c.epoch_cycles = p.get<unsigned long long>(
      "stats.epoch_cycles", 10000,
      {"epoch counters (bytes per channel, samples) in stats.json every this many core cycles; "
       "0 = none",
       "cycles", 0, 1e12});
  c.timed_load = p.get<bool>("host.timed_load", true,
                             {"simulate the volume load through the DDR model (not in the frame)"});
  c.skip_inert =
      p.choice("sim.inert_samples", "skip", {"skip", "compute"},
               {"simulation speed only: skip the arithmetic of samples whose alpha 0 leaves "
                "their ray unchanged (skip), or compute every stage (compute); images, cycles "
                "and counters are the same"}) == "skip";
  const std::string leap = p.get<std::string>(
      "space_leaping.block", "off",
      {"content-based space leaping: edge of the bitmap's blocks in cells, a power of two in "
       "[2, 64], or off (the VP1000 has no such unit)",
       "cells"});
  if (leap != "off") {
    const int b = whole_int(leap);
    if (b < 2 || b > 64 || (b & (b - 1)) != 0)
      fail("BadParam",
           "space_leaping.block = '{}': the block edge is off or a power of two in [2, 64] cells "
           "(2, 4, 8, 16, 32, 64)",
           leap);
    c.space_leaping_block = b;
  }
  c.memory = memory::MemoryConfig::from_params(p.scope("memory"));
  if (c.deadlock_limit < c.min_deadlock_limit())
    fail("BadParam",
         "deadlock_limit = {} is below {} steps, the longest stretch a healthy frame of this "
         "configuration can go without progress (docs/cycle-model.md, Deadlock limit)",
         c.deadlock_limit, c.min_deadlock_limit());
  return c;
}

std::uint64_t ChipConfig::min_deadlock_limit() const {
  // Memory clocks between two served requests while requests are queued: a row miss that
  // cannot finish before a refresh is due, then the refresh chain (each at most the refresh
  // bound of docs/memory.md), then the read data's CAS latency and burst.
  const memory::DdrPart& d = memory.part;
  const int bound = memory::min_refresh_interval(d, memory.burst_length);
  const double mem_clocks = 2.0 * bound + (d.cl_half + 1) / 2 + memory.burst_length / 2;
  // Core cycles of the longest chain after data arrives: every pipeline stage, plus one cycle
  // per hand-off between the voxel stepper, z-interpolator, sample stepper and pixel writer
  // and the slice-buffer swap (8).
  const StageLatency& l = latency;
  const double core_cycles = l.gradient + l.interpolation + l.classification +
                             l.opacity_correction + l.shading + l.filters + l.compositing + 8;
  const double core_ps = 1e6 / core_mhz;
  const double window = mem_clocks * double(d.tck_ps) + core_cycles * core_ps;
  // A driver step is an edge of either domain; at most this many fall in the window.
  return static_cast<std::uint64_t>(std::ceil(window / core_ps) +
                                    std::ceil(window / double(d.tck_ps)) + 2);
}

ChipConfig ChipConfig::load(const std::string& path, const std::vector<std::string>& overrides) {
  Params p = path.empty() ? Params() : Params::from_yaml_file(path);
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      fail("BadParam", "hardware override '{}' is not of the form key=value", o);
    p.set(o.substr(0, eq), o.substr(eq + 1), "--hw " + o);
  }
  ChipConfig c = from_params(p);
  p.check_all_used();
  return c;
}

SceneUnits SceneUnits::of(const Scene& s, bool all) {
  SceneUnits u;
  u.magnitude = all || s.gradient_modulation.any() || s.filters.gradient_magnitude.enabled;
  u.gradients = u.magnitude || all || s.shading.enabled || s.filters.face != FaceFilter::Off;
  u.shading = all || s.shading.enabled;
  u.opacity_correction =
      all || (s.opacity_correction.enabled &&
              (s.blend.mode == BlendMode::FrontToBack || s.blend.mode == BlendMode::BackToFront));
  u.filters = all || s.filters.any();
  u.tables = all ? 4 : s.classification.leaves();
  return u;
}

SceneUnits SceneUnits::of(const DatapathSetup& s, bool all) {
  SceneUnits u;
  u.magnitude = all || s.need_magnitude;
  u.gradients = u.magnitude || all || s.shade || s.filters.face != FaceFilter::Off;
  u.shading = all || s.shade;
  u.opacity_correction = all || s.correct;
  u.filters = all || s.filters.any;
  u.tables = all ? 4 : s.leaves;
  return u;
}

rtl::Sram ChipConfig::voxel_slice_sram() const {
  return rtl::Sram("voxel slice buffer", std::uint64_t(voxel_slice_bytes) / 16, 16,
                   voxel_slice_read_ports, voxel_slice_write_ports);
}

rtl::Sram ChipConfig::zslice_sram() const {
  // The z-interpolator writes voxels_per_cycle voxels a cycle; each pipeline reads the 2x2
  // neighbourhood of its sample (four banks by x and y parity, one read port per pipeline).
  return rtl::Sram("z-slice buffer", std::uint64_t(zslice_entries), 8, 4 * pipelines,
                   zinterp_voxels_per_cycle);
}

rtl::Sram ChipConfig::accumulator_sram() const {
  return rtl::Sram("ray accumulators", 2 * std::uint64_t(accumulator_rays), 8, 2 * banks(),
                   2 * banks());
}

rtl::Sram ChipConfig::bitmap_sram() const {
  return rtl::Sram("termination bitmap", 2 * std::uint64_t(accumulator_rays), 1, pipelines,
                   pipelines);
}

rtl::Sram ChipConfig::leap_sram(std::uint64_t bits) const {
  return rtl::Sram("space-leaping bitmap", std::max<std::uint64_t>(1, (bits + 31) / 32), 4, 1, 1);
}

std::vector<pipelines::StageSpec> ChipConfig::stages(const SceneUnits& u) const {
  std::vector<pipelines::StageSpec> st;
  st.push_back({"interpolation", latency.interpolation});
  if (u.gradients) st.push_back({"gradient", latency.gradient});
  st.push_back({"classification", latency.classification});
  if (u.opacity_correction) st.push_back({"opacity_correction", latency.opacity_correction});
  if (u.filters) st.push_back({"filters", latency.filters});
  if (u.shading) st.push_back({"shading", latency.shading});
  st.push_back({"compositing", latency.compositing});
  return st;
}

std::string ChipConfig::describe() const {
  const std::string sections =
      section_width == 0 && section_height == 0
          ? std::string("auto")
          : fmt::format("{}x{}", section_width ? std::to_string(section_width) : "auto",
                        section_height ? std::to_string(section_height) : "auto");
  return fmt::format(
      "{} pipelines at {:g} MHz; sections {}; voxel slice buffer {} B (k={}), z-slice {} "
      "voxels, accumulators 2x{} rays in {} banks; units {}; memory {} x {} ({}, {}, {})",
      pipelines, core_mhz, sections, voxel_slice_bytes, slabs_ahead, zslice_entries,
      accumulator_rays, banks(), all_units ? "all" : "needed", memory.channels, memory.part.name,
      memory.controller.scheduler, memory.controller.row_policy, memory.address_map) +
         (space_leaping_block ? fmt::format("; space leaping {}^3 blocks", space_leaping_block)
                              : std::string());
}

}  // namespace vpsim::sequencer
