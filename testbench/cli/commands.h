// The vpsim subcommands. Each returns the process exit code; errors are thrown as vpsim::Error.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "testbench/cycle/cycle_options.h"

namespace vpsim {

// The USB prototype's ids (testbench/board): --vid, --pid.
struct BoardArgs {
  std::string vid = "0x1209", pid = "0x0001";  // hex; checked when used (BadOption)
};
void add_board_options(CLI::App& cmd, BoardArgs& b);
int run_board_list(const BoardArgs& b);

struct RenderArgs {
  std::string scene;                   // scene file; empty = embedded default scene
  std::string mode = "golden";         // golden | raycast | functional | cycle
  std::string output;                  // EXR path; empty = <scene name>-<mode>.exr
  std::string hw_config;               // -c HW.yaml (cycle mode)
  std::vector<std::string> overrides;  // -p key=value
  bool no_png = false;
  bool quiet = false;
  // Bit-true tiers (functional, cycle):
  std::vector<std::string> datapath;  // -d name=value (docs/datapath.md)
  std::string reference;              // --reference golden: error report against the golden
  bool attribution = false;           // --attribution: per-stage error attribution
  std::string error_image;            // --error-image (default <output>-error.png)
  // golden, raycast, functional: --threads (not given: all cores); functional: --no-skip
  // turns empty-space skipping off (the image is the same; for checking that).
  std::optional<int> threads;
  bool no_skip = false;
  // Cycle tier: --stats, --vcd, --vcd-window, --mem-trace, --hw (hw_config and quiet are
  // copied from the fields above when the run starts).
  CycleOptions cycle;
  std::string board;  // --board usb[:BUS-PORT] (cycle mode)
  BoardArgs board_ids;
};
void add_render_options(CLI::App& cmd, RenderArgs& args, bool scene_required);
int run_render(const RenderArgs& args);
// vpsim replay STREAM [-c HW.yaml] [-o out.exr] [--stats out.json]: args.cycle.replay.
int run_replay(const RenderArgs& args);
int run_default();

struct InfoArgs {
  std::string path;                    // volume file or DICOM folder, or
  std::string scene;                   // --scene: a scene whose volume is described
  std::vector<std::string> overrides;  // -p key=value (with --scene)
  int float_bits = 16;
  bool float_bits_given = false;  // --float-bits on the command line (a scene has its own)
};
int run_info(const InfoArgs& args);

struct CompareArgs {
  std::string a, b, error_image;
  double tolerance = 0.0;
  double pixel_threshold = 0.0;
  double gain = 0.0;
};
int run_compare(const CompareArgs& args);

struct DescribeArgs {
  bool json = false;
  std::string hw_config;                  // -c HW.yaml: counters of this configuration
  std::vector<std::string> hw_overrides;  // --hw key=value
};
int run_describe(const DescribeArgs& args);

}  // namespace vpsim
