// The cycle model behaves like hardware: compute-bound sections sustain one sample per
// pipeline per cycle, the image 2x coarser than the volume is memory-bound (DDR busy > 90%,
// cycles scale with the channels), early ray termination ends sections and saves cycles and
// bytes (with the image identical to the functional one), terminated samples cost their
// examination slots, a mis-sized buffer is a deadlock report (not a hang), and
// configurations that cannot fit or name unknown keys are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "sequencer/chip.h"
#include "sim/error.h"
#include "testbench/cycle/cycle.h"
#include "testbench/functional/functional.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

using sequencer::Cause;
using sequencer::Chip;
using sequencer::ChipConfig;

Scene scene_with(std::vector<std::string> o) {
  return default_scene(o);
}

// 128³ 16-bit volume onto 100² pixels: 1.95 voxels per pixel, the hardware's limit.
Scene memory_bound_scene() {
  return scene_with({"volume.phantom.size=[128,128,128]", "volume.phantom.bits=16",
                     "camera.image=[100,100]", "shading.enabled=false",
                     "classification.order=interpolate_first", "camera.azimuth=0",
                     "camera.elevation=0", "z_sampling=1"});
}

// 64³ 8-bit volume onto 160² pixels: far finer than the volume, little voxel traffic.
Scene compute_bound_scene() {
  return scene_with({"volume.phantom.size=[64,64,64]", "camera.image=[160,160]",
                     "shading.enabled=false", "classification.order=interpolate_first"});
}

ChipConfig config(std::vector<std::string> o = {}) {
  return ChipConfig::load("", o);
}

sequencer::FrameReport run(const Scene& s, const ChipConfig& cfg,
                           std::unique_ptr<Chip>* keep = nullptr) {
  auto chip = std::make_unique<Chip>(s, cfg, pipelines::DatapathConfig{});
  const auto r = chip->run();
  if (keep) *keep = std::move(chip);
  return r;
}

// The figures docs/cycle-model.md quotes ("Measured behaviour", "Deadlock limit") are
// asserted where they are measured. Tolerance: the model is deterministic — integer cycles of a
// fixed scene and configuration, no random input, no host time in any figure — so a figure is
// exactly what the doc says to the precision the doc quotes it: counts exactly, and a
// decimal to half a unit of its last quoted digit (the doc's rounding). A model change that
// moves one updates the doc and this test together.
void expect_quoted(double measured, double quoted, double half_unit, const std::string& what) {
  EXPECT_LE(std::abs(measured - quoted), half_unit * (1 + 1e-12))
      << what << ": measured " << fmt::format("{:.6g}", measured) << ", docs/cycle-model.md quotes "
      << quoted;
}

// Pipeline busy fraction over the cycles the pipelines spent inside sections (everything
// but section switches and idle time).
double in_section_rate(const Chip& c) {
  double busy = 0, in = 0;
  for (const auto& p : c.sample_stepper().pipeline) {
    busy += double(p[Cause::Busy]);
    in += double(p.total() - p[Cause::SectionSwitch] - p[Cause::Idle]);
  }
  return in > 0 ? busy / in : 0.0;
}

TEST(CycleTiming, ComputeBoundSustainsOneSamplePerPipelinePerCycle) {
  std::unique_ptr<Chip> chip;
  const auto r = run(compute_bound_scene(), config(), &chip);
  const double rate = in_section_rate(*chip);
  std::printf(
      "compute-bound: %.4f of 4 pipelines x 1 sample/cycle inside sections, %.4f overall, "
      "DDR %.1f%% busy\n",
      rate, r.samples_per_cycle / 4, 100 * r.ddr_utilisation);
  EXPECT_GE(rate, 0.95);
  EXPECT_LT(r.ddr_utilisation, 0.5);
  // "0.985 of 4 samples/cycle inside sections, DDR data bus 12.9 % busy"
  expect_quoted(rate, 0.985, 0.0005, "compute-bound pipeline rate inside sections");
  expect_quoted(100 * r.ddr_utilisation, 12.9, 0.05, "compute-bound DDR busy %");
}

