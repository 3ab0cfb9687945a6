#include "sequencer/host/stream_host.h"

#include <algorithm>

#include "memory/layout/block_layout.h"
#include "sequencer/register_map.h"
#include "sequencer/space_leaping.h"
#include "sim/error.h"

namespace vpsim::sequencer {

namespace {
std::uint64_t status(link::HostLink& l) {
  const std::vector<std::uint8_t> d = l.call(link::Opcode::StatusRead);
  if (d.size() != 16) fail("BadResponse", "STATUS_READ returned {} bytes, not 16", d.size());
  std::uint64_t v[2] = {0, 0};
  for (int i = 0; i < 16; ++i) v[i / 8] |= std::uint64_t(d[std::size_t(i)]) << (8 * (i % 8));
  if (v[1] != kChipId)
    fail("WrongChip",
         "the chip's ID register is 0x{:016x}; this host speaks to 0x{:016x} (VP10, "
         "stream version 1)",
         v[1], kChipId);
  return v[0];
}

// The host's tables of `setup` as the DMA spaces carry them (docs/command-stream.md, "DMA
// spaces"): one buffer per table space, empty for a table the programming does not use.
std::vector<std::vector<std::uint8_t>> table_bytes(const DatapathSetup& setup) {
  std::vector<std::vector<std::uint8_t>> out(kLastTableSpace - kFirstTableSpace + 1);
  auto put = [](std::vector<std::uint8_t>& b, std::uint64_t v, int bytes) {
    for (int k = 0; k < bytes; ++k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
  };
  for (int l = 0; l < setup.leaves; ++l) {
    const ClassTable& t = l == 0 ? setup.cls.table : setup.cls.more[std::size_t(l - 1)].table;
    for (const ClassTable::Entry& e : t.entries)
      put(out[std::size_t(l)],
          std::uint64_t(e.r) | std::uint64_t(e.g) << 8 | std::uint64_t(e.b) << 16 |
              std::uint64_t(std::min<int>(e.a, 4095)) << 24,
          kTableEntryBytes[l]);
  }
  if (setup.correct)
    for (std::int64_t v : setup.opacity.table()) put(out[4], std::uint64_t(v), kTableEntryBytes[4]);
  if (setup.need_magnitude)
    for (std::int64_t v : setup.gmu.table()) put(out[5], std::uint64_t(v), kTableEntryBytes[5]);
  if (setup.shade)
    for (const pipelines::Reflectance& t : setup.rmap.texels()) {
      put(out[6], std::uint64_t(t.kd), kTableEntryBytes[6]);
      put(out[7], std::uint64_t(t.ks), kTableEntryBytes[7]);
    }
  return out;
}

std::vector<std::uint8_t> read_buffer(link::HostLink& l, DmaSpace space, std::uint64_t bytes) {
  std::vector<std::uint8_t> out;
  out.reserve(bytes);
  for (std::uint64_t a = 0; a < bytes; a += kDmaChunk) {
    const std::uint32_t n =
        static_cast<std::uint32_t>(std::min<std::uint64_t>(kDmaChunk, bytes - a));
    link::PayloadWriter w;
    w.u32(static_cast<std::uint32_t>(space)).u64(a).u32(n);
    const std::vector<std::uint8_t> d = l.call(link::Opcode::DmaRead, std::move(w.data()));
    if (d.size() != n)
      fail("BadResponse", "DMA_READ of {} bytes at {} returned {}", n, a, d.size());
    out.insert(out.end(), d.begin(), d.end());
  }
  return out;
}
}  // namespace

StreamFrame stream_frame(link::HostLink& l, const Scene& scene, const DatapathSetup& setup,
                         const ChipConfig& cfg) {
  StreamFrame fr;
  // Registers, in one packet.
  const Volume& vol = *scene.volume;
  link::PayloadWriter regs;
  for (const auto& [a, v] : registers_of(setup, VolumeFormat{vol.dims, vol.word_bits}))
    regs.u32(a).u64(v);
  l.post(link::Opcode::WriteReg, std::move(regs.data()));

  // A table's buffer into DMA space `space`, in packets of at most kDmaChunk bytes of whole
  // entries of `eb` bytes.
  auto dma_table = [&](std::uint32_t space, const std::vector<std::uint8_t>& b, std::size_t eb) {
    const std::size_t chunk = kDmaChunk / eb * eb;
    for (std::size_t a = 0; a < b.size(); a += chunk) {
      const std::size_t n = std::min(chunk, b.size() - a);
      link::PayloadWriter w;
      w.u32(space).u64(a).bytes(b.data() + a, n);
      fr.table_bytes += n;
      l.post(link::Opcode::DmaWrite, std::move(w.data()));
    }
  };
  const std::vector<std::vector<std::uint8_t>> tables = table_bytes(setup);
  for (std::size_t t = 0; t < tables.size(); ++t)
    dma_table(kFirstTableSpace + std::uint32_t(t), tables[t], std::size_t(kTableEntryBytes[t]));
  // The depth unit's buffers it reads: one entry per pixel (u32 words, little-endian).
  {
    const DepthInputs in = depth_inputs(scene, setup);
    for (int b = 0; b < 4; ++b) {
      if (!in.used(b)) continue;
      std::vector<std::uint8_t> bytes;
      auto put = [&](std::uint32_t v) {
        for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
      };
      if (b < 2)
        for (const std::uint32_t v : in.depth[b]) put(v);
      else
        for (const std::int64_t v : b == 2 ? in.colour_in : in.colour_back)
          put(static_cast<std::uint32_t>(v));
      dma_table(kFirstDepthSpace + std::uint32_t(b), bytes, std::size_t(kDepthInputPixelBytes[b]));
    }
  }
  // Space leaping: the host builds the bitmap for this volume and these tables (one byte per
  // block).
  if (cfg.space_leaping_block > 0)
    dma_table(static_cast<std::uint32_t>(DmaSpace::LeapBitmap),
              build_leap_bitmap(vol, setup, cfg.space_leaping_block).bits, 1);

  // The volume as fetch units, x fastest, in packets of whole units.
  const FetchGrid g = make_fetch_grid(vol.dims, vol.word_bits,
                                      static_cast<int>(cfg.memory.geometry().burst_bytes()));
  const std::size_t ub = static_cast<std::size_t>(g.unit_bytes);
  const std::size_t per = std::max<std::size_t>(1, kDmaChunk / ub);
  std::vector<std::uint8_t> unit(ub);
  link::PayloadWriter w;
  std::uint64_t offset = 0, in_packet = 0;
  auto flush = [&] {
    if (!in_packet) return;
    fr.volume_bytes += w.data().size() - 12;
    l.post(link::Opcode::DmaWrite, std::move(w.data()));
    w = link::PayloadWriter();
    offset += in_packet * ub;
    in_packet = 0;
  };
  for (int z = 0; z < g.units[2]; ++z)
    for (int y = 0; y < g.units[1]; ++y)
      for (int x = 0; x < g.units[0]; ++x) {
        if (!in_packet) w.u32(static_cast<std::uint32_t>(DmaSpace::Volume)).u64(offset);
        fetch_unit_bytes(g, vol, x, y, z, unit.data());
        w.bytes(unit.data(), ub);
        if (++in_packet == per) flush();
      }
  flush();
  if (!(status(l) & kStatusVolume))
    fail("BadResponse", "the chip's STATUS does not show the volume loaded after its DMA");

  l.post(link::Opcode::RenderStart, {});
  if (!(status(l) & kStatusDone))
    fail("BadResponse", "the chip's STATUS does not show the frame done");

  // Read-back: colour and depth stamps, unpacked into pixels.
  const PixelFormat pixel = PixelFormat::of(setup.cfg, scene.blend.mode == BlendMode::SumAndCount);
  const int width = setup.view.last_column, height = setup.view.last_row;
  const memory::BlockGrid cg = memory::image_grid(width, height, 8 * pixel.bytes);
  const memory::BlockGrid dg = memory::image_grid(width, height, 32);
  const auto bytes = [](const memory::BlockGrid& b) {
    return std::uint64_t(b.nx) * std::uint64_t(b.ny) * std::uint64_t(b.block_bytes);
  };
  const std::vector<std::uint8_t> colour = read_buffer(l, DmaSpace::Colour, bytes(cg));
  const std::vector<std::uint8_t> depth = read_buffer(l, DmaSpace::Depth, bytes(dg));
  fr.image = unpack_stamps(colour, cg, depth, dg, width, height, pixel, setup.cfg.depth_bits);
  // The depth buffers the chip wrote back (same stamp format as the depth buffer's).
  for (int k = 0; k < 2; ++k)
    if (setup.depth.writes(k))
      fr.depth_written[k] = unpack_depth_stamps(
          read_buffer(l, static_cast<DmaSpace>(kFirstDepthSpace + std::uint32_t(k)), bytes(dg)), dg,
          width, height, setup.cfg.depth_bits);
  const std::vector<std::uint8_t> j = l.call(link::Opcode::CounterRead);
  fr.counters_json.assign(j.begin(), j.end());
  l.call(link::Opcode::End);
  return fr;
}

}  // namespace vpsim::sequencer
