// The command stream (docs/command-stream.md): framing and flow control through the
// in-process and file transports with injected faults (named errors), the chip executing
// only the stream (registers reach it; the DMA path gives the direct load's image and
// counters), record/replay bit-identity on regression scenes, malformed streams, and the USB
// transport up to enumeration and its errors (no board on the test machine).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <fstream>

#include "sequencer/chip.h"
#include "sequencer/command_processor.h"
#include "sequencer/link/link.h"
#include "sequencer/register_map.h"
#include "testbench/board/usb_link.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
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

// The packets of a recorded stream, with their byte offsets.
struct Packets {
  std::string bytes;
  std::vector<std::size_t> offsets;
  std::vector<link::Frame> frames;
  explicit Packets(std::string b) : bytes(std::move(b)) {
    link::FrameReader rd("recorded");
    rd.feed(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    link::Frame f;
    std::size_t at = 0;
    while (rd.next(f)) {
      offsets.push_back(at);
      frames.push_back(f);
      at = rd.offset();
    }
  }
  // Index of the first DMA_WRITE to `space`.
  std::size_t dma(sequencer::DmaSpace space) const {
    for (std::size_t k = 0; k < frames.size(); ++k)
      if (frames[k].opcode == static_cast<std::uint16_t>(link::Opcode::DmaWrite) &&
          (frames[k].payload[0] | frames[k].payload[1] << 8) == int(space))
        return k;
    ADD_FAILURE() << "no DMA_WRITE to space " << int(space);
    return 0;
  }
  // The stream with packet k replaced by f.
  std::string with(std::size_t k, const link::Frame& f) const {
    const std::vector<std::uint8_t> e = link::encode(f);
    const std::size_t end = k + 1 < offsets.size() ? offsets[k + 1] : bytes.size();
    std::string b = bytes;
    b.replace(offsets[k], end - offsets[k], reinterpret_cast<const char*>(e.data()), e.size());
    return b;
  }
  // The WRITE_REG packet (the first) with register `address` set to `value`.
  std::string with_register(std::uint32_t address, std::uint64_t value) const {
    link::Frame f = frames[0];
    EXPECT_EQ(f.opcode, static_cast<std::uint16_t>(link::Opcode::WriteReg));
    for (std::size_t i = 0; i + 12 <= f.payload.size(); i += 12) {
      std::uint32_t a = 0;
      for (int k = 0; k < 4; ++k) a |= std::uint32_t(f.payload[i + std::size_t(k)]) << (8 * k);
      if (a != address) continue;
      for (int k = 0; k < 8; ++k)
        f.payload[i + 4 + std::size_t(k)] = static_cast<std::uint8_t>(value >> (8 * k));
      return with(0, f);
    }
    ADD_FAILURE() << "the host wrote no register 0x" << std::hex << address;
    return bytes;
  }
};

std::uint64_t register_value(const Packets& p, std::uint32_t address) {
  const link::Frame& f = p.frames[0];
  for (std::size_t i = 0; i + 12 <= f.payload.size(); i += 12) {
    std::uint64_t a = 0, v = 0;
    for (int k = 0; k < 4; ++k) a |= std::uint64_t(f.payload[i + std::size_t(k)]) << (8 * k);
    for (int k = 0; k < 8; ++k) v |= std::uint64_t(f.payload[i + 4 + std::size_t(k)]) << (8 * k);
    if (a == address) return v;
  }
  ADD_FAILURE() << "the host wrote no register 0x" << std::hex << address;
  return 0;
}

TEST(CommandStream, RegistersAndTablesReachTheChip) {
  // A recorded stream with one register or table changed renders differently on replay: the
  // chip renders with what the stream carries (it is built from nothing else).
  const Scene s = small();
  TempDir t("cmdstream");
  CycleOptions o = quiet();
  o.record = (t.path() / "a.vpcs").string();
  const CycleRun a = run_cycle(s, {}, o);
  const Packets p(test::file_bytes(o.record));
  const auto replay = [&](const std::string& name, const std::string& b) {
    return replay_cycle(t.write(name, b).string(), {}, quiet()).result.digest;
  };
  // The unchanged stream replays to the recorded image.
  EXPECT_EQ(replay("same.vpcs", p.bytes), a.result.digest);
  // ORIGIN_XV + 2^20 LSB of S44.20: one voxel along x_v.
  const std::uint64_t ox = register_value(p, sequencer::ORIGIN_XV);
  EXPECT_NE(replay("moved.vpcs", p.with_register(sequencer::ORIGIN_XV, ox + (1u << 20))),
            a.result.digest);
  // A datapath register: the compositor's blend mode, front-to-back (0) to MIP (2).
  ASSERT_EQ(register_value(p, sequencer::BLEND_MODE), 0u);
  EXPECT_NE(replay("mip.vpcs", p.with_register(sequencer::BLEND_MODE, 2)), a.result.digest);
  // A table: every entry of classification table 0 given alpha 4095 (opaque) from byte 3 on
  // (entry layout R, G, B, A as u16).
  const std::size_t k = p.dma(sequencer::DmaSpace::Lut0);
  link::Frame f = p.frames[k];
  for (std::size_t i = 12; i + 5 <= f.payload.size(); i += 5) {
    f.payload[i + 3] = 0xff;
    f.payload[i + 4] = 0x0f;
  }
  EXPECT_NE(replay("opaque.vpcs", p.with(k, f)), a.result.digest);
}

// BLEND_MODE codes 5 (none) and 6 (replace) reach the compositor: the replayed image is the one
// the functional tier renders with that mode; 7, which no mode has, is refused naming the
// register and its range.
TEST(CommandStream, BlendModesNoneAndReplaceReachTheChipAndSevenIsRefused) {
  // Recorded without opacity correction: the chip applies OPACITY_CORRECT in any mode, and the
  // host sets it only for the composite modes.
  const Scene s = small({"opacity_correction.enabled=false"});
  TempDir t("cmdstream");
  CycleOptions o = quiet();
  o.record = (t.path() / "a.vpcs").string();
  run_cycle(s, {}, o);
  const Packets p(test::file_bytes(o.record));
  for (BlendMode m : {BlendMode::None, BlendMode::Replace}) {
    Scene sm = s;
    sm.blend.mode = m;
    const auto path = t.write("m.vpcs", p.with_register(sequencer::BLEND_MODE, int(m)));
    EXPECT_EQ(replay_cycle(path.string(), {}, quiet()).result.digest,
              render_functional(sm, {}).digest)
        << to_string(m);
  }
  const auto bad = t.write("bad.vpcs", p.with_register(sequencer::BLEND_MODE, 7));
  try {
    replay_cycle(bad.string(), {}, quiet());
    ADD_FAILURE() << "BLEND_MODE 7 was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "RegisterRange") << e.what();
    EXPECT_NE(std::string(e.what()).find("BLEND_MODE"), std::string::npos) << e.what();
  }
  // FILTER_FACE (its own block): 2 (back) replays to the functional image of the back filter;
  // 3 is refused naming the register.
  Scene sb = s;
  sb.filters.face = FaceFilter::Back;
  EXPECT_EQ(replay_cycle(t.write("back.vpcs", p.with_register(sequencer::FILTER_FACE, 2)).string(),
                         {}, quiet())
                .result.digest,
            render_functional(sb, {}).digest);
  try {
    replay_cycle(t.write("face3.vpcs", p.with_register(sequencer::FILTER_FACE, 3)).string(), {},
                 quiet());
    ADD_FAILURE() << "FILTER_FACE 3 was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "RegisterRange") << e.what();
    EXPECT_NE(std::string(e.what()).find("FILTER_FACE"), std::string::npos) << e.what();
  }
  // LAST_BLEND_MODE: 6 (beyond the six last-blend modes) is refused naming the register.
  try {
    replay_cycle(t.write("last6.vpcs", p.with_register(sequencer::LAST_BLEND_MODE, 6)).string(), {},
                 quiet());
    ADD_FAILURE() << "LAST_BLEND_MODE 6 was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "RegisterRange") << e.what();
    EXPECT_NE(std::string(e.what()).find("LAST_BLEND_MODE"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0..5"), std::string::npos) << e.what();
  }
}

// The active sub-volume's registers are range-checked at RENDER_START against the stored
// volume (VOLUME_X/Y/Z = 24 x 20 x 18 here): a base at VOLUME_X, a size beyond VOLUME_Y - base
// and a size 0 are each refused naming the register; the recorded stream itself replays to the
// functional image of its box.
TEST(CommandStream, ImpossibleSubVolumeRegistersAreRefusedByName) {
  const Scene s = small({"active_subvolume={lo: [3, 2, 1], hi: [20, 17, 16]}"});
  TempDir t("cmdstream");
  CycleOptions o = quiet();
  o.record = (t.path() / "a.vpcs").string();
  run_cycle(s, {}, o);
  EXPECT_EQ(replay_cycle(o.record, {}, quiet()).result.digest, render_functional(s, {}).digest);
  const Packets p(test::file_bytes(o.record));
  struct Bad {
    std::uint32_t reg;
    std::uint64_t value;
    const char* name;
  };
  for (const Bad& b : {Bad{sequencer::SUBVOL_BASE_X, 24, "SUBVOL_BASE_X"},
                       Bad{sequencer::SUBVOL_Y, 19, "SUBVOL_Y"},  // base 2: at most 18
                       Bad{sequencer::SUBVOL_Z, 0, "SUBVOL_Z"}}) {
    try {
      replay_cycle(t.write("bad.vpcs", p.with_register(b.reg, b.value)).string(), {}, quiet());
      ADD_FAILURE() << b.name << " = " << b.value << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), "RegisterRange") << e.what();
      EXPECT_NE(std::string(e.what()).find(b.name), std::string::npos) << e.what();
    }
  }
}

TEST(CommandStream, TheChipMakesTheBorderRecordOfTheBorderRegister) {
  // The regression cases all have border value 0; here a non-zero border word with two
  // fields, interpolated first (the record holds both leaves' values) and classified first
  // (the record is the classified RGBA), through the stream against the functional tier
  // (which takes the host's border record).
  const std::filesystem::path dir = test::bittrue_dir() / "phantom_multifield_modulation";
  Scene s = load_scene(dir / "scene.yaml", {"border.value=255"});
  const pipelines::DatapathConfig dp = test::bittrue_datapath(dir);
  EXPECT_EQ(run_cycle(s, {}, quiet(), dp).result.digest, render_functional(s, dp).digest);
  s = load_scene(dir / "scene.yaml", {"border.value=255", "classification.order=classify_first"});
  EXPECT_EQ(run_cycle(s, {}, quiet(), dp).result.digest, render_functional(s, dp).digest);
}

// Every bit-true regression case recorded and replayed without its scene: the replay's image
// is the recording's and the case's checked-in digest, its --stats JSON byte-identical.
class StreamReplay : public ::testing::TestWithParam<std::string> {};

TEST_P(StreamReplay, ReplayWithoutTheSceneIsBitIdentical) {
  const std::filesystem::path dir = test::bittrue_dir() / GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir());
  TempDir t("cmdstream");
  const Scene s = load_scene(dir / "scene.yaml");
  const pipelines::DatapathConfig dp = test::bittrue_datapath(dir);
  CycleOptions o = quiet();
  o.record = (t.path() / "case.vpcs").string();
  o.stats_json = (t.path() / "rec.json").string();
  const CycleRun rec = run_cycle(s, {}, o, dp);
  CycleOptions r = quiet();
  r.replay = o.record;
  r.stats_json = (t.path() / "rep.json").string();
  const CycleRun rep = replay_cycle(o.record, {}, r);
  EXPECT_EQ(rep.result.codes, rec.result.codes);
  EXPECT_EQ(digest_hex(rep.result.digest), test::read_text(dir / "expected_digest").substr(0, 16));
  EXPECT_EQ(digest_hex(rec.result.digest), test::read_text(dir / "expected_digest").substr(0, 16));
  EXPECT_EQ(test::file_bytes(r.stats_json), test::file_bytes(o.stats_json));
  EXPECT_EQ(rep.report.cycles, rec.report.cycles);
  EXPECT_GT(rec.table_dma_bytes, 0u);
}

