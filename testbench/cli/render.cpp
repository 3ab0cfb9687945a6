// `vpsim render` and the default run: load a scene, render it in the chosen tier, write the
// EXR (with metadata) and the PNG preview, print a summary and the end-of-run line.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "sequencer/host/view_setup.h"
#include "sim/error.h"
#include "sim/host_time.h"
#include "testbench/cli/board.h"
#include "testbench/cli/commands.h"
#include "testbench/cli/render_geometry.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/image_io/image_io.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace fs = std::filesystem;

void add_render_options(CLI::App& cmd, RenderArgs& a, bool scene_required) {
  auto* s = cmd.add_option("scene", a.scene, "Scene file (YAML, see docs/scene.md)");
  if (scene_required) s->required();
  cmd.add_option("--mode,-m", a.mode,
                 "golden (shear-image order, double), raycast (full image order, double), "
                 "functional (bit-true), cycle (cycle-accurate)")
      ->check(CLI::IsMember({"golden", "raycast", "functional", "cycle"}))
      ->default_val("golden");
  cmd.add_option("-o,--output", a.output, "Output EXR (default <scene name>-<mode>.exr)");
  cmd.add_option("-c,--hw-config", a.hw_config, "Hardware configuration (YAML; cycle mode)");
  cmd.add_option("-p,--param", a.overrides, "Scene override key.path=value (repeatable)");
  cmd.add_flag("--no-png", a.no_png, "Do not write the PNG preview");
  cmd.add_flag("-q,--quiet", a.quiet, "Print only the end-of-run line");
  cmd.add_option("--reference", a.reference,
                 "functional/cycle: compare with a golden render and print the error report")
      ->check(CLI::IsMember({"golden"}));
  cmd.add_option("-d,--datapath", a.datapath,
                 "functional/cycle: datapath parameter name=value (repeatable, docs/datapath.md)");
  cmd.add_flag("--attribution", a.attribution,
               "with --reference: per-stage error attribution (one re-render per stage)");
  cmd.add_option("--error-image", a.error_image,
                 "with --reference: error image (default <output>-error.png)");
  cmd.add_option("--threads", a.threads,
                 "golden, raycast, functional: threads drawing bands of image rows (default: "
                 "all cores; the image is the same for any count)");
  cmd.add_flag("--no-skip", a.no_skip,
               "functional: compute every sample (no empty-space skipping; the image is the "
               "same)");
  add_cycle_options(cmd, a.cycle);  // --stats, --vcd, --vcd-window, --mem-trace, --hw
}

