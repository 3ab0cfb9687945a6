#include "testbench/cycle/check/identity_check.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "sequencer/chip.h"
#include "sim/error.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"

namespace vpsim::cycle_check {

using sequencer::ChipConfig;

RecordingPayload::RecordingPayload(int w, int h, bool btf)
    : w_(w),
      btf_(btf),
      h_(std::size_t(w) * std::size_t(h), 1469598103934665603ull),
      last_(std::size_t(w) * std::size_t(h), btf ? 1 << 30 : -1) {}

void RecordingPayload::begin_section(int x0, int y0, int x1, int y1) {
  sx0_ = x0, sy0_ = y0, sx1_ = x1, sy1_ = y1;
  prepared_ = -1;
}

void RecordingPayload::prepare_slice(int zs) {
  prepared_ = zs;
}

bool RecordingPayload::sample(int xs, int ys, int zs) {
  if (zs != prepared_ || xs < sx0_ || xs > sx1_ || ys < sy0_ || ys > sy1_) ++contract_violations;
  const std::size_t i = std::size_t(ys) * std::size_t(w_) + std::size_t(xs);
  if (btf_ ? zs >= last_[i] : zs <= last_[i]) ++out_of_order;
  last_[i] = zs;
  h_[i] = (h_[i] ^ std::uint64_t(zs + 1)) * 1099511628211ull;
  ++samples;
  return false;
}

std::uint64_t RecordingPayload::digest() const {
  std::uint64_t d = 0;
  for (std::size_t i = 0; i < h_.size(); ++i) d += h_[i] * (2 * i + 1);
  return d;
}

std::vector<std::vector<std::string>> configurations() {
  return {
      {},
      {"pipelines=1"},
      {"pipelines=2"},
      {"pipelines=8"},
      {"memory.channels=4"},
      {"memory.channels=16"},
      {"memory.part=DDR-333-6T"},
      {"memory.part=DDR-266-75Z"},
      {"section.width=16", "section.height=16"},
      {"section.width=64", "section.height=64", "buffers.voxel_slice_bytes=393216",
       "buffers.zslice_entries=65536"},
      {"buffers.voxel_slice_bytes=393216", "buffers.slabs_ahead=6"},
      {"memory.scheduler=fcfs"},
      {"memory.row_policy=closed"},
      {"memory.scheduler=fcfs", "memory.row_policy=closed"},
      {"pipelines=1", "memory.channels=4", "memory.part=DDR-333-6T"},
      {"pipelines=8", "memory.channels=16", "section.width=16", "section.height=16"},
      {"pipelines=2", "memory.channels=4", "memory.scheduler=fcfs"},
      {"pipelines=8", "memory.part=DDR-333-6T", "memory.row_policy=closed"},
      {"pipelines=4", "memory.channels=16", "memory.part=DDR-333-6T", "memory.scheduler=fcfs"},
      {"pipelines=2", "section.width=64", "section.height=64", "buffers.voxel_slice_bytes=393216",
       "buffers.zslice_entries=65536", "memory.channels=8"},
      {"pipelines=1", "section.width=16", "section.height=16", "memory.row_policy=closed"},
      {"pipelines=8", "memory.channels=4", "buffers.slabs_ahead=6",
       "buffers.voxel_slice_bytes=393216"},
      {"core_mhz=200", "memory.part=DDR-333-6T", "memory.channels=16"},
      {"voxel_stepper.request_queue=8", "memory.queue_depth=4"},
      {"memory.channels=12"},
      {"pipelines=2", "memory.channels=12", "memory.part=DDR-333-6T"},
      // Back-pressure: one accumulator bank per set, so pipelines stall behind the compositor.
      {"pipelines=8", "buffers.accumulator_banks=1"},
      // Every unit built (gradients fetched and interpolated even when unshaded) and
      // single-ported voxel slice buffers.
      {"units=all", "buffers.voxel_slice_write_ports=1", "buffers.voxel_slice_read_ports=1"},
  };
}

void check_scene(const Scene& s) {
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  const bool btf = s.blend.mode == BlendMode::BackToFront;
  std::uint64_t ref = 0;
  bool first = true;
  for (const auto& o : configurations()) {
    const ChipConfig cfg = ChipConfig::load("", o);
    RecordingPayload rec(s.camera.width, s.camera.height, btf);
    sequencer::Chip chip(s, cfg, pipelines::DatapathConfig{}, rec);
    const auto r = chip.run();
    std::string name;
    for (const auto& k : o) name += k + " ";
    SCOPED_TRACE(s.name + ": " + (name.empty() ? "defaults" : name));
    EXPECT_EQ(rec.samples, f.stats.samples + f.stats.samples_skipped_ert);
    EXPECT_EQ(r.samples, rec.samples);
    EXPECT_EQ(rec.out_of_order, 0u);
    EXPECT_EQ(rec.contract_violations, 0u);
    EXPECT_EQ(r.samples + r.skipped_ert + r.skipped_leap, r.positions);
    if (first) ref = rec.digest();
    EXPECT_EQ(rec.digest(), ref);
    first = false;
  }
}

std::vector<std::filesystem::path> regress_scenes(const std::filesystem::path& root) {
  std::vector<std::filesystem::path> v;
  for (const auto& e : std::filesystem::directory_iterator(root / "testbench" / "regress"))
    if (std::filesystem::exists(e.path() / "scene.yaml")) v.push_back(e.path() / "scene.yaml");
  std::sort(v.begin(), v.end());
  return v;
}

int check_regress_scenes(const std::filesystem::path& root, bool small_only) {
  int ran = 0;
  for (const auto& p : regress_scenes(root)) {
    Scene s;
    try {
      s = load_scene(p);
    } catch (const Error& e) {
      if (e.code() == "FileNotFound" || e.code() == "MissingFile" ||
          std::string(e.what()).find("not found") != std::string::npos)
        continue;  // data absent: the data tests report it
      throw;
    }
    if (small_only && std::uint64_t(s.camera.width) * std::uint64_t(s.camera.height) > 128 * 128)
      continue;
    check_scene(s);
    ++ran;
  }
  return ran;
}

}  // namespace vpsim::cycle_check
