#include "sequencer/command_processor.h"

#include <algorithm>

#include "sim/error.h"
#include "sim/host_time.h"

namespace vpsim::sequencer {

namespace {
struct RegisterInfo {
  std::uint32_t address;
  const char* name;
  int width;  // bits
  bool is_signed;
  const char* format;  // fixed-point format, as docs/command-stream.md writes it
  bool writable;
};

// Map order = index into CommandProcessor::regs_. Positions: S44.20 (position_frac 20), depth
// S24.40 (depth_frac 40), both 64-bit two's complement (docs/datapath.md rows 5 and 7).
const std::vector<RegisterInfo> kMap = {
    {0x000, "ID", 64, false, "U64.0", false},
    {0x008, "STATUS", 64, false, "U64.0", false},
    {0x100, "ORIGIN_XV", 64, true, "S44.20", true},
    {0x108, "ORIGIN_YV", 64, true, "S44.20", true},
    {0x110, "ORIGIN_ZV", 64, true, "S44.20", true},
    {0x118, "DXV_XS", 64, true, "S44.20", true},
    {0x120, "DXV_YS", 64, true, "S44.20", true},
    {0x128, "DXV_ZS", 64, true, "S44.20", true},
    {0x130, "DYV_XS", 64, true, "S44.20", true},
    {0x138, "DYV_YS", 64, true, "S44.20", true},
    {0x140, "DYV_ZS", 64, true, "S44.20", true},
    {0x148, "DZV_ZS", 64, true, "S44.20", true},
    {0x150, "DEPTH0", 64, true, "S24.40", true},
    {0x158, "DDEPTH_XS", 64, true, "S24.40", true},
    {0x160, "DDEPTH_YS", 64, true, "S24.40", true},
    {0x168, "DDEPTH_ZS", 64, true, "S24.40", true},
    {0x170, "FAR_DEPTH", 32, false, "U32.0 (low depth_bits used)", true},
    {0x200, "BORDER_MODE", 1, false, "0 value, 1 edge", true},
    {0x300, "CROP_ENABLE", 1, false, "0 off, 1 on", true},
    {0x308, "CROP_LO_X", 64, true, "S44.20", true},
    {0x310, "CROP_LO_Y", 64, true, "S44.20", true},
    {0x318, "CROP_LO_Z", 64, true, "S44.20", true},
    {0x320, "CROP_HI_X", 64, true, "S44.20", true},
    {0x328, "CROP_HI_Y", 64, true, "S44.20", true},
    {0x330, "CROP_HI_Z", 64, true, "S44.20", true},
};

// The DatapathSetup field of each writable register (same order as kMap from index 2).
std::vector<std::int64_t*> fields(DatapathSetup& s) {
  return {&s.ox,  &s.oy,  &s.oz, &s.dxx, &s.dxy, &s.dxz, &s.dyx,     &s.dyy,
          &s.dyz, &s.dzz, &s.d0, &s.dDx, &s.dDy, &s.dDz, &s.far_code};
}
constexpr std::size_t kFirstField = 2;
constexpr std::size_t kBorder = 17, kCrop = 18, kCropLo = 19;

std::size_t index_of(std::uint32_t address) {
  for (std::size_t i = 0; i < kMap.size(); ++i)
    if (kMap[i].address == address) return i;
  return kMap.size();
}
}  // namespace

std::vector<std::pair<std::uint32_t, std::uint64_t>> registers_of(const DatapathSetup& setup) {
  DatapathSetup s = setup;
  std::vector<std::pair<std::uint32_t, std::uint64_t>> out;
  const std::vector<std::int64_t*> f = fields(s);
  for (std::size_t i = 0; i < f.size(); ++i)
    out.emplace_back(kMap[kFirstField + i].address, static_cast<std::uint64_t>(*f[i]));
  out.emplace_back(kMap[kBorder].address, s.border_edge ? 1 : 0);
  out.emplace_back(kMap[kCrop].address, s.crop ? 1 : 0);
  for (int k = 0; k < 6; ++k)
    out.emplace_back(kMap[kCropLo + std::size_t(k)].address,
                     static_cast<std::uint64_t>(k < 3 ? s.crop_lo[k] : s.crop_hi[k - 3]));
  return out;
}

CommandProcessor::CommandProcessor(const Scene& scene, const ChipConfig& cfg,
                                   const pipelines::DatapathConfig& dp)
    : scene_(scene), cfg_(cfg), setup_(chip_setup(scene, dp)), regs_(kMap.size(), 0) {
  regs_[0] = kChipId;
  for (const auto& [a, v] : registers_of(setup_)) regs_[index_of(a)] = v;
  const Volume& vol = *scene.volume;
  grid_ = make_fetch_grid(vol.dims, vol.word_bits,
                          static_cast<int>(cfg.memory.geometry().burst_bytes()));
  const std::uint64_t units =
      std::uint64_t(grid_.units[0]) * std::uint64_t(grid_.units[1]) * std::uint64_t(grid_.units[2]);
  volume_.assign(units * std::uint64_t(grid_.unit_bytes), 0);
  unit_written_.assign(units, false);
}

CommandProcessor::~CommandProcessor() = default;

Chip& CommandProcessor::chip() {
  if (!chip_) fail("NotStarted", "the chip has not run a frame (no RENDER_START)");
  return *chip_;
}

void CommandProcessor::write_register(std::uint32_t address, std::uint64_t value) {
  const std::size_t i = index_of(address);
  if (i == kMap.size())
    fail("BadRegister", "WRITE_REG to address 0x{:03x}: no register there (docs/command-stream.md)",
         address);
  const RegisterInfo& r = kMap[i];
  if (!r.writable)
    fail("BadRegister", "WRITE_REG to {} (0x{:03x}): the register is read-only", r.name, address);
  if (chip_)
    fail("BadSequence", "WRITE_REG to {} after RENDER_START: one frame per stream", r.name);
  if (r.width < 64 && (value >> r.width) != 0)
    fail("RegisterRange", "WRITE_REG {} (0x{:03x}) = 0x{:x}: the register has {} bits", r.name,
         address, value, r.width);
  regs_[i] = value;
}

void CommandProcessor::dma_write(link::PayloadReader& p) {
  const std::uint32_t space = p.u32("DMA space");
  const std::uint64_t addr = p.u64("DMA address");
  const std::size_t n = p.left();
  const std::uint8_t* data = p.bytes(n, "DMA data");
  if (space != static_cast<std::uint32_t>(DmaSpace::Volume))
    fail("BadDmaSpace", "DMA_WRITE to space {}: only the volume (space {}) is written by DMA",
         space, static_cast<std::uint32_t>(DmaSpace::Volume));
  if (chip_) fail("BadSequence", "DMA_WRITE of the volume after RENDER_START");
  const std::uint64_t ub = std::uint64_t(grid_.unit_bytes);
  if (addr % ub || n % ub)
    fail("BadDmaAddress",
         "DMA_WRITE of {} bytes at volume offset {}: whole fetch units of {} bytes", n, addr, ub);
  if (addr > volume_.size() || n > volume_.size() - addr)
    fail(
        "BadDmaAddress",
        "DMA_WRITE of {} bytes at volume offset {}: the volume's {}x{}x{} fetch units are {} bytes",
        n, addr, grid_.units[0], grid_.units[1], grid_.units[2], volume_.size());
  std::copy_n(data, n, volume_.begin() + static_cast<std::ptrdiff_t>(addr));
  for (std::uint64_t u = addr / ub; u < (addr + n) / ub; ++u)
    if (!unit_written_[u]) {
      unit_written_[u] = true;
      ++units_written_;
    }
  if (units_written_ == unit_written_.size()) status_ |= kStatusVolume;
  dma_written_ += n;
}

void CommandProcessor::start() {
  if (chip_) fail("BadSequence", "a second RENDER_START: one frame per stream");
  if (!(status_ & kStatusVolume))
    fail("NoVolume", "RENDER_START before the volume was loaded: {} of {} fetch units written",
         units_written_, unit_written_.size());
  DatapathSetup s = setup_;
  const std::vector<std::int64_t*> f = fields(s);
  for (std::size_t i = 0; i < f.size(); ++i)
    *f[i] = static_cast<std::int64_t>(regs_[kFirstField + i]);
  s.border_edge = regs_[kBorder] != 0;
  s.crop = regs_[kCrop] != 0;
  for (int k = 0; k < 3; ++k) {
    s.crop_lo[k] = static_cast<std::int64_t>(regs_[kCropLo + std::size_t(k)]);
    s.crop_hi[k] = static_cast<std::int64_t>(regs_[kCropLo + 3 + std::size_t(k)]);
  }
  chip_ = std::make_unique<Chip>(scene_, cfg_, std::move(s));
  if (before_frame) before_frame(*chip_);
  const std::uint64_t ub = std::uint64_t(grid_.unit_bytes);
  const auto& u = grid_.units;
  chip_->load([&](int x, int y, int z) {
    const std::uint64_t i =
        (std::uint64_t(z) * std::uint64_t(u[1]) + std::uint64_t(y)) * std::uint64_t(u[0]) +
        std::uint64_t(x);
    return volume_.data() + i * ub;
  });
  const HostTimer t;
  report_ = chip_->run(vcd, progress);
  frame_cpu_ = t.cpu();
  frame_wall_ = t.wall();
  status_ |= kStatusDone;
}

std::vector<std::uint8_t> CommandProcessor::dma_read(link::PayloadReader& p) {
  const std::uint32_t space = p.u32("DMA space");
  const std::uint64_t addr = p.u64("DMA address");
  const std::uint32_t n = p.u32("DMA length");
  if (!chip_ || !done()) fail("BadSequence", "DMA_READ before the frame ran");
  if (n > link::kMaxPayload - 4)
    fail("BadLength", "DMA_READ of {} bytes: at most {} per packet", n, link::kMaxPayload - 4);
  const HostDriver& b = chip_->board();
  const memory::BlockLayout* l = nullptr;
  if (space == static_cast<std::uint32_t>(DmaSpace::Colour)) l = &b.image_layout();
  if (space == static_cast<std::uint32_t>(DmaSpace::Depth)) l = &b.depth_layout();
  if (!l)
    fail("BadDmaSpace", "DMA_READ from space {}: the colour (2) and depth (3) buffers are read",
         space);
  // Stamp-ordered space: stamp (sx, sy) at (sy * nx + sx) * block_bytes.
  const memory::BlockGrid& g = l->grid();
  const std::uint64_t total =
      std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(g.block_bytes);
  if (addr > total || n > total - addr)
    fail("BadDmaAddress", "DMA_READ of {} bytes at {}: the buffer is {} bytes", n, addr, total);
  std::vector<std::uint8_t> out = b.read_stamps(*l, addr, n);
  return out;
}

std::vector<std::uint8_t> CommandProcessor::execute(const link::Frame& f) {
  link::PayloadReader p(f);
  link::PayloadWriter w;
  switch (static_cast<link::Opcode>(f.opcode)) {
    case link::Opcode::WriteReg:
      if (p.left() == 0 || p.left() % 12)
        fail("Truncated",
             "WRITE_REG packet {}: {} payload bytes are not (u32 address, u64 value) pairs",
             f.sequence, p.left());
      while (p.left()) {
        const std::uint32_t a = p.u32("register address");
        write_register(a, p.u64("register value"));
      }
      break;
    case link::Opcode::DmaWrite:
      dma_write(p);
      break;
    case link::Opcode::RenderStart:
      start();
      break;
    case link::Opcode::StatusRead:
      w.u64(status_).u64(regs_[0]);  // STATUS, ID
      break;
    case link::Opcode::DmaRead:
      return dma_read(p);
    case link::Opcode::CounterRead: {
      const std::string j = chip().stats().to_json_string(chip().frame_stats(), -1);
      w.bytes(reinterpret_cast<const std::uint8_t*>(j.data()), j.size());
      break;
    }
    case link::Opcode::End:
      break;
    default:
      fail("UnknownOpcode", "opcode 0x{:04x}", f.opcode);
  }
  if (p.left() && f.opcode != static_cast<std::uint16_t>(link::Opcode::DmaWrite))
    fail("BadLength", "{} packet {}: {} unexpected payload bytes", link::opcode_name(f.opcode),
         f.sequence, p.left());
  return std::move(w.data());
}

}  // namespace vpsim::sequencer
