// Fuzz harness: headerless raw volumes. The first 8 input bytes choose the RawSpec (dims 1..16
// each, sample type, byte order, header bytes 0..255, value bits, mask: the fields a scene's
// volume.raw entry sets), the rest is the file (see fuzz_support.h).
#include <array>

#include "testbench/fuzz/fuzz_support.h"
#include "testbench/volume_io/volume_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 8) return 0;
  static const std::array<const char*, 9> types = {
      "uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64", "complex"};
  vpsim::RawSpec spec;
  for (int a = 0; a < 3; ++a) spec.dims[static_cast<std::size_t>(a)] = 1 + (data[a] & 15);
  spec.type = types[data[3] % types.size()];
  spec.big_endian = data[3] & 0x80;
  spec.header_bytes = data[4];
  spec.value_bits = data[5] & 31;  // includes widths no type has
  spec.mask = data[6] & 1 ? 0u : (std::uint32_t{data[7]} << (data[6] & 24)) | data[7];
  spec.files = {vpsim::fuzz::write_input("input.raw", data + 8, size - 8).string()};
  return vpsim::fuzz::accept_outcome([&] { vpsim::load_raw(spec); });
}
