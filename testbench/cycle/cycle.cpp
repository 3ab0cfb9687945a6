#include "testbench/cycle/cycle.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>

#include "sequencer/command_processor.h"
#include "sequencer/host/stream_host.h"
#include "sequencer/link/link.h"
#include "sim/error.h"
#include "sim/host_time.h"
#include "sim/vcd.h"
#include "testbench/golden/golden.h"

namespace vpsim {
namespace {
std::string memory_vcd_path(const std::string& vcd) {
  const auto dot = vcd.rfind('.');
  return (dot == std::string::npos ? vcd : vcd.substr(0, dot)) + ".memory.vcd";
}

void parse_window(const std::string& w, Cycle& start, Cycle& end) {
  if (w.empty()) return;
  const auto colon = w.find(':');
  if (colon == std::string::npos) fail("BadOption", "--vcd-window {}: expected START:END", w);
  try {
    start = std::stoull(w.substr(0, colon));
    end = std::stoull(w.substr(colon + 1));
  } catch (const std::exception&) {
    fail("BadOption", "--vcd-window {}: START and END are core cycles", w);
  }
  if (end <= start) fail("BadOption", "--vcd-window {}: END must be after START", w);
}
}  // namespace

void add_cycle_options(CLI::App& cmd, CycleOptions& o) {
  cmd.add_option("--stats", o.stats_json, "cycle: write the frame's counters as JSON");
  cmd.add_option("--vcd", o.vcd, "cycle: VCD trace of pipeline valid/stall and memory");
  cmd.add_option("--vcd-window", o.vcd_window,
                 "cycle: START:END core cycles of the frame to trace (default all)");
  cmd.add_option("--mem-trace", o.mem_trace,
                 "cycle: memory-request trace of the frame (DRAMsim3 text format)");
  cmd.add_option("--mem-trace-map", o.mem_trace_map,
                 "cycle: trace addresses: physical (the model's) or linear (each request's "
                 "channel/bank/row/column under the linear map DRAMsim3 and Ramulator 2 share)");
  cmd.add_option("--mem-trace-format", o.mem_trace_format,
                 "cycle: trace format: dramsim3 or ramulator2 (LoadStoreTrace)");
  cmd.add_option("--record", o.record,
                 "cycle: write the frame's command stream to a file (vpsim replay)");
  cmd.add_option("--hw", o.hw_overrides,
                 "cycle: hardware parameter override key=value (repeatable)");
}

namespace {
// The chip in this process behind the command stream's link (docs/command-stream.md): the
// host driver's frame (stream_frame) or a recorded stream (replay) drives it. The chip is
// built from the hardware configuration and what the stream carries, nothing else.
struct InProcessChip {
  sequencer::CommandProcessor chip;
  link::DeviceLink device;
  link::InProcessTransport transport;
  link::HostLink host;
  explicit InProcessChip(const sequencer::ChipConfig& cfg)
      : chip(cfg),
        device("the chip's command stream",
               [this](const link::Frame& f) { return chip.execute(f); }),
        transport(device),
        host(transport) {}
};

// A frame's run on the in-process chip with the cycle options' traces and outputs.
class StreamRun {
 public:
  StreamRun(const sequencer::ChipConfig& cfg, const CycleOptions& o)
      : o_(o), t0_(std::chrono::steady_clock::now()), in_(traced(cfg, o)) {
    sequencer::CommandProcessor& cp = in_.chip;
    if (o.vcd.empty() && !o.vcd_window.empty())
      fail("BadOption", "--vcd-window {}: needs --vcd FILE", o.vcd_window);
    if (!o.vcd.empty()) {
      vcd_ = std::make_unique<VcdWriter>(o.vcd);
      cp.vcd.writer = vcd_.get();
      mem_vcd_ = std::make_unique<VcdWriter>(memory_vcd_path(o.vcd));
      cp.vcd.memory_writer = mem_vcd_.get();
      parse_window(o.vcd_window, cp.vcd.start, cp.vcd.end);
    }
    if (!o.mem_trace.empty()) {
      trace_.open(o.mem_trace);
      if (!trace_) fail("CantWrite", "--mem-trace {}: cannot open for writing", o.mem_trace);
    }
    if (!o.record.empty()) {
      record_.open(o.record, std::ios::binary);
      if (!record_) fail("CantWrite", "--record {}: cannot open for writing", o.record);
      in_.host.record(&record_);
    }
    tty_ = o.progress && !o.quiet && isatty(fileno(stdout));
    if (tty_)
      cp.progress = [](int done, int total) {
        fmt::print("\rsection {}/{}", done, total);
        std::fflush(stdout);
      };
    cp.before_frame = [this](sequencer::Chip& chip) {
      if (trace_.is_open()) chip.set_request_trace(&trace_);
    };
  }
  InProcessChip& in() { return in_; }

