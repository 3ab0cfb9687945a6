// The render call: the context checked as scene text (check_scene), the view derived as every
// tier needs it (the host view setup's refusals: CantSubsample, SingularTransform, ...), then
// the tier's renderer, the entry points `vpsim render` calls (testbench/cli/render.cpp).
#include <fmt/format.h>

#include "sequencer/chip_config.h"
#include "sequencer/host/view_setup.h"
#include "sim/error.h"
#include "sim/host_time.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/vli/vli.h"
#include "testbench/vli/vli_internal.h"

namespace vpsim::vli {
namespace {

// The image, its depth and the written depth buffers (Image::depth_written: depth in [0, 1],
// code / (2^24 - 1) for the bit-true tiers); `codes` the bit-true tiers' written codes.
void copy_image(const Image& img, RenderOutput& out,
                const std::vector<uint32_t> (*codes)[2] = nullptr) {
  out.width = img.width;
  out.height = img.height;
  out.rgba.assign(img.rgba.begin(), img.rgba.end());
  out.depth.assign(img.depth.begin(), img.depth.end());
  for (int k = 0; k < 2; ++k) {
    out.depth_written[k].assign(img.depth_written[k].begin(), img.depth_written[k].end());
    out.depth_written_codes[k] = codes ? (*codes)[k] : std::vector<uint32_t>{};
  }
}

void functional_stats(const FunctionalStats& s, std::map<std::string, double>& m) {
  m["samples"] = double(s.samples);
  m["samples_skipped_ert"] = double(s.samples_skipped_ert);
  m["rays"] = double(s.rays);
  m["rays_terminated"] = double(s.rays_terminated);
  m["shaded"] = double(s.shaded);
  m["shaded_zero_gradient"] = double(s.shaded_zero_gradient);
  m["xy_multiplies"] = double(s.xy_multiplies);
  m["z_multiplies"] = double(s.z_multiplies);
  m["gradient_multiplies"] = double(s.gradient_multiplies);
  m["slices"] = double(s.slices);
}

pipelines::DatapathConfig datapath(const RenderOptions& o) {
  pipelines::DatapathConfig cfg;
  for (const std::string& d : o.datapath) pipelines::set_datapath_param(cfg, d);
  return cfg;
}

void render_checked(const Scene& scene, const RenderOptions& o, RenderOutput& out) {
  const bool bit_true = o.tier == Tier::Functional || o.tier == Tier::Cycle;
  if (!bit_true && !o.datapath.empty())
    fail("BadOption", "datapath parameters apply to the bit-true tiers (functional, cycle)");
  if (o.tier != Tier::Cycle && (!o.hw_config.empty() || !o.hw_overrides.empty()))
    fail("ModeUnavailable", "a hardware configuration applies to the cycle tier only (tier is {})",
         tier_name(o.tier));
  derive_view(scene);
  out.stats.clear();
  out.digest.clear();
  if (o.tier == Tier::Golden || o.tier == Tier::Raycast) {
    GoldenStats gs;
    const HostTimer timer;
    copy_image(o.tier == Tier::Raycast ? render_raycast(scene, &gs) : render_golden(scene, &gs),
               out);
    out.stats["host_cpu_seconds"] = timer.cpu();
    out.stats["samples"] = double(gs.samples);
    out.stats["samples_skipped_ert"] = double(gs.samples_skipped_ert);
    out.stats["rays"] = double(gs.rays);
    out.stats["rays_terminated"] = double(gs.rays_terminated);
    out.stats["slices"] = gs.slices;
    return;
  }
  const pipelines::DatapathConfig cfg = datapath(o);
  if (o.tier == Tier::Functional) {
    const HostTimer timer;
    const FunctionalResult res = render_functional(scene, cfg);
    out.stats["host_cpu_seconds"] = timer.cpu();
    copy_image(res.image, out, &res.depth_written);
    out.digest = digest_hex(res.digest);
    functional_stats(res.stats, out.stats);
    return;
  }
  CycleOptions co;
  co.quiet = true;
  co.progress = false;
  const sequencer::ChipConfig hw = sequencer::ChipConfig::load(o.hw_config, o.hw_overrides);
  const CycleRun r = run_cycle(scene, hw, co, cfg);
  copy_image(r.result.image, out, &r.result.depth_written);
  out.digest = digest_hex(r.result.digest);
  functional_stats(r.result.stats, out.stats);
  const sequencer::FrameReport& f = r.report;
  out.stats["host_cpu_seconds"] = r.cpu_seconds;
  out.stats["cycles"] = double(f.cycles);
  out.stats["frame_ps"] = double(f.frame_ps);
  out.stats["samples"] = double(f.samples);
  out.stats["samples_skipped_ert"] = double(f.skipped_ert);
  out.stats["samples_skipped_leap"] = double(f.skipped_leap);
  out.stats["rays_terminated"] = double(f.rays_terminated);
  out.stats["sections_ended"] = double(f.sections_ended);
  out.stats["bytes_read"] = double(f.bytes_read);
  out.stats["samples_per_cycle"] = f.samples_per_cycle;
  out.stats["ddr_utilisation"] = f.ddr_utilisation;
  out.stats["ddr_efficiency"] = f.ddr_efficiency;
  out.stats["row_hit_rate"] = f.row_hit_rate;
}

}  // namespace

const char* tier_name(Tier t) {
  switch (t) {
    case Tier::Golden:
      return "golden";
    case Tier::Raycast:
      return "raycast";
    case Tier::Functional:
      return "functional";
    case Tier::Cycle:
      return "cycle";
  }
  return "?";
}

Result parse_tier(const std::string& name, Tier& out) {
  for (Tier t : {Tier::Golden, Tier::Raycast, Tier::Functional, Tier::Cycle})
    if (name == tier_name(t)) {
      out = t;
      return {};
    }
  return fail_result("BadValue",
                     fmt::format("tier '{}' (golden, raycast, functional or cycle)", name));
}

Result render(const Volume& volume, const Context& context, const RenderOptions& options,
              RenderOutput& out, const RenderBuffers& buffers) {
  Scene scene;
  Result r = check_scene(volume, context, buffers, &scene);
  if (!r.ok()) return r;
  return guarded([&] { render_checked(scene, options, out); });
}

}  // namespace vpsim::vli
