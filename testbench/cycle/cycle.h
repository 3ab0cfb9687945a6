// `vpsim render --mode cycle`: the cycle-accurate chip (sequencer::Chip) on a scene, with the
// hardware configuration (-c HW.yaml), --stats JSON, --vcd trace with --vcd-window, a
// readable end-of-run table, progress by section on a terminal, and the end-of-run line.
//
// The chip computes the image itself, from the data its memories hold; the run reads it back
// from the modelled board memory (sequencer::Chip::image) and turns the codes into the image
// as the functional tier does (result_from_codes), so that the two tiers' images and digests
// can be compared directly.
#pragma once

#include <string>

#include "sequencer/chip.h"
#include "sim/scene.h"
#include "testbench/cycle/cycle_options.h"
#include "testbench/functional/functional.h"

namespace vpsim {

struct CycleRun {
  sequencer::FrameReport report;
  std::string table;
  FunctionalResult result;   // the image read back from board memory, its codes and digest
  double seconds = 0.0;      // host wall seconds of the frame (load and setup excluded)
  double cpu_seconds = 0.0;  // host CPU seconds of the frame
  double setup_seconds = 0.0;      // host wall seconds of everything else (setup, load, read-back)
  std::uint64_t model_errors = 0;  // faults.keep_going runs: errors counted
  std::string first_model_error;
  std::uint64_t link_packets = 0, link_bytes = 0;  // the command stream the host sent
  std::uint64_t dma_bytes = 0;                     // of which volume DMA payload
  std::uint64_t table_dma_bytes = 0;               // and table DMA payload
};

// Runs the frame of `scene` on the hardware configuration `cfg` through the command stream
// (docs/command-stream.md): the host driver programs a chip built from `cfg` alone; reads the
// image back. o.replay must be empty (replay_cycle).
CycleRun run_cycle(const Scene& scene, const sequencer::ChipConfig& cfg, const CycleOptions& o,
                   const pipelines::DatapathConfig& dp = {});

// Replays the recorded stream `stream` on a chip built from `cfg` and what the stream carries
// (no scene): the image in the format of the stream's programming, the frame's counters.
CycleRun replay_cycle(const std::string& stream, const sequencer::ChipConfig& cfg,
                      const CycleOptions& o);

// The CLI's cycle run: run_cycle, then (unless o.quiet) the end-of-run table and what was
// written. The caller writes the image and prints the end-of-run line.
CycleRun run_cycle_render(const Scene& scene, const sequencer::ChipConfig& cfg,
                          const CycleOptions& o, const pipelines::DatapathConfig& dp);
// vpsim replay: replay_cycle of o.replay, then the same report.
CycleRun replay_cycle_render(const sequencer::ChipConfig& cfg, const CycleOptions& o);

}  // namespace vpsim
