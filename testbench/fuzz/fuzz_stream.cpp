// Fuzz harness: the input is a recorded command stream (docs/command-stream.md) replayed to a
// chip (stream_chip.h): the framing, the flow control and the command decoder either run it
// or refuse it with a vpsim::Error.
#include "testbench/fuzz/fuzz_support.h"
#include "testbench/fuzz/stream_chip.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = vpsim::fuzz::write_input("input.vpcs", data, size);
  return vpsim::fuzz::accept_outcome([&] {
    vpsim::fuzz::StreamChip c;
    vpsim::link::replay_file(path.string(), c.host);
  });
}