TEST(CycleTiming, MemoryBoundScalesWithChannels) {
  const Scene s = memory_bound_scene();
  const auto r8 = run(s, config());
  const auto r4 = run(s, config({"memory.channels=4"}));
  // 16 channels deliver up to 2.1 bursts per core cycle, more than the default two write
  // ports of the voxel slice buffer take (that limit is its own test below): widen them.
  const auto r16 = run(s, config({"memory.channels=16", "buffers.voxel_slice_write_ports=4"}));
  std::printf(
      "memory-bound: 8 ch %llu cycles (%.3f samples/cycle, DDR %.1f%% busy); 4 ch %llu "
      "(x%.3f); 16 ch %llu (x%.3f, %.3f samples/cycle)\n",
      (unsigned long long)r8.cycles, r8.samples_per_cycle, 100 * r8.ddr_utilisation,
      (unsigned long long)r4.cycles, double(r4.cycles) / double(r8.cycles),
      (unsigned long long)r16.cycles, double(r16.cycles) / double(r8.cycles),
      r16.samples_per_cycle);
  EXPECT_GT(r8.ddr_utilisation, 0.90);
  EXPECT_LT(r8.samples_per_cycle, 0.75 * 4);  // cycles per sample rise above compute-bound
  EXPECT_GE(double(r4.cycles) / double(r8.cycles), 1.6);
  EXPECT_LT(r16.cycles, r8.cycles);  // doubling helps ...
  const auto r32 = run(s, config({"memory.channels=32", "buffers.voxel_slice_write_ports=8"}));
  EXPECT_GE(double(r32.cycles), 0.9 * double(r16.cycles));  // ... until compute-bound
  EXPECT_EQ(r4.samples, r8.samples);
  // "2.06 samples/cycle, DDR data bus 98.3 % busy"; "4 / 16 channels: 2.00× / 0.53× the
  // cycles of 8 (16 channels: 3.86 samples/cycle)"
  expect_quoted(r8.samples_per_cycle, 2.06, 0.005, "memory-bound samples/cycle, 8 channels");
  expect_quoted(100 * r8.ddr_utilisation, 98.3, 0.05, "memory-bound DDR busy %, 8 channels");
  expect_quoted(double(r4.cycles) / double(r8.cycles), 2.00, 0.005, "4 channels / 8, cycles");
  expect_quoted(double(r16.cycles) / double(r8.cycles), 0.53, 0.005, "16 channels / 8, cycles");
  expect_quoted(r16.samples_per_cycle, 3.86, 0.005, "memory-bound samples/cycle, 16 channels");
}

