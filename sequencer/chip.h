// Chip — the VolumePro 1000 chip top for one frame: host driver, board memory, Sequencer
// (section plan, VoxelStepper, z-interpolator, SampleStepper with termination bitmap and
// space leaping), N timed pipelines and the pixel writer, in the core clock domain, driven
// with the memory by sim::ClockedDriver. docs/cycle-model.md is the design.
//
// Data flows through the modelled hardware: the host writes the volume into the board
// memory's bytes and the per-view tables into their SRAMs; read bursts return the stored
// bytes when the DDR model completes them; the voxel slice buffer, the z-slice buffer and the
// ray accumulators hold their words; the pipelines compute on what those SRAMs hold; the
// pixel writer writes the image into board memory, and image() reads it back from there.
// Every unit's cycles are counted busy / stalled by cause / idle and sum to the frame's
// cycles. A chip-level deadlock detector (progress = a burst sent or arrived, a slice or
// sample made, a stamp written) stops a stuck frame with a report of every queue; a read of a
// word that was never written, released, or holds other data is Error("ModelError").
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "memory/memory_system.h"
#include "pipelines/datapath.h"
#include "sequencer/chip_config.h"
#include "sequencer/depth_stamps.h"
#include "sequencer/frame_state.h"
#include "sequencer/host/datapath_setup.h"
#include "sequencer/host_driver.h"
#include "sequencer/pixel_writer.h"
#include "sequencer/register_map.h"
#include "sequencer/sample_geometry.h"
#include "sequencer/sample_stepper.h"
#include "sequencer/section_plan.h"
#include "sequencer/space_leaping.h"
#include "sequencer/table_memories.h"
#include "sequencer/voxel_stepper.h"
#include "sequencer/z_interpolator.h"
#include "sim/clocked.h"
#include "sim/scene.h"
#include "sim/stats.h"
#include "sim/vcd.h"

namespace vpsim::sequencer {

struct FrameReport {
  Cycle cycles = 0;   // core cycles of the frame (load excluded)
  Tick frame_ps = 0;  // frame time
  LoadReport load;
  std::uint64_t samples = 0, skipped_ert = 0, skipped_leap = 0, positions = 0;
  std::uint64_t rays_terminated = 0;
  // Depth unit: samples failed (counted in samples), rays stopped, positions of stopped rays
  // passed and of sections the depth stop rule ended (not in skipped_ert).
  std::uint64_t samples_failed_depth = 0, rays_stopped_depth = 0, skipped_depth = 0;
  // Near-bound skipping: failed samples not examined (in samples and samples_failed_depth),
  // slices left out, rows of the other slices left out.
  std::uint64_t near_samples = 0, near_slices = 0, near_rows = 0;
  std::uint64_t shaded_zero_gradient = 0;  // lit by the emissive term only (docs/datapath.md)
  // Sections ended early by a full termination bitmap: by ERT, and by the depth stop rule
  // (some ray of the section stopped by it).
  std::uint64_t sections_ended = 0, sections_ended_depth = 0;
  std::uint64_t bytes_read = 0;    // voxel bytes read in the frame
  std::uint64_t voxel_bursts = 0;  // voxel read bursts sent in the frame
  std::uint64_t model_errors = 0;  // counted only when faults.keep_going
  double samples_per_cycle = 0.0;  // all pipelines
  double ddr_utilisation = 0.0;    // data-bus busy / elapsed, all channels, frame
  double ddr_efficiency = 0.0;     // bytes moved / (frame time x peak)
  double row_hit_rate = 0.0;
};

struct VcdOptions {
  VcdWriter* writer = nullptr;         // chip signals, in the window
  VcdWriter* memory_writer = nullptr;  // the memory's own waveforms, whole frame (own file:
                                       // the memory writes its command pulses late)
  Cycle start = 0, end = kNever;       // core-cycle window (relative to the frame start)
};

// The host's datapath programming for the chip (make_datapath_setup; the functional tier's
// attribution switches refused as BadDatapath).
DatapathSetup chip_setup(const Scene& scene, const pipelines::DatapathConfig& dp);

class Chip final : public Clocked {
 public:
  // Driven directly (no command stream): the host's programming of `scene`, its tables and
  // its volume.
  Chip(const Scene& scene, const ChipConfig& cfg, const pipelines::DatapathConfig& dp);
  Chip(const Scene& scene, const ChipConfig& cfg, DatapathSetup setup);
  // Built from the datapath programming `setup`, the volume format and the tables `tables`
  // alone (the command processor's, from the stream); `volume`, if given, is load()'s default
  // source.
  Chip(const ChipConfig& cfg, DatapathSetup setup, const VolumeFormat& format, TableImage tables,
       const Volume* volume = nullptr);
  ~Chip() override;

  // Loads the volume into board memory (before the frame; run() does it if not done yet),
  // the fetch units' bytes from `units` (the command processor's DMA buffer; default: the
  // scene's volume).
  const LoadReport& load(const UnitSource& units = {});
  // The board memory's arrangement (volume, colour and depth buffers), for the DMA engine.
  const HostDriver& board() const { return *host_; }
  // Runs the frame to its end. `progress(done, total)` after each section.
  FrameReport run(const VcdOptions& vcd = {},
                  const std::function<void(int, int)>& progress = nullptr);
  // The longest stretch of driver steps (or chip ticks) without progress while work was
  // outstanding, over the last run(): what deadlock_limit must exceed (docs/cycle-model.md).
  std::uint64_t longest_idle_steps() const { return longest_idle_; }

