// The chip the stream harness drives: a tiny procedural scene (6x5x4 voxels, 6x6 image) in
// this process behind the command stream's link. Shared by the harness (fuzz_stream.cpp)
// and the seed generator, which records a real frame's stream for it.
#pragma once

#include "sequencer/command_processor.h"
#include "sequencer/link/link.h"
#include "testbench/scene/scene_file.h"

namespace vpsim::fuzz {

inline const Scene& stream_scene() {
  static const Scene s = default_scene({"volume.phantom.size=[6,5,4]", "camera.image=[6,6]"});
  return s;
}

struct StreamChip {
  sequencer::CommandProcessor chip{sequencer::ChipConfig{}};
  link::DeviceLink device{"fuzz", [this](const link::Frame& f) { return chip.execute(f); }};
  link::InProcessTransport transport{device};
  link::HostLink host{transport};
};

}  // namespace vpsim::fuzz