TEST(CycleTiming, VoxelSliceBufferWritePortsLimitTheFetch) {
  // 8 x DDR-266 channels: each delivers a 16-byte burst per 4 memory clocks (30 ns), so 8
  // deliver 8 x 4 / 30 = 1.07 bursts per 4 ns core cycle at peak. One write port takes 1:
  // bursts wait for it and the memory-bound frame takes longer than with the default 2.
  const Scene s = memory_bound_scene();
  std::unique_ptr<Chip> one, two;
  const auto r1 = run(s, config({"buffers.voxel_slice_write_ports=1"}), &one);
  const auto r2 = run(s, config(), &two);
  std::printf(
      "8 channels: %llu cycles with 1 write port (%llu port waits), %llu with 2 (%llu)\n",
      (unsigned long long)r1.cycles, (unsigned long long)one->voxel_stepper().write_port_waits,
      (unsigned long long)r2.cycles, (unsigned long long)two->voxel_stepper().write_port_waits);
  EXPECT_GT(one->voxel_stepper().write_port_waits, two->voxel_stepper().write_port_waits);
  // One port writes at most one burst per cycle, so the frame lasts at least as many cycles
  // as it reads bursts; with two ports it read more than one per cycle.
  const auto bursts = one->voxel_stepper().bursts_read;
  EXPECT_GE(r1.cycles, bursts);
  EXPECT_GT(double(bursts) / double(r2.cycles), 1.0);
  EXPECT_GT(r1.cycles, r2.cycles);
  EXPECT_EQ(r1.samples, r2.samples);
  // "267 276 cycles against 254 902 with 2 (261 213 burst-cycles waiting for the port)"
  EXPECT_EQ(r1.cycles, 267276u);
  EXPECT_EQ(r2.cycles, 254902u);
  EXPECT_EQ(one->voxel_stepper().write_port_waits, 261213u);
  // The z-interpolator's reads: one read port instead of eight makes it read a word per
  // cycle; the cycles this adds are counted.
  std::unique_ptr<Chip> rd;
  run(s, config({"buffers.voxel_slice_read_ports=1"}), &rd);
  EXPECT_GT(rd->zinterp().port_limited_cycles, 0u);
  EXPECT_EQ(two->zinterp().port_limited_cycles, 0u);  // 8 ports: 16 voxels per cycle
}
TEST(CycleTiming, AccumulatorBankConflictsBackPressureThePipelines) {
  // One ray-accumulator bank per set: one compositor read per cycle per set, so at most one
  // sample a cycle enters the compositors, except while the previous section's samples
  // drain into the other set's bank (at most the pipeline depth in cycles per section).
  // The other pipelines' tokens wait before the compositor, the stall travels back to
  // their input registers, and the SampleStepper sees pipelines that cannot accept.
  const Scene s = compute_bound_scene();
  std::unique_ptr<Chip> chip;
  const auto r = run(s, config({"buffers.accumulator_banks=1"}), &chip);
  const auto& pipes = chip->sample_stepper().pipes;
  std::uint64_t held = 0, conflicts = 0, downstream = 0;
  for (int p = 0; p < pipes.pipelines(); ++p) {
    held += pipes.counters(p).input_held;
    conflicts += pipes.counters(p).port_conflicts;
    downstream += chip->sample_stepper().pipeline[std::size_t(p)][Cause::Downstream];
    EXPECT_EQ(chip->sample_stepper().pipeline[std::size_t(p)].total(), r.cycles);
    EXPECT_EQ(pipes.counters(p).entered, pipes.counters(p).retired);
  }
  const std::uint64_t sections = chip->plan().sections.size();
  std::printf(
      "1 accumulator bank: %llu cycles, %.3f samples/cycle, %llu port conflicts, %llu "
      "pipeline-cycles back-pressured\n",
      (unsigned long long)r.cycles, r.samples_per_cycle, (unsigned long long)conflicts,
      (unsigned long long)downstream);
  EXPECT_LE(r.samples, r.cycles + sections * std::uint64_t(pipes.depth()));
  EXPECT_GT(conflicts, 0u);
  EXPECT_GT(held, 0u);
  EXPECT_EQ(downstream, held);  // a held input register is a downstream stall, and only that
  const auto free = run(s, config());
  EXPECT_EQ(free.samples, r.samples);
  EXPECT_GT(r.cycles, free.cycles);
  // "0.999 samples/cycle, 1 037 140 cycles, 3 108 807 port conflicts"
  expect_quoted(r.samples_per_cycle, 0.999, 0.0005, "1 accumulator bank, samples/cycle");
  EXPECT_EQ(r.cycles, 1037140u);
  EXPECT_EQ(conflicts, 3108807u);
}

// An opaque scene in the memory-bound view: every ray that meets the volume accumulates
// alpha (even the background has 0.1), so with early termination on every ray of a section
// terminates and sections end early; the lower the threshold, the earlier.
Scene opaque_scene(double threshold) {
  std::vector<std::string> o = {"volume.phantom.size=[128,128,128]",
                                "volume.phantom.bits=16",
                                "camera.image=[100,100]",
                                "shading.enabled=false",
                                "classification.order=interpolate_first",
                                "camera.azimuth=0",
                                "camera.elevation=0",
                                "z_sampling=1",
                                "classification.table.points=[[0, 0.2, 0.2, 0.2, 0.1], [0.1, 1, "
                                "0.8, 0.6, 0.5], [1, 1, 1, 1, 0.8]]"};
  if (threshold < 1.0) {
    o.push_back("early_ray_termination.enabled=true");
    o.push_back("early_ray_termination.threshold=" + std::to_string(threshold));
  }
  return scene_with(o);
}

