// RequestTrace — how MemorySystem writes its request trace (one line per request, at
// admission, in request-id order).
//
// Address (`map`): `physical` writes the model's own physical address (whatever
// memory.address_map decodes it as); `linear` re-encodes each request's physical location
// (channel, bank, row, column, as the model's map decoded it) under the linear layout
//     [ row | bank | column-high | channel | column-low + byte ]
// which DRAMsim3 (address_mapping "robarabgcoch", one rank, one bank group) and Ramulator 2
// (the RoBaRaCoCh mapper, one rank) both decode to the same bank, row and column. A replay
// under the default XOR bank map therefore hits the banks the model hit. Needs a
// power-of-two channel count (BadOption otherwise, checked by check_request_trace).
//
// Format: `dramsim3` "0x<hex address> READ|WRITE <memory cycle>" (DRAMsim3's trace reader);
// `ramulator2` "LD|ST 0x<hex address>" (Ramulator 2's LoadStoreTrace front end, which has
// no time stamps: it issues one request per front-end tick, as fast as accepted).
// docs/memory.md, "Replaying traces in DRAMsim3 and Ramulator 2".
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "memory/address_map/address_map.h"
#include "sim/clock.h"

namespace vpsim::memory {

struct RequestTrace {
  enum class Map { Physical, Linear };
  enum class Format { DramSim3, Ramulator2 };
  Map map = Map::Physical;
  Format format = Format::DramSim3;

  // From the option values "physical" | "linear" and "dramsim3" | "ramulator2" (BadOption
  // naming the option otherwise).
  static Map parse_map(const std::string& s);
  static Format parse_format(const std::string& s);
};

// BadOption when `t` cannot describe geometry `g` (linear needs power-of-two channels).
void check_request_trace(const RequestTrace& t, const MapGeometry& g);

// The address of `loc` under the linear layout above (byte 0 of the column).
std::uint64_t linear_trace_address(const DramAddr& loc, const MapGeometry& g);

// One trace line for a request at physical address `addr`, decoded by the model as `loc`.
void write_request_line(std::ostream& os, const RequestTrace& t, const MapGeometry& g,
                        std::uint64_t addr, const DramAddr& loc, bool write, Cycle now);

}  // namespace vpsim::memory