namespace {

// Metadata every tier records, then the EXR and (unless --no-png) the PNG beside it.
void write_outputs(Image& img, const Scene& scene, const RenderArgs& a, uint64_t samples,
                   double secs, const fs::path& exr) {
  img.metadata["vpsim.scene"] = scene.source;
  img.metadata["vpsim.scene_hash"] = scene.hash;
  img.metadata["vpsim.mode"] = a.mode;
  img.metadata["vpsim.samples"] = std::to_string(samples);
  img.metadata["vpsim.host_seconds"] = fmt::format("{:.6f}", secs);
  write_exr(img, exr);
  fs::path png = exr;
  png.replace_extension(".png");
  if (!a.no_png) write_png(img, png);
  if (!a.quiet) fmt::print("wrote {}{}\n", exr.string(), a.no_png ? "" : " and " + png.string());
}

// End-of-run line (ARCHITECTURE §6): the render's host time (setup and volume load
// excluded), wall and CPU; the rate is per CPU second (the machine may be shared). Untimed
// tiers have no simulated cycles.
// The CPU time is that of every thread (threads: how many drew the image).
void print_end_of_run(const std::string& cycles, uint64_t samples, double secs, double cpu,
                      int threads = 1) {
  const double rate = cpu > 0 ? samples / cpu : 0.0;
  fmt::print(
      "vpsim: cycles {}, samples {}, host {:.3f} s ({:.3f} s CPU), {:.3g} samples per CPU "
      "second, {:.3g}x slower than silicon (1e9 samples/s), {} thread{}\n",
      cycles, samples, secs, cpu, rate, rate > 0 ? 1e9 / rate : 0.0, threads,
      threads == 1 ? "" : "s");
}

// --threads: at least 1; not given: every core the machine has.
int thread_count(const RenderArgs& a) {
  if (!a.threads) return std::max(1u, std::thread::hardware_concurrency());
  if (*a.threads < 1)
    fail("BadThreads", "--threads {}: the thread count must be at least 1", *a.threads);
  return *a.threads;
}

void print_error(const char* what, const ErrorStats& e) {
  fmt::print(
      "{}: MAE {:.4f} LSB, RMSE {:.4f} LSB, PSNR {:.2f} dB, max |d| {:.3f} LSB at ({}, {}) "
      "channel {}\n",
      what, e.mae, e.rmse, e.psnr, e.max_lsb, e.max_x, e.max_y, "RGBA"[e.max_channel]);
}

// A bit-true render that lit samples with a zero gradient says what that means next to the
// golden (docs/datapath.md, "Zero and tiny gradients").
void note_zero_gradients(const Scene& scene, uint64_t n) {
  if (n == 0) return;
  fmt::print(
      "note: {} shaded samples have a zero gradient and are lit by the emissive term only; the "
      "golden gives any non-zero gradient its full direction, so near flat regions pixels can "
      "differ from it by tens of LSB.{}\n",
      n,
      scene.gradient_modulation.diffuse && scene.gradient_modulation.specular
          ? ""
          : " Modulating diffuse and specular by the gradient magnitude (gradient_modulation, "
            "docs/scene.md) makes the shading continuous there.");
}

// --reference golden for the bit-true tiers: error report, error image, attribution.
void report_against_golden(const Scene& scene, const RenderArgs& a,
                           const pipelines::DatapathConfig& cfg, const FunctionalResult& res,
                           const fs::path& exr) {
  const Image& img = res.image;
  if (a.reference != "golden") {
    if (a.attribution) fail("BadOption", "--attribution needs --reference golden");
    return;
  }
  GoldenStats gs;
  const Image ref = render_golden(scene, &gs);
  Image err;
  const bool sum = scene.blend.mode == BlendMode::SumAndCount;
  const ErrorStats e = compare_images(img, ref, cfg.output_bits, sum, &err);
  fs::path ep = a.error_image;
  if (ep.empty()) ep = fs::path(exr).replace_extension("").string() + "-error.png";
  write_png(err, ep);
  print_error("error vs golden", e);
  note_zero_gradients(scene, res.stats.shaded_zero_gradient);
  fmt::print("wrote error image {} (|d| x16)\n", ep.string());
  if (!a.attribution) return;
  fmt::print("per-stage attribution (each stage alone in its exact form):\n");
  fmt::print("  {:<15} {:>10} {:>10} {:>8}  {}\n", "stage", "RMSE", "max LSB", "share",
             "exact form");
  for (const StageShare& s : attribute_error(scene, cfg, ref, e))
    fmt::print("  {:<15} {:>10.4f} {:>10.3f} {:>7.1f}%  {}\n", s.stage, s.error.rmse,
               s.error.max_lsb, 100.0 * s.share, s.description);
}

pipelines::DatapathConfig datapath_config(const RenderArgs& a) {
  pipelines::DatapathConfig cfg;
  for (const std::string& d : a.datapath) pipelines::set_datapath_param(cfg, d);
  return cfg;
}

int render_functional_mode(const Scene& scene, const RenderArgs& a, const fs::path& exr) {
  const pipelines::DatapathConfig cfg = datapath_config(a);
  if (!a.quiet) fmt::print("datapath: {}\n", cfg.describe());
  FunctionalOptions opt;
  opt.threads = thread_count(a);
  opt.skip_empty = !a.no_skip;
  const HostTimer timer;
  FunctionalResult res = render_functional(scene, cfg, opt);
  const double cpu = timer.cpu();
  const double secs = timer.wall();
  res.image.metadata["vpsim.digest"] = digest_hex(res.digest);
  if (!a.quiet) {
    const FunctionalStats& st = res.stats;
    fmt::print(
        "rendered {}x{} in mode functional: {} samples ({} skipped by early "
        "termination), {} shaded\n",
        res.image.width, res.image.height, st.samples, st.samples_skipped_ert, st.shaded);
    fmt::print(
        "computed in full: {} samples; skipped by empty blocks: {}; alpha 0 from the key "
        "channel alone: {}{}\n",
        st.samples_computed, st.samples_skipped_empty,
        st.samples - st.samples_computed - st.samples_skipped_empty,
        a.no_skip ? " (--no-skip)" : "");
    fmt::print("digest {}\n", digest_hex(res.digest));
    fmt::print(
        "functional host time {:.3f} s wall, {:.3f} s CPU ({:.3g} samples per CPU "
        "second)\n",
        secs, cpu, cpu > 0 ? res.stats.samples / cpu : 0.0);
  }
  write_outputs(res.image, scene, a, res.stats.samples, secs, exr);
  report_against_golden(scene, a, cfg, res, exr);
  print_end_of_run(fmt::format("n/a ({} is untimed)", a.mode), res.stats.samples, secs, cpu,
                   opt.threads);
  return 0;
}

// The chip computes the image from the data in its memories and the host reads it back from
// board memory; it is bit-identical to --mode functional (cycle_image_identity_test).
// The frame on a prototype board over USB, compared with the functional tier.
int render_board_mode(const Scene& scene, const RenderArgs& a, const pipelines::DatapathConfig& cfg,
                      const sequencer::ChipConfig& hw, const fs::path& exr) {
  const HostTimer timer;
  BoardFrame b = run_board_frame(scene, a, cfg, hw);
  const double secs = timer.wall();
  FunctionalResult& res = b.board;
  res.image.metadata["vpsim.digest"] = digest_hex(res.digest);
  if (!a.cycle.stats_json.empty()) {
    std::ofstream os(a.cycle.stats_json);
    os << b.counters_json << "\n";
    if (!os) fail("CantWrite", "--stats {}: cannot write", a.cycle.stats_json);
  }
  write_outputs(res.image, scene, a, res.stats.samples, secs, exr);
  fmt::print("board {}: digest {}, functional tier {}\n", b.name, digest_hex(res.digest),
             digest_hex(b.reference.digest));
  if (res.digest != b.reference.digest)
    fail("BoardMismatch",
         "the image read back from {} differs from the functional tier's ({} vs {})", b.name,
         digest_hex(res.digest), digest_hex(b.reference.digest));
  return 0;
}

int render_cycle_mode(const Scene& scene, const RenderArgs& a, const fs::path& exr) {
  const pipelines::DatapathConfig cfg = datapath_config(a);
  if (!a.quiet) fmt::print("datapath: {}\n", cfg.describe());
  CycleOptions o = a.cycle;
  o.hw_config = a.hw_config;
  o.quiet = a.quiet;
  const sequencer::ChipConfig hw = sequencer::ChipConfig::load(o.hw_config, o.hw_overrides);
  if (!a.board.empty()) return render_board_mode(scene, a, cfg, hw, exr);
  CycleRun r = run_cycle_render(scene, hw, o, cfg);
  FunctionalResult& res = r.result;
  res.image.metadata["vpsim.digest"] = digest_hex(res.digest);
  res.image.metadata["vpsim.cycles"] = std::to_string(r.report.cycles);
  if (!a.quiet) fmt::print("digest {}\n", digest_hex(res.digest));
  write_outputs(res.image, scene, a, r.report.samples, r.seconds, exr);
  report_against_golden(scene, a, cfg, res, exr);
  print_end_of_run(std::to_string(r.report.cycles), r.report.samples, r.seconds, r.cpu_seconds);
  return 0;
}

// The host memory this render needs beyond what the scene's estimate already counted (the
// volume's words and two output images, docs/scene.md), by tier, from the view: refused with
// TooLarge naming every part before any of it is allocated. Per pixel: the golden's ray state
// (sizeof(Pixel) = 48 B), the bit-true tiers' accumulators (56 B) and output codes (5 x 8 B);
// the cycle tier's board memory holds the volume in its word size and the image buffer (16 B
// per pixel, the widest pixel format) and, in the ray-accumulator and z-slice SRAMs, a few
// sections' worth (counted in the image term). Per voxel slice (N_x_v x N_y_v): the golden's
// three slices of 8 doubles, the functional tier's three slices of 7 words of 4 B plus four
// planes of 2 x 2 B. A --reference golden run adds the golden's. Traces (--vcd, --mem-trace)
// stream to their files and take no host memory.
void check_render_memory(const Scene& scene, const ViewSetup& view, const RenderArgs& a) {
  const Volume& v = *scene.volume;
  const double pixels = double(scene.camera.width) * double(scene.camera.height);
  const double slice = double(view.permuted_dims[0]) * double(view.permuted_dims[1]);
  const double voxels = double(v.voxel_count());
  const double golden = 48.0 * pixels + (a.mode == "raycast" ? 0.0 : 3.0 * 8.0 * 8.0 * slice);
  const double bittrue = (56.0 + 40.0) * pixels + (3.0 * 7.0 * 4.0 + 4.0 * 4.0) * slice;
  double tier = 0.0;
  std::string parts;
  if (a.mode == "golden" || a.mode == "raycast") {
    tier = golden;
    parts = fmt::format("{} ray state and slices {:.0f}", a.mode, golden);
  } else {
    const double board = a.mode == "cycle" ? voxels * (v.word_bits / 8.0) + 16.0 * pixels : 0.0;
    const double ref = a.reference == "golden" ? golden : 0.0;
    tier = bittrue + board + ref;
    parts = fmt::format("bit-true accumulators, codes and slices {:.0f}", bittrue);
    if (board > 0) parts += fmt::format(", board memory (volume and image buffer) {:.0f}", board);
    if (ref > 0) parts += fmt::format(", the golden reference {:.0f}", ref);
  }
  const double scene_part = scene_memory_estimate(voxels, pixels);
  const double total = scene_part + tier;
  const double limit = scene_memory_limit();
  if (total > limit)
    fail("TooLarge",
         "{}: --mode {} needs about {:.0f} bytes ({:.3g} GB: volume and images {:.0f}, {}), more "
         "than the host's memory limit of {:.0f} bytes (--max-memory; docs/scene.md, Ranges)",
         scene.source, a.mode, total, total * 1e-9, scene_part, parts, limit);
}

int render_scene(const Scene& scene, const RenderArgs& a, const fs::path& exr) {
  const bool bit_true = a.mode == "functional" || a.mode == "cycle";
  if (!bit_true && (!a.reference.empty() || !a.datapath.empty() || a.attribution))
    fail("BadOption",
         "--reference, --datapath and --attribution apply to the bit-true modes "
         "(functional, cycle)");
  if (a.mode != "cycle") {
    const CycleOptions& c = a.cycle;
    const char* opt = !a.hw_config.empty()      ? "-c"
                      : !c.hw_overrides.empty() ? "--hw"
                      : !c.stats_json.empty()   ? "--stats"
                      : !c.vcd.empty()          ? "--vcd"
                      : !c.vcd_window.empty()   ? "--vcd-window"
                      : !c.mem_trace.empty()    ? "--mem-trace"
                      : c.mem_trace_map != "physical"   ? "--mem-trace-map"
                      : c.mem_trace_format != "dramsim3" ? "--mem-trace-format"
                      : !c.record.empty()       ? "--record"
                      : !a.board.empty()        ? "--board"
                                                : nullptr;
    if (opt)
      fail("ModeUnavailable", "{}: this option applies to --mode cycle only (mode is {})", opt,
           a.mode);
  } else if (a.threads) {
    fail("ModeUnavailable", "--threads applies to --mode golden, raycast and functional");
  }
  if (a.no_skip && a.mode != "functional")
    fail("ModeUnavailable", "--no-skip applies to --mode functional only (mode is {})", a.mode);
  // Every tier renders only views the chip accepts (the host view setup refuses the rest:
  // CantSubsample, SingularTransform, ...), so all tiers can be compared on the same scenes.
  const ViewSetup view = derive_view(scene);
  if (!a.quiet) {
    fmt::print("{}\n", describe_scene(scene));
    // In the image plane: the pixel's footprint perpendicular to the ray; per axis: the
    // largest voxel step of a pixel step in the sheared slice, which the chip limits to 2
    // (docs/view-setup.md, "Voxels per pixel").
    fmt::print(
        "view: z_v = voxel {}{}, {} slices, {:.4g} voxels per pixel in the image plane "
        "({:.4g} per pixel step along x_v/y_v, at most 2), sample spacing {:.4g}\n",
        "xyz"[view.axis[2]], view.flip[2] ? " (flipped)" : "", view.last_slice,
        view.voxels_per_pixel_image, view.voxels_per_pixel, view.sample_spacing_object);
  }
  check_render_memory(scene, view, a);
  if (scene.geometry.any()) {  // embedded polygons: several passes (docs/geometry.md)
    GeometryRun g = render_with_geometry(scene, a, a.mode == "cycle" ? 1 : thread_count(a));
    if (g.cycles) g.image.metadata["vpsim.cycles"] = std::to_string(*g.cycles);
    write_outputs(g.image, scene, a, g.samples, g.seconds, exr);
    print_end_of_run(
        g.cycles ? std::to_string(*g.cycles) : fmt::format("n/a ({} is untimed)", a.mode),
        g.samples, g.seconds, g.cpu, g.threads);
    return 0;
  }
  if (a.mode == "functional") return render_functional_mode(scene, a, exr);
  if (a.mode == "cycle") return render_cycle_mode(scene, a, exr);

  GoldenStats stats;
  const int threads = thread_count(a);
  const HostTimer timer;
  Image img = a.mode == "raycast" ? render_raycast(scene, &stats, threads)
                                  : render_golden(scene, &stats, threads);
  const double secs = timer.wall(), cpu = timer.cpu();
  if (!a.quiet)
    fmt::print("rendered {}x{} in mode {}: {} samples ({} skipped by early termination)\n",
               img.width, img.height, a.mode, stats.samples, stats.samples_skipped_ert);
  write_outputs(img, scene, a, stats.samples, secs, exr);
  print_end_of_run(fmt::format("n/a ({} is untimed)", a.mode), stats.samples, secs, cpu, threads);
  return 0;
}

fs::path default_output(const Scene& s, const RenderArgs& a) {
  if (!a.output.empty()) {
    // The PNG preview goes beside the EXR with the extension replaced, so -o must be an EXR.
    if (fs::path(a.output).extension() != ".exr")
      fail("BadOption",
           "-o {}: the output is an OpenEXR file and must end in .exr (the PNG "
           "preview is written beside it)",
           a.output);
    return a.output;
  }
  return fs::path(s.name + "-" + a.mode + ".exr");
}

}  // namespace

