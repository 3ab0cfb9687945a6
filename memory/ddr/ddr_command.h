// DDR SDRAM commands as the controller drives them onto the command bus.
#pragma once

#include <cstdint>

namespace vpsim::memory {

enum class DdrCmd : std::uint8_t {
  ACT,   // ACTIVE: open a row in a bank
  PRE,   // PRECHARGE one bank
  PREA,  // PRECHARGE ALL banks (A10 high)
  RD,    // READ burst
  RDA,   // READ with auto-precharge
  WR,    // WRITE burst
  WRA,   // WRITE with auto-precharge
  REF,   // AUTO REFRESH (all banks must be idle)
  MRS,   // LOAD MODE REGISTER
};
inline constexpr int kDdrCmdCount = 9;

inline const char* to_string(DdrCmd c) {
  switch (c) {
    case DdrCmd::ACT:
      return "ACT";
    case DdrCmd::PRE:
      return "PRE";
    case DdrCmd::PREA:
      return "PREA";
    case DdrCmd::RD:
      return "RD";
    case DdrCmd::RDA:
      return "RDA";
    case DdrCmd::WR:
      return "WR";
    case DdrCmd::WRA:
      return "WRA";
    case DdrCmd::REF:
      return "REF";
    case DdrCmd::MRS:
      return "MRS";
  }
  return "?";
}

inline bool is_read(DdrCmd c) {
  return c == DdrCmd::RD || c == DdrCmd::RDA;
}
inline bool is_write(DdrCmd c) {
  return c == DdrCmd::WR || c == DdrCmd::WRA;
}
inline bool is_column(DdrCmd c) {
  return is_read(c) || is_write(c);
}

}  // namespace vpsim::memory
