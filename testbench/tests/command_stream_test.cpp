// The command stream (docs/command-stream.md): framing and flow control through the
// in-process and file transports with injected faults (named errors), the chip executing
// only the stream (registers reach it; the DMA path gives the direct load's image and
// counters), record/replay bit-identity on regression scenes, malformed streams, and the USB
// transport up to enumeration and its errors (no board on the test machine).
#include <gtest/gtest.h>

#include <fstream>

#include "sequencer/chip.h"
#include "sequencer/command_processor.h"
#include "sequencer/link/link.h"
#include "testbench/board/usb_link.h"
#include "testbench/cycle/cycle.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/bittrue_cases.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

using test::expect_error;
using test::TempDir;

// A device that answers every request with its payload reversed (a stand-in for the chip in
// the link tests: the framing is independent of what the chip does).
struct Echo {
  link::DeviceLink device{"echo", [](const link::Frame& f) {
                            return std::vector<std::uint8_t>(f.payload.rbegin(), f.payload.rend());
                          }};
  link::InProcessTransport transport{device};
};

std::vector<std::uint8_t> bytes(std::initializer_list<int> v) {
  std::vector<std::uint8_t> b;
  for (int x : v) b.push_back(static_cast<std::uint8_t>(x));
  return b;
}

TEST(CommandStream, FrameRoundTripAndEveryHeaderFault) {
  link::Frame f;
  f.opcode = 0x02;
  f.sequence = 7;
  f.payload = bytes({1, 2, 3, 4, 5});
  const std::vector<std::uint8_t> e = link::encode(f);
  ASSERT_EQ(e.size(), link::kHeaderBytes + 5);
  // Split across two feeds: the reader waits for the rest.
  link::FrameReader r("t");
  link::Frame g;
  r.feed(e.data(), 7);
  EXPECT_FALSE(r.next(g));
  r.feed(e.data() + 7, e.size() - 7);
  ASSERT_TRUE(r.next(g));
  EXPECT_EQ(g.opcode, 0x02);
  EXPECT_EQ(g.sequence, 7u);
  EXPECT_EQ(g.payload, f.payload);
  r.finish();
  auto parse = [](std::vector<std::uint8_t> b) {
    link::FrameReader rd("s");
    rd.feed(b.data(), b.size());
    link::Frame x;
    while (rd.next(x)) {
    }
    rd.finish();
  };
  std::vector<std::uint8_t> b = e;
  b[0] ^= 1;
  expect_error("BadMagic", {"byte 0"}, [&] { parse(b); });
  b = e;
  b[4] = 2;  // version 2
  expect_error("BadVersion", {"version 2"}, [&] { parse(b); });
  b = e;
  b[link::kHeaderBytes + 2] ^= 0x10;  // a payload bit
  expect_error("BadCrc", {"packet 7", "DMA_WRITE"}, [&] { parse(b); });
  b = e;
  b[15] = 0x7f;  // length 2^30 + 5
  expect_error("BadLength", {"over the limit"}, [&] { parse(b); });
  b = e;
  b.pop_back();
  expect_error("Truncated", {"24 bytes into"}, [&] { parse(b); });
  f.payload.assign(link::kMaxPayload + 1, 0);
  expect_error("BadLength", {"over the limit"}, [&] { link::encode(f); });
}

TEST(CommandStream, CreditsBoundThePacketsInFlight) {
  Echo e;
  link::HostLink h(e.transport, 3);
  for (int i = 0; i < 10; ++i) h.post(link::Opcode::WriteReg, bytes({i}));
  // The in-process chip runs only when the host waits: the host filled its window of 3.
  EXPECT_EQ(h.high_water(), 3);
  EXPECT_EQ(h.call(link::Opcode::StatusRead, bytes({1, 2})), bytes({2, 1}));
  EXPECT_EQ(e.device.packets(), 11u);
  expect_error("OutOfRange", {"window 0"}, [&] { link::HostLink(e.transport, 0); });
}

TEST(CommandStream, InjectedLinkFaultsAreNamed) {
  {  // A corrupt CRC on the way to the chip.
    Echo e;
    e.transport.fault = [](std::vector<std::uint8_t>& b) {
      b.back() ^= 0x01;
      return true;
    };
    link::HostLink h(e.transport);
    expect_error("BadCrc", {"packet 0"}, [&] { h.call(link::Opcode::StatusRead, bytes({9})); });
  }
  {  // Packet 1 of 3 dropped: the chip sees packet 2 where it expected 1.
    Echo e;
    int n = 0;
    e.transport.fault = [&](std::vector<std::uint8_t>&) { return n++ != 1; };
    link::HostLink h(e.transport);
    h.post(link::Opcode::WriteReg, bytes({1}));
    h.post(link::Opcode::WriteReg, bytes({2}));
    expect_error("DroppedPacket", {"expected packet 1", "received packet 2"},
                 [&] { h.call(link::Opcode::StatusRead); });
  }
  {  // The last packet dropped: no response ever comes.
    Echo e;
    e.transport.fault = [](std::vector<std::uint8_t>&) { return false; };
    link::HostLink h(e.transport);
    expect_error("NoResponse", {"packet 0", "lost"}, [&] { h.call(link::Opcode::StatusRead); });
  }
  {  // A packet of another stream version.
    Echo e;
    e.transport.fault = [](std::vector<std::uint8_t>& b) {
      b[4] = 9;
      return true;
    };
    link::HostLink h(e.transport);
    expect_error("BadVersion", {"version 9"}, [&] { h.call(link::Opcode::StatusRead); });
  }
  {  // An opcode the chip does not know (framed correctly).
    Echo e;
    link::HostLink h(e.transport);
    link::Frame f;
    f.opcode = 0x55;
    f.sequence = 0;
    h.post_raw(f);
    expect_error("UnknownOpcode", {"0x0055"}, [&] { h.drain(); });
  }
}

