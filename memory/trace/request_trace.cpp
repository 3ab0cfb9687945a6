#include "memory/trace/request_trace.h"

#include <fmt/format.h>

#include <bit>

#include "sim/error.h"

namespace vpsim::memory {

RequestTrace::Map RequestTrace::parse_map(const std::string& s) {
  if (s == "physical") return Map::Physical;
  if (s == "linear") return Map::Linear;
  fail("BadOption", "--mem-trace-map {}: expected physical or linear", s);
}

RequestTrace::Format RequestTrace::parse_format(const std::string& s) {
  if (s == "dramsim3") return Format::DramSim3;
  if (s == "ramulator2") return Format::Ramulator2;
  fail("BadOption", "--mem-trace-format {}: expected dramsim3 or ramulator2", s);
}

void check_request_trace(const RequestTrace& t, const MapGeometry& g) {
  if (t.map == RequestTrace::Map::Linear && !std::has_single_bit(unsigned(g.channels)))
    fail("BadOption",
         "--mem-trace-map linear: {} channels is not a power of two (DRAMsim3 and Ramulator 2 "
         "map channels by address bits)",
         g.channels);
}

std::uint64_t linear_trace_address(const DramAddr& loc, const MapGeometry& g) {
  const int byte_bits = std::countr_zero(unsigned(g.bytes_per_column));
  const int low_bits = std::countr_zero(unsigned(g.burst_length));  // column-low
  const int ch_bits = std::countr_zero(unsigned(g.channels));
  const int hi_bits = std::countr_zero(unsigned(g.columns)) - low_bits;  // column-high
  const int bank_bits = std::countr_zero(unsigned(g.banks));
  const auto col = std::uint64_t(loc.column);
  std::uint64_t a = std::uint64_t(loc.row);
  a = (a << bank_bits) | std::uint64_t(loc.bank);
  a = (a << hi_bits) | (col >> low_bits);
  a = (a << ch_bits) | std::uint64_t(loc.channel);
  a = (a << low_bits) | (col & ((std::uint64_t{1} << low_bits) - 1));
  return a << byte_bits;
}

void write_request_line(std::ostream& os, const RequestTrace& t, const MapGeometry& g,
                        std::uint64_t addr, const DramAddr& loc, bool write, Cycle now) {
  const std::uint64_t a = t.map == RequestTrace::Map::Linear ? linear_trace_address(loc, g) : addr;
  if (t.format == RequestTrace::Format::DramSim3)
    os << fmt::format("0x{:x} {} {}\n", a, write ? "WRITE" : "READ", now);
  else
    os << fmt::format("{} 0x{:x}\n", write ? "ST" : "LD", a);
}

}  // namespace vpsim::memory
