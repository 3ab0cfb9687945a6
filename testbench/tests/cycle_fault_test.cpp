// The cycle = functional identity can fail: each fault the chip model can be built with
// (sequencer::ChipFaults, reachable from C++ only) breaks one data movement, and the check
// must catch it. Each fault is run twice: as built (the first model error stops the frame
// with Error("ModelError") naming the unit, the cycle and what the word held, or the board
// memory's UnwrittenMemory naming the address) and with keep_going (model errors counted,
// the frame finished), where the image read back from board memory must differ from the
// functional image; the differing pixels are printed.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>

#include "sequencer/chip.h"
#include "sim/error.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

using sequencer::ChipConfig;
using sequencer::ChipFaults;

// Shaded, front to back with early termination: every unit of the data path is in use.
Scene fault_scene() {
  return default_scene({"volume.phantom.size=[64,64,64]", "camera.image=[96,96]",
                        "early_ray_termination.enabled=true",
                        "early_ray_termination.threshold=0.9"});
}

struct Outcome {
  std::string error_code, error;   // as built: the refusal
  std::uint64_t model_errors = 0;  // keep_going: errors counted
  std::uint64_t differing = 0;     // keep_going: pixels whose codes differ from functional
  std::string first_pixels;        // the first few of them
};

Outcome run_fault(const Scene& s, std::vector<std::string> hw,
                  const std::function<void(ChipFaults&)>& set) {
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  ChipConfig cfg = ChipConfig::load("", hw);
  set(cfg.faults);
  Outcome o;
  try {
    run_cycle(s, cfg, quiet);
  } catch (const Error& e) {
    o.error_code = e.code();
    o.error = e.what();
  }
  cfg.faults.keep_going = true;
  try {
    const CycleRun r = run_cycle(s, cfg, quiet);
    const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
    o.model_errors = r.model_errors;
    const int w = s.camera.width;
    for (std::size_t i = 0; i < f.codes.size() / 5; ++i) {
      bool differs = false;
      for (int k = 0; k < 5; ++k) differs |= f.codes[5 * i + k] != r.result.codes[5 * i + k];
      if (!differs) continue;
      if (o.differing++ < 4) o.first_pixels += fmt::format(" ({}, {})", int(i) % w, int(i) / w);
    }
  } catch (const Error& e) {
    // Some faults leave nothing to go on with (a read of board memory never written).
    if (o.error_code.empty()) o.error_code = e.code(), o.error = e.what();
  }
  return o;
}

void report(const char* fault, const Outcome& o) {
  std::printf("%s: %s [%s]; keep going: %llu model errors, %llu pixels differ%s\n", fault,
              o.error.substr(0, 160).c_str(), o.error_code.c_str(),
              (unsigned long long)o.model_errors, (unsigned long long)o.differing,
              o.first_pixels.c_str());
}

TEST(CycleFault, NoFaultNoError) {
  const Scene s = fault_scene();
  const Outcome o = run_fault(s, {}, [](ChipFaults&) {});
  EXPECT_EQ(o.error_code, "");
  EXPECT_EQ(o.model_errors, 0u);
  EXPECT_EQ(o.differing, 0u);
}

TEST(CycleFault, SlabReleasedOneSlabEarly) {
  const Outcome o =
      run_fault(fault_scene(), {}, [](ChipFaults& f) { f.release_slab_early = true; });
  report("slab released one slab early", o);
  EXPECT_EQ(o.error_code, "ModelError");
  EXPECT_NE(o.error.find("z-interpolator"), std::string::npos) << o.error;
  EXPECT_GT(o.model_errors, 0u);
  EXPECT_GT(o.differing, 0u);
}

TEST(CycleFault, BurstConsumedOneCycleBeforeItCompletes) {
  // Only a z-interpolator that waits for the last burst of a slab it reads can read early, so
  // the view must be memory-bound (on a compute-bound one, slabs arrive long before they are
  // read and the fault does nothing: docs/cycle-model.md).
  // Marschner-Lobb: non-zero nearly everywhere, so that a word read before it was written
  // (zero) differs from the data it should have held.
  const Scene s =
      default_scene({"volume.phantom.kind=marschner-lobb", "volume.phantom.size=[96,96,96]",
                     "volume.phantom.bits=16", "camera.image=[80,80]", "camera.azimuth=5",
                     "camera.elevation=3", "z_sampling=1.3", "early_ray_termination.enabled=true",
                     "early_ray_termination.threshold=0.9"});
  const Outcome o = run_fault(s, {}, [](ChipFaults& f) { f.consume_burst_early = true; });
  report("burst consumed one cycle early", o);
  EXPECT_EQ(o.error_code, "ModelError");
  EXPECT_NE(o.error.find("never written"), std::string::npos) << o.error;
  EXPECT_GT(o.model_errors, 0u);
  EXPECT_GT(o.differing, 0u);
}

TEST(CycleFault, ZSliceDoubleBufferSwappedOneSliceLate) {
  // Late in the first section, where its rays cross the phantom (early slices are empty).
  const Outcome o = run_fault(fault_scene(), {}, [](ChipFaults& f) { f.zslice_swap_late = 70; });
  report("z-slice double buffer swapped one slice late", o);
  EXPECT_EQ(o.error_code, "ModelError");
  EXPECT_NE(o.error.find("z-slice half"), std::string::npos) << o.error;
  EXPECT_GT(o.model_errors, 0u);
  EXPECT_GT(o.differing, 0u);
}

TEST(CycleFault, AccumulatorReadBeforeWrite) {
  // 4x4-ray sections: a ray's next sample comes round before its previous one has left the
  // compositor, which the interlock normally holds back.
  const Outcome o = run_fault(fault_scene(), {"section.width=4", "section.height=4"},
                              [](ChipFaults& f) { f.accumulator_read_before_write = true; });
  report("accumulator read before write", o);
  EXPECT_EQ(o.error_code, "ModelError");
  EXPECT_NE(o.error.find("read before write"), std::string::npos) << o.error;
  EXPECT_GT(o.model_errors, 0u);
  EXPECT_GT(o.differing, 0u);
}

TEST(CycleFault, FetchAddressBitFlipped) {
  // Address bits (docs/memory.md, map ro-ba^ro-co-ch, 8 channels): 0-3 byte in the burst,
  // 4-6 channel, then column, bank, row. A channel bit reads another channel's burst at the
  // same local offset: another mini-block of the volume (wrong data, no error the chip can
  // see) or a burst never written (UnwrittenMemory). Either way the check sees it.
  for (const int bit : {4, 6, 14}) {
    SCOPED_TRACE("bit " + std::to_string(bit));
    const Outcome o =
        run_fault(fault_scene(), {}, [bit](ChipFaults& f) { f.fetch_address_bit = bit; });
    report(("fetch address bit " + std::to_string(bit) + " flipped").c_str(), o);
    EXPECT_TRUE(o.differing > 0 || o.error_code == "UnwrittenMemory" ||
                o.error_code == "BadAddress")
        << o.error_code << ": " << o.error;
  }
}

}  // namespace
}  // namespace vpsim