// --- The chip behind the stream --------------------------------------------------------------

Scene small(std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {"volume.phantom.size=[24,20,18]", "camera.image=[40,36]"};
  o.insert(o.end(), extra.begin(), extra.end());
  return default_scene(o);
}

CycleOptions quiet() {
  CycleOptions o;
  o.quiet = true;
  o.progress = false;
  return o;
}

TEST(CommandStream, StreamedFrameEqualsTheDirectLoadAndCountsItsLoad) {
  // The same chip driven directly (volume from the scene, no stream) and through the stream
  // (volume by DMA): the DMA must deliver the same bytes in the same order, so image codes and
  // frame cycles are equal; the load's bursts are the volume's.
  const Scene s = small({"shading.enabled=true"});
  const sequencer::ChipConfig cfg;
  sequencer::Chip direct(s, cfg, pipelines::DatapathConfig{});
  const sequencer::FrameReport dr = direct.run();
  const CycleRun sr = run_cycle(s, cfg, quiet());
  EXPECT_EQ(sr.result.codes, result_from_codes(direct.image().codes, s, {}).codes);
  EXPECT_EQ(sr.report.cycles, dr.cycles);
  EXPECT_EQ(sr.report.load.bursts, dr.load.bursts);
  EXPECT_EQ(sr.report.load.memory_cycles, dr.load.memory_cycles);
  EXPECT_GT(sr.link_packets, 4u);
  // The volume DMA: 24x20x18 voxels of 8 bits as fetch units of two 2x2x2 mini-blocks
  // (4x2x2 voxels, 16 bytes, one burst): 6x10x9 units = 8640 bytes. The stream carries them
  // plus the framing, the registers and the other commands.
  EXPECT_EQ(sr.dma_bytes, 6u * 10u * 9u * 16u);
  EXPECT_GT(sr.link_bytes, sr.dma_bytes);
}

TEST(CommandStream, RegistersReachTheChip) {
  // A recorded stream with the origin register moved by one voxel renders differently; the
  // register value is the chip's (the host's own programming is unchanged).
  const Scene s = small();
  TempDir t("cmdstream");
  CycleOptions o = quiet();
  o.record = (t.path() / "a.vpcs").string();
  const CycleRun a = run_cycle(s, {}, o);
  std::string b = test::file_bytes(o.record);
  // The first packet is WRITE_REG; its first pair is ORIGIN_XV (0x100).
  link::FrameReader rd("a");
  rd.feed(reinterpret_cast<const std::uint8_t*>(b.data()), b.size());
  link::Frame f;
  ASSERT_TRUE(rd.next(f));
  ASSERT_EQ(f.opcode, static_cast<std::uint16_t>(link::Opcode::WriteReg));
  ASSERT_EQ(f.payload[0] | f.payload[1] << 8, 0x100);
  f.payload[4 + 2] ^= 0x10;  // + 2^20 LSB of S44.20: one voxel along x_v
  const std::vector<std::uint8_t> e = link::encode(f);
  b.replace(0, e.size(), reinterpret_cast<const char*>(e.data()), e.size());
  const std::filesystem::path moved = t.write("moved.vpcs", b);
  CycleOptions r = quiet();
  r.replay = moved.string();
  const CycleRun m = run_cycle(s, {}, r);
  EXPECT_NE(m.result.digest, a.result.digest);
}

TEST(CommandStream, ReplayIsBitIdenticalOnRegressionScenes) {
  TempDir t("cmdstream");
  for (const std::string name :
       {"phantom16_minip_crop", "phantom_multifield_modulation", "neghip_shaded"}) {
    SCOPED_TRACE(name);
    const std::filesystem::path dir = test::bittrue_dir() / name;
    const std::string yaml = (dir / "scene.yaml").string();
    if (name == "neghip_shaded" && !std::filesystem::exists(test::data_dir() / "neghip")) {
      if (test::in_ci()) FAIL() << "../shared/data/neghip missing";
      GTEST_SKIP() << "../shared/data/neghip missing";
    }
    const Scene s = load_scene(yaml);
    const pipelines::DatapathConfig dp = test::bittrue_datapath(dir);
    CycleOptions o = quiet();
    o.record = (t.path() / (name + ".vpcs")).string();
    o.stats_json = (t.path() / (name + ".rec.json")).string();
    const CycleRun rec = run_cycle(s, {}, o, dp);
    CycleOptions r = quiet();
    r.replay = o.record;
    r.stats_json = (t.path() / (name + ".rep.json")).string();
    const CycleRun rep = run_cycle(s, {}, r, dp);
    EXPECT_EQ(rep.result.codes, rec.result.codes);
    EXPECT_EQ(rep.result.digest, rec.result.digest);
    // The recorded run's digest is the case's checked-in one (the stream changed nothing).
    EXPECT_EQ(digest_hex(rec.result.digest),
              test::read_text(dir / "expected_digest").substr(0, 16));
    EXPECT_EQ(test::file_bytes(r.stats_json), test::file_bytes(o.stats_json));
  }
}

