// Identity checks of the cycle model against the functional one, for the tests: a payload
// that records, per ray, the sequence of slices it receives; the architectural
// configurations the identity must hold over; and a scene check that runs the chip over all
// of them (gtest assertions).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sequencer/datapath_payload.h"
#include "sim/scene.h"

namespace vpsim::cycle_check {

// Per ray: the slices in the order the payload received them.
class RecordingPayload final : public sequencer::DatapathPayload {
 public:
  RecordingPayload(int w, int h, bool btf);
  const char* name() const override { return "recording"; }
  void begin_section(int x0, int y0, int x1, int y1) override;
  void prepare_slice(int zs) override;
  bool sample(int xs, int ys, int zs) override;
  std::uint64_t digest() const;
  std::uint64_t samples = 0, out_of_order = 0;
  // Samples outside the current section or of a slice other than the last one prepared.
  std::uint64_t contract_violations = 0;

 private:
  int w_;
  bool btf_;
  std::vector<std::uint64_t> h_;
  std::vector<int> last_;
  int sx0_ = 0, sy0_ = 0, sx1_ = -1, sy1_ = -1, prepared_ = -1;
};

// 26 configurations: pipelines 1, 2, 4, 8; channels 4, 8, 12, 16; DDR-266 -75E/-75Z and DDR-333;
// sections 16, 32, 64; two buffer sizes; both schedulers and row policies.
std::vector<std::vector<std::string>> configurations();

// For every configuration: the chip hands the payload exactly the functional model's
// inside samples, each once, every ray in slice order, with the same per-ray digest.
void check_scene(const Scene& s);

// The regression scenes under testbench/regress (scene.yaml paths), sorted.
std::vector<std::filesystem::path> regress_scenes(const std::filesystem::path& root);

// Checks every regression scene whose data is present (only those of at most 128² pixels
// when small_only); returns how many ran.
int check_regress_scenes(const std::filesystem::path& root, bool small_only);

}  // namespace vpsim::cycle_check