INSTANTIATE_TEST_SUITE_P(Cases, StreamReplay, ::testing::ValuesIn(test::bittrue_cases()),
                         [](const auto& info) { return info.param; });

// Space leaping through the stream: the host builds the bitmap and DMAs it (space 12); the
// chip's frame equals the one of a chip driven directly with the host's bitmap, and a replay
// equals the recording. A bitmap left out, cut short or holding a byte other than 0 or 1 is a
// named refusal, and a changed bit changes the frame (the chip reads what the stream says).
TEST(CommandStream, TheSpaceLeapingBitmapTravelsByDma) {
  const Scene s = small();
  sequencer::ChipConfig cfg;
  cfg.space_leaping_block = 4;
  sequencer::Chip direct(s, cfg, pipelines::DatapathConfig{});
  const sequencer::FrameReport dr = direct.run();
  TempDir t{"cmdleap"};
  CycleOptions o = quiet();
  o.record = (t.path() / "leap.vpcs").string();
  const CycleRun a = run_cycle(s, cfg, o);
  EXPECT_EQ(a.result.codes, result_from_codes(direct.image().codes, s, {}).codes);
  EXPECT_EQ(a.report.cycles, dr.cycles);
  EXPECT_LT(a.report.cycles, run_cycle(s, {}, quiet()).report.cycles) << "leaping saves cycles";
  const std::string good = test::file_bytes(o.record);
  const CycleRun b = replay_cycle(o.record, cfg, quiet());
  EXPECT_EQ(b.result.digest, a.result.digest);
  EXPECT_EQ(b.report.cycles, a.report.cycles);
  const Packets p(good);
  const std::size_t k = p.dma(sequencer::DmaSpace::LeapBitmap);
  link::Frame f = p.frames[k];
  const std::size_t bits = f.payload.size() - 12;  // 24x20x18 voxels, blocks of 4: 6x5x5
  ASSERT_EQ(bits, 6u * 5u * 5u);
  auto replay = [&](const std::string& bytes) {
    return replay_cycle(t.write("bad.vpcs", bytes).string(), cfg, quiet());
  };
  // Every bit set: nothing is left out, so the frame takes longer, with the same image.
  for (std::size_t i = 0; i < bits; ++i) f.payload[12 + i] = 1;
  const CycleRun ones = replay(p.with(k, f));
  EXPECT_EQ(ones.result.digest, a.result.digest);
  EXPECT_GT(ones.report.cycles, a.report.cycles);
  f.payload[12 + 7] = 2;
  expect_error("BadTableEntry", {"bitmap byte 7", "is 2"}, [&] { replay(p.with(k, f)); });
  f.payload.resize(12 + bits - 1);
  expect_error("NoTable", {"bitmap", "wholly written"}, [&] { replay(p.with(k, f)); });
  f.payload.resize(12 + bits + 1, 1);
  expect_error("BadDmaAddress", {"space-leaping bitmap", "150 blocks"},
               [&] { replay(p.with(k, f)); });
}

