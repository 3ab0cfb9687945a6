// vpsim-fuzz-stream-seeds OUT_DIR: the stream harness's seed corpus (a recorded frame of
// stream_chip.h's scene, and its first half). Apart from vpsim-fuzz-seeds, which the input
// layer's sanitizer build makes without the chip.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sequencer/host/stream_host.h"
#include "testbench/fuzz/stream_chip.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: vpsim-fuzz-stream-seeds OUT_DIR\n");
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path dir = argv[1];
  fs::create_directories(dir);
  vpsim::fuzz::StreamChip c;
  std::ostringstream os;
  c.host.record(&os);
  const vpsim::Scene& s = vpsim::fuzz::stream_scene();
  vpsim::sequencer::stream_frame(c.host, s, vpsim::sequencer::chip_setup(s, {}), {});
  const std::string b = os.str();
  std::ofstream(dir / "frame.vpcs", std::ios::binary) << b;
  std::ofstream(dir / "half.vpcs", std::ios::binary) << b.substr(0, b.size() / 2);
  std::printf("fuzz-stream-seeds: %zu bytes of stream written under %s\n", b.size(), dir.c_str());
  return 0;
}
