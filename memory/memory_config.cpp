#include "memory/memory_config.h"

#include "sim/error.h"
#include "sim/params.h"

namespace vpsim::memory {

MemoryConfig MemoryConfig::from_params(const Params& p) {
  MemoryConfig c;
  c.channels = p.get<int>("channels", 8, {"memory channels (any count)", "channels", 1, 64});
  c.part = ddr_part_from_params(p);
  c.part.width_bits =
      p.get<int>("channel_width", 16, {"data bus width of one channel", "bits", 8, 64});
  c.burst_length = p.get<int>("burst_length", 8, {"DDR burst length (2, 4 or 8)", "beats", 2, 8});
  if (c.burst_length != 2 && c.burst_length != 4 && c.burst_length != 8)
    fail("BadParam", "memory.burst_length = {} is not 2, 4 or 8", c.burst_length);
  c.address_map = p.choice("address_map", default_address_map(), {"ro-ba-co-ch", "ro-ba^ro-co-ch"},
                           {"physical address map"});
  c.controller.queue_depth =
      p.get<int>("queue_depth", 16, {"request queue depth per channel", "requests", 1, 4096});
  c.controller.refresh = p.get<bool>("refresh", true, {"AUTO REFRESH every tREFI"});
  c.controller.scheduler =
      p.choice("scheduler", "fr-fcfs", {"fr-fcfs", "fcfs"}, {"request scheduler"});
  c.controller.row_policy = p.choice("row_policy", "open", {"open", "closed"}, {"row policy"});
  return c;
}

MapGeometry MemoryConfig::geometry() const {
  MapGeometry g;
  g.channels = channels;
  g.banks = part.banks;
  g.rows = part.rows;
  g.columns = part.columns;
  g.bytes_per_column = part.bytes_per_beat();
  g.burst_length = burst_length;
  return g;
}

double MemoryConfig::peak_gbs() const {
  return double(channels) * double(part.bytes_per_beat()) * 2.0 / (double(part.tck_ps) * 1e-12) *
         1e-9;
}

}  // namespace vpsim::memory