TEST(CommandStream, RegisterMapIsDocumented) {
  // Every register of the map is a row of docs/command-stream.md's table with its address,
  // name and width (the doc and the decoder cannot drift apart).
  const std::string doc = test::read_text(test::source_root() / "docs" / "command-stream.md");
  for (const sequencer::RegisterInfo& r : sequencer::register_map()) {
    const std::string row = fmt::format("| 0x{:03x} | {} | {} |", r.address, r.name, r.width);
    EXPECT_NE(doc.find(row), std::string::npos) << "docs/command-stream.md has no row " << row;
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
    const Packets p(good);
    offsets = p.offsets;
    frames = p.frames;
  }
  // Replays `bytes`; expects the named error.
  void expect(const std::string& bytes, const std::string& code,
              std::initializer_list<std::string> words) {
    CycleOptions r = quiet();
    r.replay = t.write("bad.vpcs", bytes).string();
    expect_error(code, words, [&] { replay_cycle(r.replay, {}, r); });
  }
  std::string with(std::size_t k, const link::Frame& f) { return Packets(good).with(k, f); }
  std::size_t dma(sequencer::DmaSpace space) { return Packets(good).dma(space); }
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
  const std::size_t v = dma(sequencer::DmaSpace::Volume);
  f = frames[v];
  f.payload[4 + 5] = 0x7f;
  expect(with(v, f), "BadDmaAddress", {"fetch units are"});
}