// Malformed streams: each fault is made in a recorded stream and replayed.
class MalformedStream : public ::testing::Test {
 protected:
  void SetUp() override {
    CycleOptions o = quiet();
    o.record = (t.path() / "good.vpcs").string();
    run_cycle(s, {}, o);
    good = test::file_bytes(o.record);
    link::FrameReader rd("good");
    rd.feed(reinterpret_cast<const std::uint8_t*>(good.data()), good.size());
    link::Frame f;
    std::size_t at = 0;
    while (rd.next(f)) {
      offsets.push_back(at);
      frames.push_back(f);
      at = rd.offset();
    }
  }
  // Replays `bytes`; expects the named error.
  void expect(const std::string& bytes, const std::string& code,
              std::initializer_list<std::string> words) {
    CycleOptions r = quiet();
    r.replay = t.write("bad.vpcs", bytes).string();
    expect_error(code, words, [&] { run_cycle(s, {}, r); });
  }
  std::string with(std::size_t k, const link::Frame& f) {
    const std::vector<std::uint8_t> e = link::encode(f);
    const std::size_t end = k + 1 < offsets.size() ? offsets[k + 1] : good.size();
    std::string b = good;
    b.replace(offsets[k], end - offsets[k], reinterpret_cast<const char*>(e.data()), e.size());
    return b;
  }
  Scene s = small();
  TempDir t{"cmdstream"};
  std::string good;
  std::vector<std::size_t> offsets;
  std::vector<link::Frame> frames;
};

TEST_F(MalformedStream, EachFaultIsANamedError) {
  ASSERT_GT(frames.size(), 6u);
  expect(good.substr(0, good.size() - 3), "Truncated", {"bad.vpcs"});
  expect(good.substr(0, offsets[3]), "BadStream", {"no RENDER_START"});
  std::string b = good;
  b[offsets[1] + link::kHeaderBytes + 20] ^= 0x40;
  expect(b, "BadCrc", {"packet 1"});
  b = good;
  b[offsets[1] + 4] = 3;
  expect(b, "BadVersion", {"version 3"});
  b = good;
  b.erase(offsets[1], offsets[2] - offsets[1]);
  expect(b, "DroppedPacket", {"expected packet 1", "received packet 2"});
  link::Frame f = frames[1];
  f.opcode = 0x3f;
  expect(with(1, f), "UnknownOpcode", {"0x003f"});
  // Register faults in the WRITE_REG packet: the border mode register is 1 bit wide.
  f = frames[0];
  link::PayloadWriter w;
  w.u32(0x200).u64(2);
  f.payload = w.data();
  expect(with(0, f), "RegisterRange", {"BORDER_MODE", "1 bits"});
  w = link::PayloadWriter();
  w.u32(0x204).u64(0);
  f.payload = w.data();
  expect(with(0, f), "BadRegister", {"0x204"});
  w = link::PayloadWriter();
  w.u32(0x008).u64(0);
  f.payload = w.data();
  expect(with(0, f), "BadRegister", {"STATUS", "read-only"});
  f.payload.resize(5);
  expect(with(0, f), "Truncated", {"WRITE_REG"});
  // A DMA past the volume's end.
  f = frames[1];
  f.payload[4 + 5] = 0x7f;
  expect(with(1, f), "BadDmaAddress", {"fetch units are"});
}

TEST(CommandStream, NoBoardIsANamedErrorOnThisMachine) {
  // The USB path is tested up to enumeration: this machine has no prototype board.
  const board::Enumeration e = board::list_boards(board::kDefaultVid, board::kDefaultPid);
  if (!e.boards.empty())
    GTEST_SKIP() << "a board with the default VID:PID is attached at usb:" << e.boards[0].location
                 << ": the no-board path cannot be exercised";
  std::printf(
      "no USB board with VID:PID %s present (%zu USB devices seen): checking the "
      "NoBoard errors, not a board\n",
      board::vid_pid(board::kDefaultVid, board::kDefaultPid).c_str(), e.devices_seen);
  expect_error("NoBoard", {"1209:0001", "USB devices seen"},
               [] { board::open_board("usb", board::kDefaultVid, board::kDefaultPid); });
  expect_error("NoBoard", {"1209:0001"},
               [] { board::open_board("usb:3-1.2", board::kDefaultVid, board::kDefaultPid); });
  expect_error("BadOption", {"usb:BUS-PORT"},
               [] { board::open_board("pci", board::kDefaultVid, board::kDefaultPid); });
}

}  // namespace
}  // namespace vpsim
