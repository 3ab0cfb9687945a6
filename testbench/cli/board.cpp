// vpsim board list and render --board usb[:BUS-PORT] (testbench/board, docs/command-stream.md).
#include <fmt/format.h>

#include <charconv>

#include "sequencer/chip.h"
#include "sequencer/host/stream_host.h"
#include "sim/error.h"
#include "testbench/board/usb_link.h"
#include "testbench/cli/board.h"
#include "testbench/cli/commands.h"

namespace vpsim {
namespace {
std::uint16_t parse_id(const std::string& opt, const std::string& s) {
  const std::string digits = s.rfind("0x", 0) == 0 || s.rfind("0X", 0) == 0 ? s.substr(2) : s;
  unsigned v = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v, 16);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() || v > 0xffff)
    fail("BadOption", "{} {}: a USB id is 4 hexadecimal digits (e.g. 0x1209)", opt, s);
  return static_cast<std::uint16_t>(v);
}
}  // namespace

void add_board_options(CLI::App& cmd, BoardArgs& b) {
  cmd.add_option("--vid", b.vid, "USB vendor id of the prototype board (hex; default 0x1209)");
  cmd.add_option("--pid", b.pid, "USB product id of the prototype board (hex; default 0x0001)");
}

int run_board_list(const BoardArgs& b) {
  const std::uint16_t vid = parse_id("--vid", b.vid), pid = parse_id("--pid", b.pid);
  const board::Enumeration e = board::list_boards(vid, pid);
  if (e.boards.empty())
    fail("NoBoard",
         "no USB device with VID:PID {} found ({} USB devices seen; set the "
         "prototype's ids with --vid/--pid)",
         board::vid_pid(vid, pid), e.devices_seen);
  for (const board::UsbBoard& u : e.boards)
    fmt::print("usb:{}  {}\n", u.location, board::vid_pid(u.vid, u.pid));
  return 0;
}

BoardFrame run_board_frame(const Scene& scene, const RenderArgs& a,
                           const pipelines::DatapathConfig& dp, const sequencer::ChipConfig& hw) {
  std::unique_ptr<link::Transport> t = board::open_board(
      a.board, parse_id("--vid", a.board_ids.vid), parse_id("--pid", a.board_ids.pid));
  link::HostLink host(*t);
  const sequencer::StreamFrame fr =
      sequencer::stream_frame(host, scene, sequencer::chip_setup(scene, dp), hw);
  BoardFrame out;
  out.board = result_from_codes(fr.image.codes, scene, dp);
  out.counters_json = fr.counters_json;
  out.reference = render_functional(scene, dp);
  out.name = t->name();
  return out;
}

}  // namespace vpsim