TEST_F(MalformedStream, EachTableDmaFaultIsANamedError) {
  // The first table DMA: classification table 0, the default scene's 4096 entries of 5 bytes
  // at offset 0.
  const std::size_t k = dma(sequencer::DmaSpace::Lut0);
  const link::Frame lut = frames[k];
  ASSERT_EQ(lut.payload.size(), 12u + 4096u * 5u);
  const Packets p(good);
  auto at = [&](std::uint32_t space, std::uint64_t offset, std::size_t bytes) {
    link::Frame f = lut;
    link::PayloadWriter w;
    w.u32(space).u64(offset);
    f.payload.resize(12 + bytes, 0);
    std::copy_n(w.data().begin(), 12, f.payload.begin());
    return with(k, f);
  };
  // No such space; the space-leaping bitmap's on a chip without the unit.
  expect(at(17, 0, 5), "BadDmaSpace",
         {"space 17", "spaces 4..11", "bitmap (space 12)", "spaces 13..16"});
  expect(at(12, 0, 5), "BadDmaSpace", {"space 12", "no space-leaping unit"});
  // The depth unit's buffers: whole entries (4 bytes in spaces 13, 14; 16 in 15, 16).
  expect(at(13, 0, 5), "BadDmaAddress", {"space 13", "whole entries of 4 bytes"});
  expect(at(15, 0, 8), "BadDmaAddress", {"space 15", "whole entries of 16 bytes"});
  // Not whole entries: an offset or a length that is not a multiple of 5 bytes.
  expect(at(4, 3, 5), "BadDmaAddress", {"classification table 0", "whole entries of 5 bytes"});
  expect(at(4, 0, 7), "BadDmaAddress", {"whole entries of 5 bytes"});
  // Past the SRAM: the largest classification SRAM holds 4096 entries (tables.lut_large).
  expect(at(4, 4095 * 5, 10), "BadDmaAddress", {"its SRAM holds 4096 entries"});
  // The table incomplete at RENDER_START: only its first 16 entries written.
  expect(at(4, 0, 16 * 5), "NoTable",
         {"16 entries of the classification table 0", "LUT_SIZE_0", "needs 4096"});
  // Entries past the table's declared size (LUT_SIZE_0 made 256), inside the SRAM.
  expect(p.with_register(sequencer::LUT_SIZE, 256), "BadDmaAddress",
         {"3840 entries of the classification table 0", "past its 256 entries"});
  // A table the programming does not use: leaf 1's (LEAVES = 1), written by a DMA_WRITE in
  // place of the STATUS_READ after the volume.
  {
    std::size_t st = 0;
    while (frames[st].opcode != static_cast<std::uint16_t>(link::Opcode::StatusRead)) ++st;
    link::Frame f = frames[st];
    f.opcode = static_cast<std::uint16_t>(link::Opcode::DmaWrite);
    link::PayloadWriter w;
    w.u32(5).u64(0).u64(0);
    f.payload = w.data();
    f.payload.resize(12 + 5);
    expect(with(st, f), "BadDmaAddress", {"classification table 1", "past its 0 entries (LEAVES)"});
  }
  // An entry wider than its format: alpha 4096 (12 bits).
  {
    link::Frame f = lut;
    f.payload[12 + 3] = 0x00;
    f.payload[12 + 4] = 0x10;
    expect(with(k, f), "BadTableEntry", {"classification table 0 entry 0", "alpha 4096"});
  }
  // Registers the chip's programming cannot use: a signed narrow register out of its range,
  // a permutation that is not one, a field wider than the voxel word.
  expect(p.with_register(sequencer::GM_K_EXP, std::uint64_t(1) << 15), "RegisterRange",
         {"GM_K_EXP", "16 bits, signed"});
  expect(p.with_register(sequencer::PERMUTATION, 0x15), "RegisterRange",
         {"PERMUTATION", "not a permutation"});
  expect(p.with_register(sequencer::FIELD_POS, 9), "RegisterRange", {"FIELD0_POS", "0..0"});
  expect(p.with_register(sequencer::COLOR_FRAC, 31), "BadDatapath", {"color_frac"});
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
