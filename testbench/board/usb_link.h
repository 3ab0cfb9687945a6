// The USB link to an FPGA prototype of the chip (docs/command-stream.md, "USB"): the same
// command stream and framing as the in-process and file transports, over a pair of bulk
// endpoints (OUT 0x01 host -> board, IN 0x81 board -> host) with libusb-1.0.
//
// Boards are found by USB vendor and product id (default 1209:0001, a pid.codes test id;
// set the prototype's with --vid/--pid) and named by bus and port path ("3-1.2"). With no
// matching device every entry point is Error("NoBoard") naming the VID:PID and how many USB
// devices were seen; libusb failures are Error("UsbError") with libusb's own error name.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sequencer/link/link.h"

namespace vpsim::board {

inline constexpr std::uint16_t kDefaultVid = 0x1209, kDefaultPid = 0x0001;
inline constexpr unsigned char kEndpointOut = 0x01, kEndpointIn = 0x81;

struct UsbBoard {
  std::string location;  // "BUS-PORT[.PORT...]", e.g. "3-1.2"
  std::uint16_t vid = 0, pid = 0;
};

struct Enumeration {
  std::vector<UsbBoard> boards;  // the devices with the VID:PID
  std::size_t devices_seen = 0;  // every USB device libusb listed
};

// Every USB device with `vid`:`pid`.
Enumeration list_boards(std::uint16_t vid, std::uint16_t pid);

// `spec` is "usb" (the only matching board; several are Error("AmbiguousBoard")) or
// "usb:BUS-PORT"; anything else is Error("BadOption").
std::unique_ptr<link::Transport> open_board(const std::string& spec, std::uint16_t vid,
                                            std::uint16_t pid);

// "1209:0001".
std::string vid_pid(std::uint16_t vid, std::uint16_t pid);

}  // namespace vpsim::board