TEST(CycleTiming, EarlyTerminationEndsSectionsAndSavesCyclesAndBytes) {
  CycleOptions quiet;
  quiet.quiet = true;
  quiet.progress = false;
  std::uint64_t prev_cycles = 0, prev_bytes = 0;
  // "threshold off / 0.99 / 0.9 / 0.6: 254 902 / 96 821 / 54 186 / 28 026 cycles; 4 194 304 /
  // 1 542 400 / 824 384 / 385 264 bytes read; 0 / 4 / 4 / 4 sections ended early"
  const std::uint64_t quoted_cycles[] = {254902, 96821, 54186, 28026};
  const std::uint64_t quoted_bytes[] = {4194304, 1542400, 824384, 385264};
  const std::uint64_t quoted_ended[] = {0, 4, 4, 4};
  int run_index = 0;
  for (const double th : {1.0, 0.99, 0.9, 0.6}) {
    SCOPED_TRACE("threshold " + std::to_string(th));
    const Scene s = opaque_scene(th);
    const CycleRun r = run_cycle(s, config(), quiet);
    const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
    std::printf(
        "opaque, memory-bound, threshold %.2f: %llu cycles, %llu bytes read, %llu sections "
        "ended early, %llu samples processed, %llu skipped by termination\n",
        th, (unsigned long long)r.report.cycles, (unsigned long long)r.report.bytes_read,
        (unsigned long long)r.report.sections_ended, (unsigned long long)r.report.samples,
        (unsigned long long)r.report.skipped_ert);
    EXPECT_EQ(digest_hex(r.result.digest), digest_hex(f.digest));
    EXPECT_EQ(r.report.samples, f.stats.samples);
    EXPECT_EQ(r.report.skipped_ert, f.stats.samples_skipped_ert);
    EXPECT_EQ(r.report.samples + r.report.skipped_ert + r.report.skipped_leap, r.report.positions);
    if (th == 1.0) {
      EXPECT_EQ(r.report.sections_ended, 0u);
      EXPECT_EQ(r.report.skipped_ert, 0u);
    } else {
      EXPECT_GT(r.report.sections_ended, 0u);
      EXPECT_LT(r.report.cycles, prev_cycles);
      EXPECT_LT(r.report.bytes_read, prev_bytes);
    }
    prev_cycles = r.report.cycles;
    prev_bytes = r.report.bytes_read;
    EXPECT_EQ(r.report.cycles, quoted_cycles[run_index]);
    EXPECT_EQ(r.report.bytes_read, quoted_bytes[run_index]);
    EXPECT_EQ(r.report.sections_ended, quoted_ended[run_index]);
    ++run_index;
  }
}

TEST(CycleTiming, TerminatedSamplesCostTheirExaminationSlots) {
  // The stepper examines positions_per_cycle positions a cycle; with one, a terminated ray's
  // position takes the cycle a live one would have had, so the frame is slower than with the
  // default eight, and the cycles are counted as stall_terminated.
  const Scene s = opaque_scene(0.9);
  std::unique_ptr<Chip> one, eight;
  const auto r1 = run(s, config({"sample_stepper.positions_per_cycle=1"}), &one);
  const auto r8 = run(s, config(), &eight);
  std::printf("examination budget: %llu cycles with 1 position per cycle, %llu with 8\n",
              (unsigned long long)r1.cycles, (unsigned long long)r8.cycles);
  EXPECT_GT(one->sample_stepper().cycles[Cause::Terminated], 0u);
  EXPECT_GT(r1.cycles, r8.cycles);
  EXPECT_EQ(r1.samples, r8.samples);
  // "100 170 against 54 186 cycles"
  EXPECT_EQ(r1.cycles, 100170u);
  EXPECT_EQ(r8.cycles, 54186u);
}

