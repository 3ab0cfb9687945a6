#include "testbench/cli/render_geometry.h"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "sim/error.h"
#include "sim/host_time.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/geometry/geometry.h"
#include "testbench/golden/golden.h"

namespace vpsim {

GeometryRun render_with_geometry(const Scene& scene, const RenderArgs& a, int threads) {
  const CycleOptions& c = a.cycle;
  const char* opt = !c.vcd.empty()         ? "--vcd"
                    : !c.mem_trace.empty() ? "--mem-trace"
                    : !c.record.empty()    ? "--record"
                    : !a.board.empty()     ? "--board"
                    : !a.reference.empty() ? "--reference"
                    : a.attribution        ? "--attribution"
                                           : nullptr;
  if (opt)
    fail("BadOption",
         "{}: not with embedded geometry, whose image is several passes (docs/geometry.md)", opt);
  const HostTimer raster_timer;
  const geometry::Layers layers = geometry::scene_layers(scene);
  if (!a.quiet) {
    fmt::print(
        "geometry: {} opaque fragments, {} translucent layer(s) ({} fragments), {} pass(es); "
        "rasterised in {:.3f} s CPU{}\n",
        layers.opaque.fragments, layers.translucent.size(),
        [&] {
          std::size_t n = 0;
          for (const auto& l : layers.translucent) n += l.fragments;
          return n;
        }(),
        geometry::pass_count(layers), raster_timer.cpu(),
        layers.fragments_beyond
            ? fmt::format("; {} pixels have translucent fragments beyond max_layers = {}, not "
                          "rendered",
                          layers.fragments_beyond, scene.geometry.max_layers)
            : "");
  }
  pipelines::DatapathConfig cfg;
  for (const std::string& d : a.datapath) pipelines::set_datapath_param(cfg, d);
  std::optional<sequencer::ChipConfig> hw;
  CycleOptions o = a.cycle;
  o.hw_config = a.hw_config;
  o.quiet = true;
  o.stats_json.clear();
  if (a.mode == "cycle") hw = sequencer::ChipConfig::load(o.hw_config, o.hw_overrides);
  nlohmann::json passes = nlohmann::json::array();
  const geometry::RenderPass render = [&](const Scene& s, int) {
    geometry::PassRender r;
    if (a.mode == "golden" || a.mode == "raycast") {
      GoldenStats st;
      r.image =
          a.mode == "raycast" ? render_raycast(s, &st, threads) : render_golden(s, &st, threads);
      r.samples = st.samples;
    } else if (a.mode == "functional") {
      FunctionalOptions fo;
      fo.threads = threads;
      fo.skip_empty = !a.no_skip;
      FunctionalResult res = render_functional(s, cfg, fo);
      r.image = std::move(res.image);
      r.samples = res.stats.samples;
      r.digest = digest_hex(res.digest);
    } else {
      CycleRun run = run_cycle(s, *hw, o, cfg);
      r.image = std::move(run.result.image);
      r.samples = run.report.samples;
      r.cycles = run.report.cycles;
      r.digest = digest_hex(run.result.digest);
    }
    return r;
  };
  GeometryRun out;
  out.threads = a.mode == "cycle" ? 1 : threads;
  const HostTimer timer;
  geometry::MultiPassResult mp = geometry::render_passes(scene, layers, render);
  out.cpu = timer.cpu();
  out.seconds = timer.wall();
  for (std::size_t k = 0; k < mp.passes.size(); ++k) {
    const geometry::PassStats& p = mp.passes[k];
    if (!a.quiet)
      fmt::print("pass {}: {}: {} samples{}{}, {} fragments behind\n", k + 1, p.bounds, p.samples,
                 p.cycles ? fmt::format(", {} cycles", *p.cycles) : "",
                 p.digest.empty() ? "" : ", digest " + p.digest, p.fragments);
    nlohmann::json j = {{"bounds", p.bounds}, {"samples", p.samples}, {"fragments", p.fragments}};
    if (p.cycles) j["cycles"] = *p.cycles;
    if (!p.digest.empty()) j["digest"] = p.digest;
    passes.push_back(j);
  }
  if (!a.quiet)
    fmt::print("passes total: {} samples{}\n", mp.samples,
               mp.cycles ? fmt::format(", {} cycles", *mp.cycles) : "");
  if (!a.cycle.stats_json.empty()) {
    nlohmann::json total = {{"samples", mp.samples}, {"passes", mp.passes.size()}};
    if (mp.cycles) total["cycles"] = *mp.cycles;
    std::ofstream os(a.cycle.stats_json);
    os << nlohmann::json{{"geometry", {{"passes", passes}, {"total", total}}}}.dump(2) << "\n";
    if (!os) fail("CantWrite", "--stats {}: cannot write", a.cycle.stats_json);
  }
  out.image = std::move(mp.image);
  out.samples = mp.samples;
  out.cycles = mp.cycles;
  return out;
}

}  // namespace vpsim
