// Fuzz harness: the input is a .npy file given to vpsim::load_npy (see fuzz_support.h).
#include "testbench/fuzz/fuzz_support.h"
#include "testbench/volume_io/volume_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = vpsim::fuzz::write_input("input.npy", data, size);
  return vpsim::fuzz::accept_outcome([&] { vpsim::load_npy(path); });
}