TEST(CycleTiming, PipelineLatencyIsHiddenByLargeSectionsAndExposedBySmallOnes) {
  // Sections of 2x2 rays: a ray's next sample waits for the previous one to leave the
  // compositor, so every extra cycle of latency costs the same number of frame cycles.
  const Scene tiny = scene_with({"volume.phantom.size=[16,16,16]", "camera.image=[16,16]"});
  auto cycles = [&](const Scene& s, int lat, std::vector<std::string> o) {
    o.push_back("latency.compositing=" + std::to_string(lat));
    return run(s, config(o)).cycles;
  };
  const std::vector<std::string> small = {"section.width=2", "section.height=2"};
  const auto a = cycles(tiny, 3, small), b = cycles(tiny, 13, small), c = cycles(tiny, 23, small);
  std::printf("2x2 sections: %llu, %llu, %llu cycles at compositing latency 3, 13, 23\n",
              (unsigned long long)a, (unsigned long long)b, (unsigned long long)c);
  EXPECT_GT(b, a + 10 * 64);  // at least 10 cycles per section
  // Linear in the latency: every sample of these hazard-bound sections waits for the whole
  // pipeline. The only other term is where a DDR refresh falls relative to the slab fetches
  // of the frame's first slices, which the latency shifts; one refresh landing on a
  // critical fetch in one run and not in the other moves the frame by at most tRFC.
  const ChipConfig dc = config();
  const double trfc_core =
      std::ceil(double(dc.memory.part.trfc) * double(dc.memory.part.tck_ps) * dc.core_mhz * 1e-6);
  EXPECT_NEAR(double(c - b), double(b - a), trfc_core);
  // "16 046 / 24 900 / 33 771 cycles"
  EXPECT_EQ(a, 16046u);
  EXPECT_EQ(b, 24900u);
  EXPECT_EQ(c, 33771u);
  // Auto (64x64) sections on the compute-bound scene: the latency hides behind the other rays of
  // the section; it shows only in sections at the volume's silhouette, where few rays are
  // inside, and at section ends.
  const Scene s = compute_bound_scene();
  const auto d = cycles(s, 3, {}), e = cycles(s, 23, {});
  std::printf("auto sections: %llu, %llu cycles at compositing latency 3, 23\n",
              (unsigned long long)d, (unsigned long long)e);
  EXPECT_GT(e, d);
  EXPECT_LT(double(e - d), 0.03 * double(d));
}

TEST(CycleTiming, MisSizedBufferIsADeadlockReport) {
  // A shaded slice reads up to three slabs; a buffer of one slab (k = 0) can never hold them.
  const Scene s = scene_with({"volume.phantom.size=[32,32,32]", "camera.image=[48,48]"});
  ChipConfig cfg = config({"buffers.slabs_ahead=0", "deadlock_limit=2000"});
  cfg.check_slab_slots = false;
  try {
    run(s, cfg);
    FAIL() << "no deadlock";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "Deadlock");
    const std::string m = e.what();
    EXPECT_NE(m.find("voxel stepper"), std::string::npos) << m;
    EXPECT_NE(m.find("slab slots used"), std::string::npos) << m;
    EXPECT_NE(m.find("z-interpolator"), std::string::npos) << m;
  }
  // With the plan check on, the same buffer is refused before the frame.
  try {
    run(s, config({"buffers.slabs_ahead=0"}));
    FAIL() << "not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "BufferTooSmall");
    EXPECT_NE(std::string(e.what()).find("short by"), std::string::npos) << e.what();
  }
}