  // The image as the host reads it back from board memory after the frame.
  ChipImage image() const { return host_->read_image(setup_.cfg.depth_bits); }
  // Depth buffer D_k (0, 1) as the host reads it back from board memory after the frame, when
  // the programming writes it (else empty).
  std::vector<std::uint32_t> depth_written(int k) const {
    if (!setup_.depth.writes(k)) return {};
    return host_->read_depth_buffer(k, setup_.cfg.depth_bits);
  }
  // Model errors of a fault-injection run (faults.keep_going): count and the first message.
  const rtl::ModelErrors& model_errors() const { return errors_; }

  // DRAMsim3-format request trace of the frame ("0x<addr> READ|WRITE <memory cycle>").
  void set_request_trace(std::ostream* os) { request_trace_ = os; }

  // Clocked (core domain).
  const std::string& name() const override { return name_; }
  bool tick(Cycle c) override;
  Cycle next_event(Cycle now) const override {
    return finished_ ? kNever : std::max(now, start_cycle_);
  }
  bool busy() const override { return !finished_; }
  void describe(std::ostream& os) const override;

  const ChipConfig& config() const { return cfg_; }
  const SectionPlan& plan() const { return plan_; }
  const ViewSetup& view() const { return geo_.view(); }
  const memory::MemorySystem& memory() const { return *mem_; }
  const VoxelStepper& voxel_stepper() const { return *voxel_; }
  const ZInterpolator& zinterp() const { return *zi_; }
  const DatapathSetup& setup() const { return setup_; }
  const SampleStepper& sample_stepper() const { return *stepper_; }
  const PixelWriter& pixel_writer() const { return *writer_; }
  const TableMemories& tables() const { return *tables_; }
  const ClockDomain& clock() const { return core_; }
  bool shaded() const { return units_.shading; }
  const SceneUnits& units() const { return units_; }
  // The space-leaping bitmap the host built (block 0 when the option is off).
  const LeapBitmap& leap_bitmap() const { return leap_; }

  // Counters of the frame (load excluded) as JSON, and a readable table.
  const StatsRegistry& stats() const { return stats_; }
  const StatsSnapshot& frame_stats() const { return frame_; }
  // Counters per epoch of cfg.epoch_cycles core cycles over the frame (bytes per channel,
  // samples), and the frame's stats.json: the counters plus "epochs".
  const EpochSeries& epochs() const { return epochs_; }
  nlohmann::json stats_json() const;
  std::string table(const FrameReport& r) const;

 private:
  void bind_stats();
  void bind_depth_stats();
  void bind_near_stats();
  void bind_section_end_stats(const std::string& prefix, int cause, const std::string& by);
  void bind_leap_stats();
  void on_completion(const memory::Completion& c);
  void trace(Cycle c);

  std::string name_ = "chip";
  ChipConfig cfg_;
  DatapathSetup setup_;  // the host's programming of the datapath
  SampleGeometry geo_;
  SceneUnits units_;  // the units built for this scene (cfg.all_units: every unit)
  RecordLayout layout_;
  ClockDomain core_;
  std::unique_ptr<memory::MemorySystem> mem_;
  std::unique_ptr<HostDriver> host_;
  LeapBitmap leap_;  // space leaping: the host's bitmap (block 0: off)
  rtl::Sram leap_sram_;
  SectionPlan plan_;
  FrameState f_;
  std::unique_ptr<TableMemories> tables_;
  TableImage table_image_;  // until load()
  std::unique_ptr<VoxelStepper> voxel_;
  std::unique_ptr<ZInterpolator> zi_;
  rtl::ModelErrors errors_;
  Cycle now_ = 0;  // the current core cycle (for model-error messages)
  std::unique_ptr<SampleStepper> stepper_;
  std::unique_ptr<PixelWriter> writer_;
  std::unique_ptr<DepthStamps> stamps_;  // the depth unit's stamp reader and buffer
  DepthInputs depth_in_;                 // the host's depth-unit buffers until the load
  DeadlockDetector dd_;
  std::uint64_t id_base_ = ~std::uint64_t{0};  // first request id of the frame
  Cycle start_cycle_ = 0, done_cycle_ = 0;
  bool finished_ = false;
  Tick last_data_ps_ = 0;
  std::vector<SectionDone> finished_sections_;
  std::function<void(int, int)> progress_;
  std::ostream* request_trace_ = nullptr;
  LoadReport load_;
  bool loaded_ = false;
  // Stats.
  StatsRegistry stats_;
  StatsSnapshot start_, frame_;
  EpochSeries epochs_;
  std::uint64_t cycles_ = 0, frame_ps_ = 0, positions_ = 0;
  std::uint64_t longest_idle_ = 0;
  // VCD.
  VcdOptions vcd_;
  std::vector<int> sig_valid_, sig_stall_;  // per pipeline: sample entered / input held
  std::vector<int> sig_stage_;              // per pipeline and stage: tokens in the stage
  int sig_stepper_ = -1, sig_voxel_ = -1, sig_zi_ = -1, sig_writer_ = -1, sig_outstanding_ = -1;
};

}  // namespace vpsim::sequencer