  // After the frame: the report, the counters, the stream's size.
  CycleRun finish(FunctionalResult result) {
    CycleRun run;
    run.result = std::move(result);
    sequencer::CommandProcessor& cp = in_.chip;
    if (record_.is_open() && !record_.flush())
      fail("CantWrite", "--record {}: write failed", o_.record);
    const auto t2 = std::chrono::steady_clock::now();
    sequencer::Chip& chip = cp.chip();
    run.report = cp.report();
    run.cpu_seconds = cp.frame_cpu_seconds();
    if (tty_) fmt::print("\r\033[K");
    run.seconds = cp.frame_wall_seconds();
    run.setup_seconds = std::chrono::duration<double>(t2 - t0_).count() - run.seconds;
    run.table = chip.table(run.report);
    if (!o_.stats_json.empty()) {
      std::ofstream f(o_.stats_json);
      if (!f) fail("CantWrite", "cannot write statistics to '{}'", o_.stats_json);
      f << chip.stats_json().dump(2) << "\n";
    }
    run.model_errors = chip.model_errors().count;
    run.first_model_error = chip.model_errors().first;
    run.link_packets = in_.host.packets_sent();
    run.link_bytes = in_.host.bytes_sent();
    run.dma_bytes = cp.dma_bytes_written();
    run.table_dma_bytes = cp.table_bytes_written();
    FunctionalStats& st = run.result.stats;
    st.samples = run.report.samples;
    st.samples_skipped_ert = run.report.skipped_ert;
    st.rays_terminated = run.report.rays_terminated;
    st.shaded_zero_gradient = run.report.shaded_zero_gradient;
    st.rays = std::uint64_t(chip.view().last_column) * std::uint64_t(chip.view().last_row);
    st.slices = chip.plan().sections.empty() ? 0 : chip.view().last_slice;
    st.seconds = run.seconds;
    Image& img = run.result.image;
    img.metadata["mode"] = "cycle";
    img.metadata["samples"] = std::to_string(st.samples);
    img.metadata["cycles"] = std::to_string(run.report.cycles);
    return run;
  }

 private:
  static sequencer::ChipConfig traced(const sequencer::ChipConfig& cfg, const CycleOptions& o) {
    if (o.mem_trace.empty() && (o.mem_trace_map != "physical" || o.mem_trace_format != "dramsim3"))
      fail("BadOption", "--mem-trace-map and --mem-trace-format need --mem-trace FILE");
    sequencer::ChipConfig c = cfg;
    c.memory.request_trace = {memory::RequestTrace::parse_map(o.mem_trace_map),
                              memory::RequestTrace::parse_format(o.mem_trace_format)};
    memory::check_request_trace(c.memory.request_trace, c.memory.geometry());
    return c;
  }
  const CycleOptions& o_;
  std::chrono::steady_clock::time_point t0_;
  InProcessChip in_;
  std::unique_ptr<VcdWriter> vcd_, mem_vcd_;
  std::ofstream trace_, record_;
  bool tty_ = false;
};

}  // namespace

CycleRun run_cycle(const Scene& scene, const sequencer::ChipConfig& cfg, const CycleOptions& o,
                   const pipelines::DatapathConfig& dp) {
  if (!o.replay.empty())
    fail("BadOption", "{}: a recorded stream is replayed by replay_cycle (vpsim replay)", o.replay);
  golden::check_scene(scene);  // the scene checks every tier makes
  StreamRun run(cfg, o);
  const sequencer::StreamFrame fr =
      sequencer::stream_frame(run.in().host, scene, sequencer::chip_setup(scene, dp), cfg);
  FunctionalResult res = result_from_codes(fr.image.codes, scene, dp);
  std::vector<std::uint32_t> written[2] = {fr.depth_written[0], fr.depth_written[1]};
  attach_depth_written(res, written);
  return run.finish(std::move(res));
}

CycleRun replay_cycle(const std::string& stream, const sequencer::ChipConfig& cfg,
                      const CycleOptions& o) {
  if (!o.record.empty()) fail("BadOption", "--record {}: a replay does not record", o.record);
  StreamRun run(cfg, o);
  sequencer::CommandProcessor& cp = run.in().chip;
  link::replay_file(stream, run.in().host);
  if (!cp.done()) fail("BadStream", "{}: the stream has no RENDER_START", stream);
  // The image as the recorded DMA_READs read it, from board memory, in the format the
  // stream's programming gave the chip.
  const sequencer::DatapathSetup& p = cp.chip().setup();
  FunctionalResult res =
      result_from_codes(std::move(cp.chip().image().codes), p.view.last_column, p.view.last_row,
                        p.comp.mode == BlendMode::SumAndCount, p.cfg);
  std::vector<std::uint32_t> written[2] = {cp.chip().depth_written(0), cp.chip().depth_written(1)};
  attach_depth_written(res, written);
  return run.finish(std::move(res));
}

void print_cycle_run(const CycleRun& r, const CycleOptions& o) {
  if (!o.quiet) {
    fmt::print("{}", r.table);
    fmt::print(
        "  command stream: {} packets, {} bytes from the host ({} bytes of volume DMA, {} of "
        "table DMA){}\n",
        r.link_packets, r.link_bytes, r.dma_bytes, r.table_dma_bytes,
        o.replay.empty() ? "" : ", replayed from " + o.replay);
    if (!o.record.empty()) fmt::print("wrote {}\n", o.record);
    if (!o.stats_json.empty()) fmt::print("wrote {}\n", o.stats_json);
    if (!o.vcd.empty()) fmt::print("wrote {} and {}\n", o.vcd, memory_vcd_path(o.vcd));
    if (!o.mem_trace.empty()) fmt::print("wrote {}\n", o.mem_trace);
    fmt::print(
        "host: setup, volume load and read-back {:.3f} s, frame {:.3f} s ({:.3f} s CPU, {:.3g} "
        "samples "
        "per CPU second)\n",
        r.setup_seconds, r.seconds, r.cpu_seconds,
        r.cpu_seconds > 0 ? double(r.report.samples) / r.cpu_seconds : 0.0);
  }
}

CycleRun run_cycle_render(const Scene& scene, const sequencer::ChipConfig& cfg,
                          const CycleOptions& o, const pipelines::DatapathConfig& dp) {
  CycleRun r = run_cycle(scene, cfg, o, dp);
  print_cycle_run(r, o);
  return r;
}

CycleRun replay_cycle_render(const sequencer::ChipConfig& cfg, const CycleOptions& o) {
  CycleRun r = replay_cycle(o.replay, cfg, o);
  print_cycle_run(r, o);
  return r;
}

}  // namespace vpsim