TEST(CycleTiming, SectionThatDoesNotFitNamesTheBuffer) {
  const Scene s = compute_bound_scene();
  try {
    run(s, config({"buffers.voxel_slice_bytes=1024", "section.width=32", "section.height=32"}));
    FAIL() << "not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "BufferTooSmall");
    const std::string m = e.what();
    EXPECT_NE(m.find("voxel slice buffer"), std::string::npos) << m;
    EXPECT_NE(m.find("short by"), std::string::npos) << m;
    EXPECT_NE(m.find("the largest section that fits is"), std::string::npos) << m;
  }
  // The same buffer with sections chosen automatically: smaller sections that fit.
  std::unique_ptr<Chip> chip;
  run(s, config({"buffers.voxel_slice_bytes=1024"}), &chip);
  EXPECT_LT(chip->plan().section_width, 32);
  try {
    run(s, config({"section.width=128", "section.height=128", "buffers.accumulator_rays=4096",
                   "buffers.voxel_slice_bytes=1048576", "buffers.zslice_entries=1048576"}));
    FAIL() << "not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "BufferTooSmall");
    EXPECT_NE(std::string(e.what()).find("ray accumulators"), std::string::npos) << e.what();
  }
}

TEST(CycleTiming, UnknownHardwareKeyIsRefused) {
  try {
    config({"memory.chanels=4"});
    FAIL() << "not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "UnknownKey");
    EXPECT_NE(std::string(e.what()).find("memory.chanels"), std::string::npos) << e.what();
  }
}

// deadlock_limit's floor is the longest legitimate stretch without progress
// (docs/cycle-model.md, Deadlock limit): healthy frames stay below it, a frame at exactly the
// floor completes, and a smaller limit is refused naming the floor.
TEST(CycleTiming, DeadlockLimitFloorIsDerivedAndEnforced) {
  const ChipConfig dc = config();
  const std::uint64_t floor = dc.min_deadlock_limit();
  EXPECT_EQ(floor, 182u);  // DDR-266-75E, BL8, 250 MHz (the doc's worked figure)
  // "18 and 33 steps on its two scenes with the default board, 38 with 4 channels and 8
  // pipelines, 2 with DDR-333 and 1 at 100 MHz" (in the order of the configurations below)
  const std::vector<std::vector<std::uint64_t>> quoted_stretch = {{18, 33}, {2}, {38}, {1}};
  std::size_t config_index = 0;
  for (const auto& extra :
       std::vector<std::vector<std::string>>{{},
                                             {"memory.part=DDR-333-6T"},
                                             {"memory.channels=4", "pipelines=8"},
                                             {"core_mhz=100"}}) {
    ChipConfig cfg = config(extra);
    const std::uint64_t f = cfg.min_deadlock_limit();
    cfg = config([&] {
      auto o = extra;
      o.push_back(fmt::format("deadlock_limit={}", f));
      return o;
    }());
    std::vector<Scene> scenes{
        scene_with({"volume.phantom.size=[32,32,32]", "camera.image=[48,48]"})};
    if (extra.empty()) scenes.push_back(memory_bound_scene());
    for (std::size_t si = 0; si < scenes.size(); ++si) {
      const Scene& s = scenes[si];
      std::unique_ptr<Chip> chip;
      EXPECT_NO_THROW(run(s, cfg, &chip)) << fmt::format("{}", fmt::join(extra, " "));
      if (chip) {
        EXPECT_LT(chip->longest_idle_steps(), f);
        std::printf("deadlock floor %llu, longest stretch without progress %llu steps\n",
                    (unsigned long long)f, (unsigned long long)chip->longest_idle_steps());
        EXPECT_GT(chip->longest_idle_steps(), 0u);
        EXPECT_EQ(chip->longest_idle_steps(), quoted_stretch[config_index][si])
            << fmt::format("{}", fmt::join(extra, " "));
      }
    }
    ++config_index;
    try {
      config([&] {
        auto o = extra;
        o.push_back(fmt::format("deadlock_limit={}", f - 1));
        return o;
      }());
      ADD_FAILURE() << "deadlock_limit below the floor accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), "BadParam");
      EXPECT_NE(std::string(e.what()).find(fmt::format("below {} steps", f)), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace vpsim
