// render --board: the frame streamed to a prototype board, and the functional tier's render
// of the same scene to compare it with (bit-identity is the prototype's acceptance test).
#pragma once

#include <string>

#include "sequencer/chip_config.h"
#include "testbench/cli/commands.h"
#include "testbench/functional/functional.h"

namespace vpsim {

struct BoardFrame {
  FunctionalResult board, reference;
  std::string counters_json, name;
};

BoardFrame run_board_frame(const Scene& scene, const RenderArgs& a,
                           const pipelines::DatapathConfig& dp, const sequencer::ChipConfig& hw);

}  // namespace vpsim