int run_render(const RenderArgs& a) {
  const Scene scene = load_scene(a.scene, a.overrides);
  return render_scene(scene, a, default_output(scene, a));
}

int run_replay(const RenderArgs& a) {
  CycleOptions o = a.cycle;
  o.hw_config = a.hw_config;
  o.quiet = a.quiet;
  const sequencer::ChipConfig hw = sequencer::ChipConfig::load(o.hw_config, o.hw_overrides);
  fs::path exr = a.output;
  if (exr.empty()) exr = fs::path(o.replay).stem().string() + "-replay.exr";
  if (exr.extension() != ".exr")
    fail("BadOption", "-o {}: the output is an OpenEXR file and must end in .exr", a.output);
  CycleRun r = replay_cycle_render(hw, o);
  FunctionalResult& res = r.result;
  Image& img = res.image;
  img.metadata["vpsim.digest"] = digest_hex(res.digest);
  img.metadata["vpsim.cycles"] = std::to_string(r.report.cycles);
  img.metadata["vpsim.stream"] = o.replay;
  img.metadata["vpsim.mode"] = "cycle";
  img.metadata["vpsim.samples"] = std::to_string(r.report.samples);
  img.metadata["vpsim.host_seconds"] = fmt::format("{:.6f}", r.seconds);
  if (!a.quiet) fmt::print("digest {}\n", digest_hex(res.digest));
  write_exr(img, exr);
  fs::path png = exr;
  png.replace_extension(".png");
  if (!a.no_png) write_png(img, png);
  if (!a.quiet) fmt::print("wrote {}{}\n", exr.string(), a.no_png ? "" : " and " + png.string());
  print_end_of_run(std::to_string(r.report.cycles), r.report.samples, r.seconds, r.cpu_seconds);
  return 0;
}

// The main job: the cycle-accurate chip on the embedded default scene, with its counter
// report, the error against the golden, the images and the counters as JSON.
int run_default() {
  RenderArgs a;
  a.mode = "cycle";
  a.reference = "golden";
  a.cycle.stats_json = "vpsim-default.stats.json";
  const Scene scene = default_scene();
  return render_scene(scene, a, fs::path("vpsim-default.exr"));
}

}  // namespace vpsim
