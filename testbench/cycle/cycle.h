// `vpsim render --mode cycle`: the cycle-accurate chip (sequencer::Chip) on a scene, with the
// hardware configuration (-c HW.yaml), --stats JSON, --vcd trace with --vcd-window, a
// readable end-of-run table, progress by section on a terminal, and the end-of-run line.
//
// The datapath payload: the CLI runs the chip with the functional model's per-slice and
// per-sample steps (FunctionalPayload, testbench/functional), so the cycle image is computed
// by the same stage functions in the same order as --mode functional; tests may run the
// timing alone with sequencer::GeometryPayload.
#pragma once

#include <string>

#include "sequencer/chip.h"
#include "sim/scene.h"
#include "testbench/cycle/cycle_options.h"

namespace vpsim {

struct CycleRun {
  sequencer::FrameReport report;
  std::string table;
  double seconds = 0.0;  // host seconds of the frame (load and setup excluded)
  double setup_seconds = 0.0;
};

// Runs the frame with a payload of the caller's.
CycleRun run_cycle(const Scene& scene, const sequencer::ChipConfig& cfg,
                   sequencer::DatapathPayload& payload, const CycleOptions& o,
                   const pipelines::DatapathConfig& dp = {});

// The CLI's cycle run: runs the frame with `payload` on the hardware configuration `cfg`
// (loaded from o.hw_config and o.hw_overrides by the caller, who needs it to build the
// payload), prints the end-of-run table and what was written (unless o.quiet). The caller
// writes the image and prints the end-of-run line.
CycleRun run_cycle_render(const Scene& scene, const sequencer::ChipConfig& cfg,
                          const CycleOptions& o, const pipelines::DatapathConfig& dp,
                          sequencer::DatapathPayload& payload);

}  // namespace vpsim
