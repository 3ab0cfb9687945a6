// vpsim — command-line entry point.
//
//   vpsim                         the cycle-accurate chip on the embedded default scene:
//                                 counter report, error against the golden, and
//                                 vpsim-default.exr / .png / .stats.json in the working
//                                 directory
//   vpsim render SCENE.yaml ...   render a scene file
//   vpsim info FILE|DIR           describe a volume file or DICOM series
//   vpsim info --scene SCENE.yaml describe a scene's volume (file, raw or phantom)
//   vpsim compare A.exr B.exr     image difference report and error image
//   vpsim describe [--json]       every parameter and counter (the sweep/report schema)
//
// Exit status: 0 done (and --help), 1 compare above its tolerance, 2 every refusal, printed
// as one "vpsim: error [Code]: message" (command-line mistakes are [Usage]).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdint>
#include <cstdio>
#include <iostream>
#include <new>

#include "sim/error.h"
#include "sim/printable.h"
#include "testbench/cli/commands.h"
#include "testbench/membench/mem_bench.h"
#include "testbench/scene/scene_file.h"

namespace {

// Every refusal ends in one line of this form (messages may hold a deadlock report's lines)
// and exit status 2. Bytes from an input are never printed raw.
int refuse(const std::string& code, const std::string& message) {
  std::fflush(stdout);
  fmt::print(stderr, "vpsim: error [{}]: {}\n", code,
             vpsim::printable(message, 1 << 20, /*keep_lines=*/true));
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vpsim;
  CLI::App app{"vpsim: cycle- and bit-accurate simulator of the VolumePro 1000 (see README.md)"};
  app.require_subcommand(0, 1);
  // Accepted before or after the subcommand.
  app.fallthrough();
  std::string max_memory;
  app.add_option("--max-memory", max_memory,
                 "Host memory a scene's volume and images may take, e.g. 8G (K, M, G, T = "
                 "powers of 1024; default: half the physical memory); larger scenes are "
                 "refused (TooLarge) before anything is allocated");

  RenderArgs render_args;
  auto* render = app.add_subcommand("render", "Render a scene file");
  add_render_options(*render, render_args, /*scene_required=*/true);

  // vpsim replay STREAM: the chip built from the hardware configuration and the stream alone.
  RenderArgs replay_args;
  auto* replay = app.add_subcommand(
      "replay",
      "Replay a command stream recorded by render --mode cycle --record (docs/command-stream.md); "
      "the stream carries the volume, the tables and every register, so no scene is needed");
  replay->add_option("stream", replay_args.cycle.replay, "Stream file")->required();
  replay->add_option("-o,--output", replay_args.output,
                     "Output EXR (default <stream name>-replay.exr)");
  replay->add_option("-c,--hw-config", replay_args.hw_config, "Hardware configuration (YAML)");
  replay->add_option("--stats", replay_args.cycle.stats_json, "Write the frame's counters as JSON");
  replay->add_option("--vcd", replay_args.cycle.vcd,
                     "VCD trace of pipeline valid/stall and memory");
  replay->add_option("--mem-trace", replay_args.cycle.mem_trace,
                     "Memory-request trace of the frame (DRAMsim3 text format)");
  replay->add_option("--hw", replay_args.cycle.hw_overrides,
                     "Hardware parameter override key=value");
  replay->add_flag("--no-png", replay_args.no_png, "Do not write the PNG preview");
  replay->add_flag("-q,--quiet", replay_args.quiet, "Print only the end-of-run line");

  BoardArgs board_args;
  auto* board = app.add_subcommand("board", "The USB link to an FPGA prototype of the chip");
  board->require_subcommand(1, 1);
  auto* board_list = board->add_subcommand("list", "List the prototype boards attached (USB)");
  add_board_options(*board_list, board_args);
  // render --board usb[:BUS-PORT]: the frame on a prototype, compared with the functional tier.
  render->add_option("--board", render_args.board,
                     "cycle: stream the frame to a prototype board: usb or usb:BUS-PORT");
  add_board_options(*render, render_args.board_ids);

  InfoArgs info_args;
  auto* info = app.add_subcommand(
      "info", "Describe a volume file, a DICOM series folder, or the volume of a scene");
  info->add_option("path", info_args.path, "Volume file or DICOM directory");
  info->add_option("--scene", info_args.scene,
                   "Describe the volume of this scene file instead (volume.file, volume.raw or "
                   "volume.phantom) and the fields the scene reads");
  info->add_option("-p,--param", info_args.overrides,
                   "With --scene: scene override key.path=value (repeatable)");
  auto* float_bits = info->add_option("--float-bits", info_args.float_bits,
                                      "Width float volumes are quantised to (8..16)")
                         ->default_val(16);

  CompareArgs cmp_args;
  auto* compare = app.add_subcommand("compare", "Compare two EXR images");
  compare->add_option("a", cmp_args.a, "First image (EXR)")->required();
  compare->add_option("b", cmp_args.b, "Second image (EXR)")->required();
  compare
      ->add_option("--tolerance", cmp_args.tolerance,
                   "Largest acceptable max |delta| over RGBA (exit 1 above it)")
      ->default_val(0.0);
  compare
      ->add_option("--pixel-threshold", cmp_args.pixel_threshold,
                   "A pixel counts as differing when a channel differs by more than this")
      ->default_val(0.0);
  compare->add_option("--error-image", cmp_args.error_image,
                      "Where to write the error image (default: <a>-vs-<b>-error.png)");
  compare->add_option("--gain", cmp_args.gain, "Error-image gain (|delta| x gain)")
      ->default_val(0.0);

  DescribeArgs describe_args;
  auto* describe = app.add_subcommand(
      "describe",
      "Every hardware, datapath and scene parameter and every stats.json counter (schema for "
      "sweeps and reports)");
  describe->add_flag("--json", describe_args.json, "Print as JSON");
  describe->add_option("-c,--hw-config", describe_args.hw_config,
                       "Hardware configuration whose counters are listed (channels, pipelines)");
  describe->add_option("--hw", describe_args.hw_overrides, "Hardware override key=value");

  std::string mb_pattern = "seq", mb_config;
  MemBenchOptions mb_opt;
  auto* mem_bench =
      app.add_subcommand("mem-bench", "Drive the board memory alone: bandwidth, row hits, speed");
  mem_bench->add_option("--pattern", mb_pattern, "Traffic: seq | random | slices")
      ->check(CLI::IsMember({"seq", "random", "slices"}))
      ->default_val("seq");
  mem_bench->add_option("-c,--config", mb_config, "Hardware configuration YAML (memory: section)");
  mem_bench->add_option("-p,--param", mb_opt.overrides, "Override memory.key=value");
  mem_bench->add_option("--repeats", mb_opt.repeats, "Runs for the host-speed median (1..1000)")
      ->check(CLI::Range(1, 1000))
      ->default_val(5);
  mem_bench
      ->add_option("--requests", mb_opt.requests,
                   "Requests per run (0 = pattern default, at most 2^32)")
      ->check(CLI::Range(std::uint64_t{0}, std::uint64_t{1} << 32));
  mem_bench->add_option("--stats", mb_opt.stats_json, "Write the counters as JSON");
  mem_bench->add_option("--mem-trace", mb_opt.request_trace, "DRAMsim3-format request trace");
  mem_bench->add_option("--cmd-trace", mb_opt.command_trace, "DDR command trace");
  mem_bench->add_option("--vcd", mb_opt.vcd, "Waveforms of the memory channels");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help (and the like) print and exit 0; anything else is a usage error.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string help = "vpsim --help";
    for (const CLI::App* sub : app.get_subcommands())
      help = fmt::format("vpsim {} --help", sub->get_name());
    // A number CLI11 could not convert is often one too large for the option's type.
    const std::string why = dynamic_cast<const CLI::ConversionError*>(&e)
                                ? ": not a number of the option's type, or out of range for it"
                                : "";
    return refuse("Usage", fmt::format("{}{} (see {})", e.what(), why, help));
  }

  try {
    if (!max_memory.empty()) set_scene_memory_limit(parse_memory_size(max_memory, "--max-memory"));
    if (*render) return run_render(render_args);
    if (*replay) return run_replay(replay_args);
    if (*board) return run_board_list(board_args);
    if (*info) {
      info_args.float_bits_given = float_bits->count() > 0;
      return run_info(info_args);
    }
    if (*compare) return run_compare(cmp_args);
    if (*describe) return run_describe(describe_args);
    if (*mem_bench) return run_mem_bench(mb_pattern, mb_config, mb_opt);
    return run_default();
  } catch (const Error& e) {
    return refuse(e.code(), e.what());
  } catch (const std::bad_alloc&) {
    return refuse("OutOfMemory",
                  "the host could not allocate a buffer (a volume or image too large for this "
                  "machine's memory?)");
  } catch (const std::exception& e) {
    return refuse("Internal",
                  fmt::format("{} (an unexpected failure; please report it)", e.what()));
  } catch (...) {
    return refuse("Internal", "unknown exception (an unexpected failure; please report it)");
  }
}
