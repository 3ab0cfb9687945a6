// Fuzz harness: the input is scene YAML given to vpsim::parse_scene, with relative paths
// anchored at the harness's scratch folder (see fuzz_support.h). Volumes the scene names are
// read (phantoms generated), so the readers and the phantom generator are exercised too.
#include <string>

#include "testbench/fuzz/fuzz_support.h"
#include "testbench/scene/phantom.h"
#include "testbench/scene/scene_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  vpsim::phantom_voxel_limit() = 64 * 64 * 64;  // phantom.h
  const std::string text(reinterpret_cast<const char*>(data), size);
  return vpsim::fuzz::accept_outcome(
      [&] { vpsim::parse_scene(text, "fuzz.yaml", vpsim::fuzz::scratch()); });
}
