#include "sequencer/chip.h"

#include <fmt/format.h>

#include <algorithm>
#include <sstream>

#include "pipelines/depth_test.h"
#include "sim/error.h"

namespace vpsim::sequencer {

DatapathSetup chip_setup(const Scene& scene, const pipelines::DatapathConfig& dp) {
  if (!scene.volume) fail("InvalidVolume", "the scene has no volume");
  if (dp.exact_classification || dp.exact_opacity || dp.exact_shading)
    fail("BadDatapath",
         "exact_classification, exact_opacity and exact_shading are attribution switches of the "
         "functional tier; the chip computes only the bit-true forms");
  return make_datapath_setup(scene, dp);
}

Chip::Chip(const Scene& scene, const ChipConfig& cfg, const pipelines::DatapathConfig& dp)
    : Chip(scene, cfg, chip_setup(scene, dp)) {}

namespace {
// The host's tables for a chip driven directly, with its space-leaping bitmap when the
// option is on.
TableImage host_tables(const Scene& scene, const ChipConfig& cfg, const DatapathSetup& setup) {
  TableImage t = table_image(setup);
  t.depth = depth_inputs(scene, setup);
  if (cfg.space_leaping_block > 0) {
    LeapBitmap b = build_leap_bitmap(*scene.volume, setup, cfg.space_leaping_block);
    t.leap = std::move(b.bits);
    t.leap_host_seconds = b.host_seconds;
  }
  return t;
}
}  // namespace

namespace {
// A counter whose value the plan fixes before the frame (the plan's and the load's figures).
void add_constant(StatsRegistry& r, const std::string& key, const char* unit,
                  const std::string& what, double value) {
  r.formula(key, unit, what, [value](const StatsView&) { return value; });
}

// The subvolume_base_x fault: the chip's active sub-volume base one voxel further along x.
DatapathSetup with_base_fault(DatapathSetup s, const ChipFaults& f) {
  if (f.subvolume_base_x) ++s.view.volume_base[0];
  return s;
}
}  // namespace

Chip::Chip(const Scene& scene, const ChipConfig& cfg, DatapathSetup setup)
    : Chip(cfg, setup, VolumeFormat{scene.volume->dims, scene.volume->word_bits},
           host_tables(scene, cfg, setup), scene.volume.get()) {}

Chip::Chip(const ChipConfig& cfg, DatapathSetup setup, const VolumeFormat& format,
           TableImage tables, const Volume* volume)
    : cfg_(cfg),
      setup_(with_base_fault(std::move(setup), cfg.faults)),
      geo_(setup_),
      units_(SceneUnits::of(setup_, cfg.all_units)),
      core_(ClockDomain::from_mhz("core", cfg.core_mhz)),
      table_image_(std::move(tables)),
      dd_(cfg.deadlock_limit) {
  layout_.ncol = setup_.classify_first || setup_.multi ? 4 : 1;
  layout_.grad = units_.gradients;
  errors_.keep_going = cfg_.faults.keep_going;
  const BlendMode mode = setup_.comp.mode;
  const PixelFormat pixel = PixelFormat::of(setup_.cfg, mode == BlendMode::SumAndCount);
  mem_ = std::make_unique<memory::MemorySystem>(cfg_.memory);
  mem_->attach_store();
  const FetchGrid grid =
      make_fetch_grid(format.dims, format.word_bits, static_cast<int>(mem_->burst_bytes()));
  host_ =
      std::make_unique<HostDriver>(*mem_, grid, format, volume, geo_.width(), geo_.height(), pixel);
  // Leaping with the depth unit is exact except in the cases leap_depth_conflict names
  // (docs/cycle-model.md, "Leaping and the depth tests"); those are refused by name.
  if (cfg_.space_leaping_block > 0 && !cfg_.faults.leap_depth_unchecked)
    if (const std::string why = leap_depth_conflict(setup_, table_image_.depth.colour_in);
        !why.empty())
      fail("NotSupported",
           "cycle tier: space_leaping.block = {} with {}; set space_leaping.block to off",
           cfg_.space_leaping_block, why);
  depth_in_ = std::move(table_image_.depth);
  for (int b = 0; b < 2; ++b)
    if (setup_.depth.holds(b) != depth_in_.used(b))
      fail("BadDepthInput", "depth buffer D{}: {} by the depth unit but {} by the host", b,
           setup_.depth.holds(b) ? "read or written" : "neither read nor written",
           depth_in_.used(b) ? "sent" : "not sent");
  host_->place_depth_inputs(depth_in_);
  if (cfg_.space_leaping_block > 0) {
    // The host's bitmap, from the table image (by DMA, or built by the host for a chip driven
    // directly: Chip(scene, ...)).
    leap_ = leap_bitmap_of(setup_.view.volume_dims, cfg_.space_leaping_block, setup_,
                           std::move(table_image_.leap));
    leap_.host_seconds = table_image_.leap_host_seconds;
    if (cfg_.faults.leap_all_ones) {
      std::fill(leap_.bits.begin(), leap_.bits.end(), std::uint8_t{1});
      leap_.set = leap_.bits.size();
    }
    if (cfg_.faults.leap_clear_block >= 0) {
      std::int64_t k = cfg_.faults.leap_clear_block;
      for (std::uint8_t& b : leap_.bits)
        if (b && k-- == 0) {
          b = 0;
          --leap_.set;
          break;
        }
    }
    leap_sram_ = cfg_.leap_sram(leap_.size());
  }
  // Near-bound skipping (docs/cycle-model.md "Near-bound skipping"): the host's per-section
  // bounds of the depth buffers it sends.
  NearSkip near;
  near.host = &setup_;
  for (int k = 0; k < 2; ++k) near.depth[k] = &depth_in_.depth[k];
  near.width = geo_.width();
  near.height = geo_.height();
  near.depth_bits = setup_.cfg.depth_bits;
  near.one_more = cfg_.faults.depth_near_one_more;
  near.row_one_more = cfg_.faults.depth_near_row_one_more;
  near.rows = !cfg_.faults.depth_near_rows_off;
  plan_ = plan_sections(geo_, cfg_, grid, units_.gradients, mode == BlendMode::BackToFront,
                        leap_.on() ? &leap_ : nullptr,
                        setup_.cut_planes > 0 && !cfg_.faults.cut_leap_off ? &setup_ : nullptr,
                        cfg_.faults.depth_near_off ? nullptr : &near);

  // Flatten the plan into the global fetch and processing orders.
  f_.plan = &plan_;
  for (const Section& s : plan_.sections) {
    const int base = static_cast<int>(f_.slabs.size());
    f_.first_slice.push_back(static_cast<int>(f_.slices.size()));
    for (std::size_t i = 0; i < s.slabs.size(); ++i) {
      SlabState st;
      st.section = s.index;
      st.slab = static_cast<int>(i);
      st.bursts = static_cast<std::uint32_t>(
          s.slabs[i].units() * std::uint64_t(host_->volume_layout().bursts_per_block()));
      f_.slabs.push_back(st);
    }
    for (std::size_t i = 0; i < s.slices.size(); ++i)
      f_.slices.push_back({s.index, static_cast<int>(i), base + s.slices[i].slab_first,
                           base + s.slices[i].slab_last});
  }
  f_.section_ended.assign(plan_.sections.size(), 0);
  // One owner entry per burst the frame sends, reserved for the plan's voxel bursts and the
  // image's colour and depth stamp writes, so that those sends never grow (and copy) the
  // vector; the depth unit's stamp reads and write-backs, when on, may still grow it.
  std::uint64_t bursts = 0;
  for (const SlabState& st : f_.slabs) bursts += st.bursts;
  for (const memory::BlockLayout* l : {&host_->image_layout(), &host_->depth_layout()}) {
    const memory::BlockGrid& g = l->grid();
    bursts += std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(l->bursts_per_block());
  }
  f_.burst_owner.reserve(bursts);
  f_.max_slab_words = plan_.max_slab_units * std::uint64_t(std::max(1, grid.unit_bytes / 16));
  f_.slots = std::uint64_t(cfg_.slabs_ahead) + 1;
  voxel_ =
      std::make_unique<VoxelStepper>(cfg_, f_, *mem_, host_->volume_layout(), core_.period_ps());
  tables_ = std::make_unique<TableMemories>(setup_, units_, cfg_);
  zi_ = std::make_unique<ZInterpolator>(cfg_, f_, setup_, layout_, voxel_->buffer,
                                        voxel_->slot_owner(), *tables_);
  stepper_ = std::make_unique<SampleStepper>(cfg_, f_, geo_, setup_, units_, *tables_, layout_,
                                             zi_->buffer);
  stamps_ = std::make_unique<DepthStamps>(cfg_, f_, *mem_, host_->depth_input_layouts(),
                                          setup_.cfg.depth_bits, core_.period_ps());
  stepper_->set_depth(stamps_.get());
  writer_ =
      std::make_unique<PixelWriter>(cfg_, f_, *mem_, host_->image_layout(), host_->depth_layout(),
                                    pixel, setup_, stepper_->accumulators, stamps_.get());
  if (setup_.depth.writing())
    writer_->set_depth_write(stepper_->records(), stamps_.get(), host_->depth_input_layouts());
  rtl::ModelErrors* errors = &errors_;
  voxel_->set_errors(errors);
  voxel_->set_clock(&now_);
  zi_->set_errors(errors);
  stepper_->set_errors(errors);
  stepper_->set_clock(&now_);
  positions_ =
      std::uint64_t(geo_.width()) * std::uint64_t(geo_.height()) * std::uint64_t(geo_.slices());
  dd_.watch(this);
  dd_.watch(mem_.get());
  mem_->set_completion_callback([this](const memory::Completion& c) { on_completion(c); });
  bind_stats();
}

Chip::~Chip() = default;

void Chip::on_completion(const memory::Completion& c) {
  if (c.id < id_base_) return;  // the host's load
  const Tick t = c.done_half * mem_->clock().period_ps() / 2;
  last_data_ps_ = std::max(last_data_ps_, t);
  const std::size_t k = static_cast<std::size_t>(c.id - id_base_);
  if (k >= f_.burst_owner.size())
    fail("BadCompletion", "memory completed request {} that the chip did not send", c.id);
  const BurstOwner& owner = f_.burst_owner[k];
  if (owner.slab >= 0)
    voxel_->on_read(owner, t, c.data);
  else if (owner.slab == DepthStamps::kStampOwner)
    stamps_->on_read(owner, t, c.data);
}

// Inline into the driver's loop (ClockedDriver::run_as<Chip, ...>, instantiated in run()
// below): a cycle then costs no call and no save and restore of the registers the units'
// inline cycles use. Only the driver calls it (and the vtable, through the out-of-line copy).
[[gnu::always_inline]] inline bool Chip::tick(Cycle c) {
  now_ = c;
  if (c >= epochs_.next()) [[unlikely]]
    epochs_.sample(c);  // epochs that ended before cycle c
  const Tick now = core_.time_of(c);
  bool progress = writer_->tick(c, now);
  finished_sections_.clear();
  progress |= stepper_->tick(c, zi_->last(), finished_sections_);
  for (const SectionDone& d : finished_sections_) {
    writer_->enqueue(d);
    progress = true;
    if (progress_)
      progress_(static_cast<int>(stepper_->sections_done), static_cast<int>(plan_.sections.size()));
  }
  progress |= zi_->tick(c, now);
  progress |= stamps_->tick(c, now);
  progress |= voxel_->tick(c, now);
  if (vcd_.writer) trace(c);
  dd_.observe(progress, now);
  // The z-interpolator's test first: the cheapest of those false until the frame's end.
  if (zi_->done() && voxel_->done() && stepper_->done() && writer_->done() && stamps_->done()) {
    finished_ = true;
    done_cycle_ = c + 1;
  }
  return progress;
}

void Chip::trace(Cycle c) {
  const Cycle rel = c - start_cycle_;
  if (rel < vcd_.start || rel >= vcd_.end) return;
  const Tick t = core_.time_of(c);
  const pipelines::TimedPipelines& pipes = stepper_->pipes;
  const int stages = static_cast<int>(pipes.stages().size());
  for (int p = 0; p < pipes.pipelines(); ++p) {
    const std::size_t pi = static_cast<std::size_t>(p);
    vcd_.writer->change(sig_valid_[pi], t, pipes.valid(p, 0) ? 1 : 0);
    vcd_.writer->change(sig_stall_[pi], t, pipes.stalled(p) ? 1 : 0);
    for (int s = 0; s < stages; ++s)
      vcd_.writer->change(sig_stage_[pi * std::size_t(stages) + std::size_t(s)], t,
                          std::uint64_t(pipes.stage_occupancy(p, s)));
  }
  vcd_.writer->change(sig_stepper_, t, static_cast<std::uint64_t>(stepper_->last()));
  vcd_.writer->change(sig_voxel_, t, static_cast<std::uint64_t>(voxel_->last()));
  vcd_.writer->change(sig_zi_, t, static_cast<std::uint64_t>(zi_->last()));
  vcd_.writer->change(sig_writer_, t, static_cast<std::uint64_t>(writer_->last()));
  vcd_.writer->change(sig_outstanding_, t, voxel_->outstanding());
}

FrameReport Chip::run(const VcdOptions& vcd, const std::function<void(int, int)>& progress) {
  progress_ = progress;
  FrameReport r;
  if (!loaded_) load();
  r.load = load_;
  start_cycle_ = core_.cycle_at_or_after(r.load.end_ps);
  const Tick start_ps = core_.time_of(start_cycle_);
  mem_->sync(mem_->clock().cycle_at(start_ps));
  start_ = stats_.snapshot();
  epochs_.start(start_cycle_);
  if (request_trace_) mem_->set_request_trace(request_trace_);  // the frame's requests only

  vcd_ = vcd;
  if (vcd_.writer) {
    const auto& stages = stepper_->pipes.stages();
    for (int p = 0; p < cfg_.pipelines; ++p) {
      const std::string scope = fmt::format("chip.pipe{}", p);
      sig_valid_.push_back(vcd_.writer->add_signal(scope, "valid", 1));
      sig_stall_.push_back(vcd_.writer->add_signal(scope, "stall", 1));
      for (const auto& st : stages) {
        int bits = 1;
        while ((1 << bits) <= st.latency) ++bits;
        sig_stage_.push_back(vcd_.writer->add_signal(scope + "." + st.name, "valid", bits));
      }
    }
    sig_stepper_ = vcd_.writer->add_signal("chip.sample_stepper", "state", 4);
    sig_voxel_ = vcd_.writer->add_signal("chip.voxel_stepper", "state", 4);
    sig_zi_ = vcd_.writer->add_signal("chip.zinterp", "state", 4);
    sig_writer_ = vcd_.writer->add_signal("chip.pixel_writer", "state", 4);
    sig_outstanding_ = vcd_.writer->add_signal("chip.voxel_stepper", "outstanding", 16);
  }
  // The memory's own waveforms per channel (queue, command, bank, row), whole frame.
  if (vcd_.memory_writer) mem_->attach_vcd(*vcd_.memory_writer, "memory");

  ClockedDriver driver(cfg_.deadlock_limit);
  driver.add(this, &core_);
  driver.add(mem_.get(), &mem_->clock());
  // The driver starts at time 0; the chip's first event is its start cycle.
  driver.run_as<Chip, memory::MemorySystem>();
  longest_idle_ = std::max(dd_.longest_idle(), driver.detector().longest_idle());

  const Tick end_ps = std::max(core_.time_of(done_cycle_), last_data_ps_);
  const Cycle end_cycle = core_.cycle_at_or_after(end_ps);
  cycles_ = end_cycle - start_cycle_;
  frame_ps_ = core_.time_of(end_cycle) - start_ps;
  // Cycles after a unit's last tick (the memory draining the last writes) are idle.
  auto top_up = [&](UnitCycles& u) {
    if (u.total() < cycles_) u.add(Cause::Idle, cycles_ - u.total());
  };
  top_up(voxel_->cycles);
  top_up(zi_->cycles);
  top_up(stepper_->cycles);
  top_up(writer_->cycles);
  for (auto& p : stepper_->pipeline) top_up(p);
  mem_->sync(mem_->clock().cycle_at_or_after(core_.time_of(end_cycle)));
  if (vcd_.writer) vcd_.writer->flush();
  if (vcd_.memory_writer) vcd_.memory_writer->flush();
  frame_ = stats_.snapshot() - start_;
  epochs_.finish(end_cycle);

  r.cycles = cycles_;
  r.frame_ps = frame_ps_;
  r.samples = stepper_->samples;
  r.skipped_ert = stepper_->skipped_ert;
  r.skipped_leap = stepper_->skipped_leap;
  r.positions = positions_;
  r.rays_terminated = stepper_->rays_terminated;
  r.samples_failed_depth = stepper_->samples_failed_depth;
  r.rays_stopped_depth = stepper_->rays_stopped_depth;
  r.skipped_depth = stepper_->skipped_depth;
  r.near_samples = stepper_->near_samples;
  r.near_slices = stepper_->near_slices;
  r.near_rows = stepper_->near_rows;
  r.shaded_zero_gradient = stepper_->shaded_zero_gradient();
  r.sections_ended = stepper_->sections_ended;
  r.sections_ended_depth = stepper_->sections_ended_depth;
  r.bytes_read = voxel_->bytes_read;
  r.voxel_bursts = voxel_->bursts_read;
  r.model_errors = errors_.count;
  r.samples_per_cycle = cycles_ ? double(r.samples) / double(cycles_) : 0.0;
  const auto v = [&](const std::string& n) { return double(stats_.value(frame_, n)); };
  const double mcycles = v("memory.total.cycles");
  r.ddr_utilisation =
      mcycles > 0 ? v("memory.total.bus_busy_cycles") / (mcycles * mem_->channels()) : 0.0;
  const double bytes = v("memory.total.bytes_read") + v("memory.total.bytes_written");
  r.ddr_efficiency =
      frame_ps_ ? bytes / (double(frame_ps_) * 1e-12 * cfg_.memory.peak_gbs() * 1e9) : 0.0;
  const double acc =
      v("memory.total.row_hits") + v("memory.total.row_misses") + v("memory.total.row_conflicts");
  r.row_hit_rate = acc > 0 ? v("memory.total.row_hits") / acc : 0.0;
  return r;
}

const LoadReport& Chip::load(const UnitSource& units) {
  if (loaded_) return load_;
  load_ = host_->load_volume(cfg_.timed_load, units);
  load_.table_words = tables_->load(table_image_);
  table_image_ = TableImage();
  if (leap_.on()) {
    load_.leap_words = leap_sram_.words();
    load_.leap_host_seconds = leap_.host_seconds;
    leap_sram_.write(leap_sram_.words());
  }
  stepper_->tables_loaded();
  load_.depth_bytes = host_->write_depth_inputs(depth_in_);
  depth_in_ = DepthInputs();
  id_base_ = cfg_.timed_load ? load_.bursts : 0;
  loaded_ = true;
  return load_;
}

void Chip::describe(std::ostream& os) const {
  os << "    chip: cycle " << (done_cycle_) << ", sections " << stepper_->sections_done << "/"
     << plan_.sections.size() << "\n";
  voxel_->describe(os);
  zi_->describe(os);
  stepper_->describe(os);
  writer_->describe(os);
}

nlohmann::json Chip::stats_json() const {
  nlohmann::json j = stats_.to_json(frame_);
  j["epochs"] = epochs_.to_json();
  return j;
}

void Chip::bind_stats() {
  StatsRegistry& r = stats_;
  mem_->bind_stats(r, "memory");
  epochs_.set_length(cfg_.epoch_cycles);
  epochs_.add("chip.samples", stepper_->samples, "samples", "samples through a pipeline");
  for (int ch = 0; ch < mem_->channels(); ++ch) {
    const memory::ChannelCounters& cc = mem_->channel_counters(ch);
    epochs_.add(fmt::format("memory.ch{}.bytes_read", ch), cc.bytes_read, "bytes",
                "bytes read on the channel");
    epochs_.add(fmt::format("memory.ch{}.bytes_written", ch), cc.bytes_written, "bytes",
                "bytes written on the channel");
  }
  r.counter("chip.cycles", cycles_, "cycles", "core cycles of the frame (load excluded)");
  r.counter("chip.frame_ps", frame_ps_, "ps", "frame time at the core clock");
  r.counter("chip.samples.positions", positions_, "samples",
            "sample positions of the frame: width x height x slices");
  r.counter("chip.samples.processed", stepper_->samples, "samples", "samples through a pipeline");
  r.counter("chip.samples.skipped_ert", stepper_->skipped_ert, "samples",
            "inside samples of terminated rays (early ray termination; with depth tests, not "
            "those of rays or sections the depth stop rule ended: chip.depth.samples_skipped)");
  r.counter("chip.samples.skipped_leap", stepper_->skipped_leap, "samples",
            "positions left out: outside the volume or the crop (geometric leaping), or in blocks "
            "the space-leaping bitmap clears");
  r.counter("chip.rays_terminated", stepper_->rays_terminated, "rays", "rays ended by ERT");
  r.counter("chip.samples.shaded_zero_gradient", stepper_->shaded_zero_gradient(), "samples",
            "composited shaded samples with alpha > 0 and a zero gradient while a diffuse or "
            "specular term applies: lit by the emissive term only (docs/datapath.md)");
  r.counter("chip.ert.sections_ended", stepper_->sections_ended, "sections",
            "sections ended early by ERT: every ray that meets the volume had terminated, none "
            "by the depth stop rule (those: chip.depth.sections_ended)");
  bind_section_end_stats("chip.ert", 0, "ERT");
  r.counter("chip.model_errors", errors_.count, "errors",
            "model errors counted (fault-injection runs that go on after the first)");
  // The load happens before the frame's region of interest starts, so its figures are
  // formulas over the load report rather than frame counters.
  r.formula("chip.load.bursts", "bursts", "host volume load (before the frame)",
            [this](const StatsView&) { return double(load_.bursts); });
  r.formula("chip.load.memory_cycles", "cycles", "host volume load time",
            [this](const StatsView&) { return double(load_.memory_cycles); });
  r.formula("chip.load.table_words", "words", "per-view table words loaded into their SRAMs",
            [this](const StatsView&) { return double(load_.table_words); });
  const int n = cfg_.pipelines;
  r.formula("chip.samples_per_cycle", "samples/cycle", "processed samples per core cycle",
            [](const StatsView& v) {
              const double c = double(v["chip.cycles"]);
              return c > 0 ? double(v["chip.samples.processed"]) / c : 0.0;
            });
  r.formula("chip.samples_per_cycle_per_pipeline", "samples/cycle",
            "processed samples per core cycle per pipeline", [n](const StatsView& v) {
              const double c = double(v["chip.cycles"]);
              return c > 0 ? double(v["chip.samples.processed"]) / c / n : 0.0;
            });
  r.formula("chip.ddr_efficiency", "1", "bytes moved / (frame time x peak bandwidth)",
            [peak = cfg_.memory.peak_gbs()](const StatsView& v) {
              const double t = double(v["chip.frame_ps"]) * 1e-12;
              const double b =
                  double(v["memory.total.bytes_read"]) + double(v["memory.total.bytes_written"]);
              return t > 0 ? b / (t * peak * 1e9) : 0.0;
            });
  voxel_->cycles.bind(r, "chip.voxel_stepper");
  r.counter("chip.voxel_stepper.bursts", voxel_->bursts_read, "bursts", "read bursts sent");
  r.counter("chip.voxel_stepper.fetch_units", voxel_->units_fetched, "units",
            "fetch units (bursts of mini-blocks) read");
  r.counter("chip.voxel_stepper.mini_blocks", voxel_->mini_blocks_fetched, "mini-blocks",
            "2x2x2 voxel mini-blocks read");
  r.counter("chip.voxel_stepper.bytes", voxel_->bytes_read, "bytes", "voxel bytes read");
  r.counter("chip.voxel_stepper.queue_high_water", voxel_->queue_high_water, "bursts",
            "largest number of outstanding read bursts");
  zi_->cycles.bind(r, "chip.zinterp");
  r.counter("chip.zinterp.slices", zi_->slices_made, "slices", "z-interpolated slices");
  r.counter("chip.zinterp.voxels", zi_->voxels_made, "voxels", "z-interpolated voxels");
  r.counter("chip.zinterp.lerps", zi_->z_lerps, "lerps",
            "z lerps (one multiply each) per channel x footprint cell of slices between voxel "
            "slices (docs/exploration.md, Table 1)");
  r.counter("chip.sample_stepper.lerps", stepper_->xy_lerps(), "lerps",
            "bilinear x-y lerps (one multiply each): 3 per channel of the record per sample "
            "(docs/exploration.md, Table 1)");
  r.formula(
      "chip.interp_multiplies_per_sample", "multiplies/sample",
      "interpolation multiplies per channel per processed sample: (z lerps + x-y "
      "lerps) / channels / samples (paper Table 1: 4)",
      [nc = layout_.channels()](const StatsView& v) {
        const double s = double(v["chip.samples.processed"]) * nc;
        return s > 0
                   ? (double(v["chip.zinterp.lerps"]) + double(v["chip.sample_stepper.lerps"])) / s
                   : 0.0;
      });
  r.counter("chip.zinterp.port_limited_cycles", zi_->port_limited_cycles, "cycles",
            "busy cycles added by the voxel slice buffer's read ports");
  r.counter("chip.voxel_stepper.write_port_waits", voxel_->write_port_waits, "cycles",
            "cycles an arrived burst waited for a voxel slice buffer write port");
  stepper_->cycles.bind(r, "chip.sample_stepper");
  r.counter("chip.sample_stepper.slices", stepper_->slices_sampled, "slices", "slices sampled");
  for (int p = 0; p < n; ++p)
    stepper_->pipeline[static_cast<std::size_t>(p)].bind(r, fmt::format("chip.pipe{}", p));
  writer_->cycles.bind(r, "chip.pixel_writer");
  r.counter("chip.pixel_writer.stamps", writer_->stamps, "stamps", "2x2 stamps written");
  r.counter("chip.pixel_writer.pixels", writer_->pixels, "pixels", "pixels written");
  r.counter("chip.pixel_writer.bytes", writer_->bytes_written, "bytes", "image bytes written");
  auto sram = [&](const rtl::Sram& s, const std::string& key) {
    r.counter("chip.sram." + key + ".reads", s.counters().reads, "words", s.name() + " reads");
    r.counter("chip.sram." + key + ".writes", s.counters().writes, "words", s.name() + " writes");
    r.counter("chip.sram." + key + ".high_water", s.counters().high_water, "words",
              s.name() + " occupancy high-water mark");
  };
  tables_->bind(r);
  for (int p = 0; p < n; ++p) {
    const auto& pc = stepper_->pipes.counters(p);
    const std::string k = fmt::format("chip.pipe{}.", p);
    r.counter(k + "entered", pc.entered, "samples", "samples that entered the pipeline");
    r.counter(k + "retired", pc.retired, "samples", "samples that left the compositor");
    r.counter(k + "input_held", pc.input_held, "cycles",
              "cycles its input register was held by back-pressure");
    r.counter(k + "port_conflicts", pc.port_conflicts, "cycles",
              "cycles its compositor request lost the accumulator bank's read port");
  }
  r.formula("chip.pipeline_depth", "registers",
            "registers per pipeline (the latencies of the stages the scene needs)",
            [d = stepper_->pipes.depth()](const StatsView&) { return double(d); });
  sram(voxel_->buffer, "voxel_slice");
  sram(zi_->buffer, "zslice");
  sram(stepper_->accumulators, "accumulators");
  sram(stepper_->bitmap, "termination_bitmap");
  if (leap_.on() || plan_.cut_leaping) bind_leap_stats();
  if (setup_.depth.testing() || stamps_->on()) bind_depth_stats();
}

// The savings of sections ended early by one cause (0: ERT, 1: the depth stop rule; the
// units' counters are indexed so), under `prefix`.
void Chip::bind_section_end_stats(const std::string& prefix, int cause, const std::string& by) {
  StatsRegistry& r = stats_;
  const auto c = static_cast<std::size_t>(cause);
  r.counter(prefix + ".slices_skipped", zi_->slices_skipped[c], "slices",
            "slices of sections ended by " + by + " the z-interpolator did not make");
  r.counter(prefix + ".zinterp_cycles_saved", zi_->cycles_saved[c], "cycles",
            "z-interpolator busy cycles those slices would have taken");
  r.counter(prefix + ".slabs_skipped", voxel_->slabs_skipped[c], "slabs",
            "slabs of sections ended by " + by + " never fetched");
  r.counter(prefix + ".bursts_skipped", voxel_->bursts_skipped[c], "bursts",
            "read bursts of sections ended by " + by + " never sent");
  r.counter(prefix + ".bursts_discarded", voxel_->bursts_discarded[c], "bursts",
            "read bursts in flight when " + by + " ended their section, discarded on arrival");
  r.formula(prefix + ".bytes_saved", "bytes",
            "voxel bytes not read because " + by + " ended sections early",
            [b = mem_->burst_bytes(), k = prefix + ".bursts_skipped"](const StatsView& v) {
              return double(v[k]) * double(b);
            });
}

void Chip::bind_depth_stats() {
  StatsRegistry& r = stats_;
  r.counter("chip.depth.samples_failed", stepper_->samples_failed_depth, "samples",
            "samples that failed the depth test (counted in chip.samples.processed; not issued "
            "into a pipeline)");
  r.counter("chip.depth.rays_stopped", stepper_->rays_stopped_depth, "rays",
            "rays ended by the depth stop rule (termination bit set)");
  r.counter("chip.depth.samples_skipped", stepper_->skipped_depth, "samples",
            "positions of depth-stopped rays the sample stepper passed, and the remaining "
            "positions of sections the depth stop rule ended (chip.depth.sections_ended)");
  r.counter("chip.depth.sections_ended", stepper_->sections_ended_depth, "sections",
            "sections ended early with at least one ray stopped by the depth stop rule (every "
            "ray that meets the volume had terminated; not in chip.ert.sections_ended)");
  bind_section_end_stats("chip.depth", 1, "the depth stop rule");
  if (plan_.near_skipping) bind_near_stats();
  r.counter("chip.depth.stamp_bursts", stamps_->bursts_read, "bursts",
            "read bursts of depth-buffer and colour-layer stamps");
  r.counter("chip.depth.stamp_bytes", stamps_->bytes_read, "bytes",
            "bytes of those bursts read from board memory");
  r.counter("chip.depth.stamps", stamps_->stamps_read, "stamps",
            "2x2 stamps read (every buffer the programming reads)");
  r.counter("chip.depth.stall_cycles", stepper_->depth_stall_cycles, "cycles",
            "cycles the sample stepper waited to start a section for its stamps");
  r.counter("chip.depth.queue_high_water", stamps_->queue_high_water, "bursts",
            "largest number of outstanding stamp read bursts");
  if (setup_.depth.writing()) {
    r.counter("chip.depth.write_stamps", writer_->depth_stamps, "stamps",
              "2x2 stamps of written depth buffers written back (one per stamp and buffer)");
    r.counter("chip.depth.write_bursts", writer_->depth_bursts, "bursts",
              "write bursts of those stamps (to each buffer's own place in board memory)");
    r.counter("chip.depth.write_bytes", writer_->depth_bytes, "bytes",
              "bytes of those bursts written to board memory");
    const rtl::DataSram<pipelines::DepthRecord>& rec = *stepper_->records();
    r.counter("chip.sram.depth_records.reads", rec.counters().reads, "words",
              "depth record SRAM reads (compositor, pixel writer)");
    r.counter("chip.sram.depth_records.writes", rec.counters().writes, "words",
              "depth record SRAM writes (section clear, compositor write-back)");
    r.formula("chip.sram.depth_records.bits", "bits", "depth record SRAM size (SRAM bits)",
              [b = rec.bytes() * 8](const StatsView&) { return double(b); });
  }
  r.formula("chip.load.depth_bytes", "bytes",
            "depth-buffer and colour-layer stamp bytes the host wrote into board memory (load)",
            [this](const StatsView&) { return double(load_.depth_bytes); });
  r.counter("chip.sram.depth_stamps.reads", stamps_->buffer.counters().reads, "words",
            "depth stamp buffer reads (depth tests, colour_in, colour_back)");
  r.counter("chip.sram.depth_stamps.writes", stamps_->buffer.counters().writes, "bursts",
            "stamp bursts written into the depth stamp buffer");
  r.formula("chip.sram.depth_stamps.bits", "bits", "depth stamp buffer size (SRAM bits)",
            [b = stamps_->buffer.bytes() * 8](const StatsView&) { return double(b); });
}

void Chip::bind_near_stats() {
  StatsRegistry& r = stats_;
  const SectionPlan& p = plan_;
  auto constant = [&r](const std::string& key, const char* unit, const std::string& what,
                       double value) { add_constant(r, key, unit, what, value); };
  const double bpu = double(host_->volume_layout().bursts_per_block());
  int buffers = 0;
  for (int k = 0; k < 2; ++k) buffers += setup_.depth.reads(k) ? 1 : 0;
  r.counter("chip.depth.near_slices", stepper_->near_slices, "slices",
            "slices left out in front of their section's near depth bound (every inside sample "
            "fails the depth tests): not fetched, z-interpolated or stepped");
  r.counter("chip.depth.near_rows", stepper_->near_rows, "rows",
            "rows of the other slices left out for the near bound (every inside sample fails) "
            "as the sample stepper passed them (one examined position each)");
  r.counter("chip.depth.near_samples", stepper_->near_samples, "samples",
            "inside positions of those slices and rows of rays live where they lie: failed "
            "samples not examined (counted in chip.samples.processed and "
            "chip.depth.samples_failed)");
  constant("chip.depth.near_planned_slices", "slices", "slices the plan leaves out for it",
           double(p.near_slices));
  constant("chip.depth.near_planned_positions", "samples", "inside positions of those slices",
           double(p.near_positions));
  constant("chip.depth.near_planned_rows", "rows",
           "rows of the other slices the plan leaves out for it", double(p.near_rows));
  constant("chip.depth.near_planned_row_positions", "samples", "inside positions of those rows",
           double(p.near_row_positions));
  constant("chip.depth.near_slabs_skipped", "slabs",
           "slabs of the plan without near skipping that the plan with it does not fetch",
           double(p.slabs_without_near - p.slabs));
  constant("chip.depth.near_bursts_skipped", "bursts",
           "read bursts of the plan without near skipping that the plan with it does not send",
           double(p.units_without_near - p.units) * bpu);
  constant("chip.depth.near_bytes_saved", "bytes", "voxel bytes of those bursts",
           double(p.units_without_near - p.units) * bpu * double(mem_->burst_bytes()));
  constant("chip.depth.near_zinterp_voxels_saved", "voxels",
           "z-interpolated voxels of the plan without near skipping that it does not make",
           double(p.voxels_without_near - p.voxels));
  // The busy cycles of the plan without near skipping less those of this one.
  std::uint64_t zc = 0;
  for (const SliceWork& w : p.near_work) zc += zi_->slice_cycles(w);
  for (const Section& s : p.sections)
    for (const SliceWork& w : s.slices) zc -= zi_->slice_cycles(w);
  constant("chip.depth.near_zinterp_cycles_saved", "cycles",
           "z-interpolator busy cycles of the plan without near skipping that it does not spend "
           "(slices left out, footprints narrowed by rows left out)",
           double(zc));
  constant("chip.sram.depth_bounds.bits", "bits",
           "depth bounds register file: per section and tested buffer, its least and greatest "
           "entry (2 x depth_bits)",
           double(p.sections.size()) * buffers * 2 * setup_.cfg.depth_bits);
  constant("chip.load.depth_bound_words", "words",
           "depth bound words the host wrote (one per section and tested buffer; load)",
           double(p.sections.size()) * buffers);
}

void Chip::bind_leap_stats() {
  StatsRegistry& r = stats_;
  const SectionPlan& p = plan_;
  auto constant = [&r](const std::string& key, const char* unit, const std::string& what,
                       double value) { add_constant(r, key, unit, what, value); };
  if (leap_.on()) {
    constant("chip.leap.block", "cells", "edge of a space-leaping block (space_leaping.block)",
             double(leap_.block));
    constant("chip.leap.bitmap_bits", "bits",
             "space-leaping bitmap size: one bit per block of the volume (SRAM bits)",
             double(leap_.size()));
    constant("chip.leap.bitmap_set", "bits",
             "bitmap bits set: blocks that may change a ray under this classification",
             double(leap_.set));
    constant("chip.leap.rule", "code",
             "the datapath's leaping rule: 0 none (nothing left out), 1 zero alpha, 2 MIP",
             double(static_cast<int>(leap_.rule)));
    constant("chip.load.leap_words", "words",
             "32-bit words of the space-leaping bitmap the host wrote into its SRAM (load)",
             double(leap_sram_.words()));
    constant("chip.leap.lookups", "bits", "bitmap bits the section planner read (row tests)",
             double(p.leap_lookups));
  }
  if (p.cut_leaping) {
    constant("chip.leap.cut_plane_planned_positions", "samples",
             "inside positions the plan leaves out because a cut plane gives them weight 0",
             double(p.cut_positions));
    constant("chip.leap.cut_plane_planned_rows", "rows",
             "rows of sample slices whose every inside sample has cut-plane weight 0",
             double(p.cut_rows));
    r.counter("chip.leap.cut_plane_positions", stepper_->leap_cut_positions, "samples",
              "of chip.leap.samples_skipped, the positions left out because a cut plane gives "
              "them weight 0 (the others lie in clear bitmap blocks)");
  }
  constant("chip.leap.planned_rows", "rows", "rows of sample slices the plan leaves out",
           double(p.leap_rows));
  constant("chip.leap.planned_trims", "rows",
           "rows of sample slices the plan shortens (samples at their ends left out)",
           double(p.leap_trims));
  constant("chip.leap.planned_slices", "slices",
           "sample slices the plan leaves out whole (no fetch, no z-interpolation)",
           double(p.leap_slices));
  const double bpu = double(host_->volume_layout().bursts_per_block());
  constant("chip.leap.bursts_skipped", "bursts",
           "read bursts of the plan without leaping that the plan with it does not fetch",
           double(p.units_without_leap - p.units) * bpu);
  constant("chip.leap.bytes_saved", "bytes", "voxel bytes of those bursts",
           double(p.units_without_leap - p.units) * bpu * double(mem_->burst_bytes()));
  constant("chip.leap.zinterp_voxels_saved", "voxels",
           "z-interpolated voxels of the plan without leaping that the plan with it does not make",
           double(p.voxels_without_leap - p.voxels));
  r.counter("chip.leap.rows_skipped", stepper_->leap_rows, "rows",
            "rows left out as the sample stepper passed them (one examined position each)");
  r.counter("chip.leap.rows_trimmed", stepper_->leap_trims, "rows",
            "rows shortened as the sample stepper passed them (one examined position each)");
  r.counter("chip.leap.slices_skipped", stepper_->leap_slices, "slices",
            "slices left out whole as the sample stepper passed them");
  r.counter("chip.leap.samples_skipped", stepper_->leap_positions, "samples",
            "inside positions left out (not through a pipeline; counted in "
            "chip.samples.processed or skipped_ert as the VP1000 would process them)");
}

std::string Chip::table(const FrameReport& r) const {
  std::ostringstream os;
  const auto v = [&](const std::string& n) { return stats_.value(frame_, n); };
  os << fmt::format("cycle model: {}\n", cfg_.describe());
  if (cfg_.faults.any())
    os << fmt::format("  FAULTS INJECTED (test build of the model): {} model errors counted\n",
                      errors_.count);
  os << fmt::format(
      "  frame: {} cycles = {:.3f} ms at {:g} MHz; {} sections of {}x{} rays{}, {} slabs\n",
      r.cycles, double(r.frame_ps) * 1e-9, core_.mhz(), plan_.sections.size(), plan_.section_width,
      plan_.section_height, plan_.auto_size ? " (auto)" : "", plan_.slabs);
  os << fmt::format("  load (not in the frame): {} bursts, {} memory cycles\n", r.load.bursts,
                    r.load.memory_cycles);
  if (plan_.cut_leaping)
    os << fmt::format("  cut-plane leaping: {} samples of weight 0 left out ({} rows whole)\n",
                      v("chip.leap.cut_plane_positions"), plan_.cut_rows);
  if (leap_.on())
    os << fmt::format(
        "  space leaping ({}^3 blocks, rule: {}): bitmap {} bits ({} set), built by the host{}; "
        "{} rows and {} slices left out, {} rows shortened ({} samples), {} bursts "
        "not fetched, {} bitmap lookups\n",
        leap_.block, leap_rule_name(leap_.rule), leap_.size(), leap_.set,
        r.load.leap_host_seconds > 0 ? fmt::format(" in {:.3f} CPU s", r.load.leap_host_seconds)
                                     : std::string(" and written by DMA"),
        v("chip.leap.rows_skipped"), v("chip.leap.slices_skipped"), v("chip.leap.rows_trimmed"),
        v("chip.leap.samples_skipped"),
        (plan_.units_without_leap - plan_.units) * host_->volume_layout().bursts_per_block(),
        plan_.leap_lookups);
  os << fmt::format(
      "  samples: {} processed, {} skipped by early termination, {} skipped by space leaping "
      "(of {} positions)\n",
      r.samples, r.skipped_ert, r.skipped_leap, r.positions);
  os << fmt::format("  samples per cycle: {:.3f} ({:.3f} per pipeline)\n", r.samples_per_cycle,
                    r.samples_per_cycle / cfg_.pipelines);
  os << fmt::format(
      "  early termination: {} rays terminated, {} sections ended early ({} slices, {} slabs "
      "and {} bursts = {} bytes not read, {} bursts discarded in flight, {} z-interpolator "
      "cycles saved)\n",
      r.rays_terminated, r.sections_ended, v("chip.ert.slices_skipped"),
      v("chip.ert.slabs_skipped"), v("chip.ert.bursts_skipped"),
      v("chip.ert.bursts_skipped") * mem_->burst_bytes(), v("chip.ert.bursts_discarded"),
      v("chip.ert.zinterp_cycles_saved"));
  if (setup_.depth.testing() || stamps_->on()) {
    os << fmt::format(
        "  depth unit: {} samples failed, {} rays stopped ({} positions passed); {} stamps in {} "
        "bursts ({} bytes) read, {} cycles waiting for them; stamp buffer {} bits\n",
        r.samples_failed_depth, r.rays_stopped_depth, r.skipped_depth, v("chip.depth.stamps"),
        v("chip.depth.stamp_bursts"), v("chip.depth.stamp_bytes"), v("chip.depth.stall_cycles"),
        stamps_->buffer.bytes() * 8);
    os << fmt::format(
        "  depth skipping: {} sections ended by the stop rule ({} slices, {} slabs and {} bursts "
        "= {} bytes not read, {} bursts discarded in flight, {} z-interpolator cycles saved)\n",
        v("chip.depth.sections_ended"), v("chip.depth.slices_skipped"),
        v("chip.depth.slabs_skipped"), v("chip.depth.bursts_skipped"),
        v("chip.depth.bursts_skipped") * mem_->burst_bytes(), v("chip.depth.bursts_discarded"),
        v("chip.depth.zinterp_cycles_saved"));
    const auto fv = [&](const std::string& n) {
      return static_cast<std::uint64_t>(stats_.formula_value(frame_, n));
    };
    if (plan_.near_skipping)
      os << fmt::format(
          "  near-bound skipping: {} slices and {} rows in front of their section's depth bound "
          "left out ({} failed samples not examined; {} slabs and {} bursts = {} bytes not "
          "read, {} z-interpolator cycles saved); bounds register {} bits\n",
          v("chip.depth.near_slices"), v("chip.depth.near_rows"), v("chip.depth.near_samples"),
          fv("chip.depth.near_slabs_skipped"), fv("chip.depth.near_bursts_skipped"),
          fv("chip.depth.near_bytes_saved"), fv("chip.depth.near_zinterp_cycles_saved"),
          fv("chip.sram.depth_bounds.bits"));
  }
  if (setup_.depth.writing())
    os << fmt::format(
        "  depth write-back: {} stamps in {} bursts ({} bytes) written; depth record SRAM {} "
        "bits\n",
        v("chip.depth.write_stamps"), v("chip.depth.write_bursts"), v("chip.depth.write_bytes"),
        stepper_->records()->bytes() * 8);
  const pipelines::TimedPipelines& pipes = stepper_->pipes;
  std::string st;
  for (const auto& s : pipes.stages()) st += fmt::format(" {}({})", s.name, s.latency);
  std::uint64_t conflicts = 0, held = 0;
  for (int p = 0; p < pipes.pipelines(); ++p) {
    conflicts += v(fmt::format("chip.pipe{}.port_conflicts", p));
    held += v(fmt::format("chip.pipe{}.input_held", p));
  }
  os << fmt::format("  pipeline stages (units {}):{} = {} registers\n",
                    cfg_.all_units ? "all" : "the scene needs", st, pipes.depth());
  os << fmt::format(
      "  accumulator banks: 2 x {}; {} compositor port conflicts, {} pipeline-cycles of "
      "back-pressure\n",
      cfg_.banks(), conflicts, held);
  os << fmt::format("  {:<22}{:>12}{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}\n",
                    "unit (cycles)", "busy", "memory", "buf_full", "downstr", "section", "upstream",
                    "hazard", "termin", "idle");
  auto row = [&](const std::string& name, const std::string& key) {
    os << fmt::format("  {:<22}", name);
    for (int i = 0; i < kCauses; ++i)
      os << fmt::format("{:>{}}", v(key + "." + cause_name(static_cast<Cause>(i))),
                        i == 0 ? 12 : 10);
    os << "\n";
  };
  row("voxel stepper", "chip.voxel_stepper");
  row("z-interpolator", "chip.zinterp");
  row("sample stepper", "chip.sample_stepper");
  for (int p = 0; p < cfg_.pipelines; ++p)
    row(fmt::format("pipeline {}", p), fmt::format("chip.pipe{}", p));
  row("pixel writer", "chip.pixel_writer");
  os << fmt::format("  moved: {} mini-blocks ({} bytes) read, {} pixels ({} bytes) written\n",
                    v("chip.voxel_stepper.mini_blocks"), v("chip.voxel_stepper.bytes"),
                    v("chip.pixel_writer.pixels"), v("chip.pixel_writer.bytes"));
  os << "  bytes per channel:";
  for (int ch = 0; ch < mem_->channels(); ++ch)
    os << " "
       << (v(fmt::format("memory.ch{}.bytes_read", ch)) +
           v(fmt::format("memory.ch{}.bytes_written", ch)));
  os << "\n";
  os << fmt::format(
      "  DDR: data bus {:.1f}% busy, {:.1f}% of peak {:.2f} GB/s, row-hit rate {:.1f}%\n",
      100 * r.ddr_utilisation, 100 * r.ddr_efficiency, cfg_.memory.peak_gbs(),
      100 * r.row_hit_rate);
  os << fmt::format(
      "  buffer high-water: voxel slice {} words, z-slice {} voxels, accumulators {} rays, "
      "read queue {} bursts\n",
      v("chip.sram.voxel_slice.high_water"), v("chip.sram.zslice.high_water"),
      v("chip.sram.accumulators.high_water"), v("chip.voxel_stepper.queue_high_water"));
  os << "  table lookups:";
  for (const TableMemory& t : tables_->tables())
    os << fmt::format(" {} {}", t.key, v("chip.sram." + t.key + ".reads"));
  os << fmt::format(" (host loaded {} table words)\n", r.load.table_words);
  os << fmt::format(
      "  SRAM ports: {} burst-cycles waiting for a voxel slice buffer write port, {} "
      "z-interpolator cycles added by its read ports\n",
      v("chip.voxel_stepper.write_port_waits"), v("chip.zinterp.port_limited_cycles"));
  return os.str();
}

}  // namespace vpsim::sequencer
