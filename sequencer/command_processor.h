// CommandProcessor — the chip's front end (docs/command-stream.md): the command decoder, the
// register file and the DMA engine. It executes the command stream a link::DeviceLink hands
// it, packet by packet:
//
//   WRITE_REG     register file writes (address and width checked; BadRegister, RegisterRange)
//   DMA_WRITE     the volume's fetch units into the DMA buffer (space VOLUME); the DMA engine
//                 writes them into board memory through the memory model (timed: a stream
//                 of write bursts, Chip::load) when the frame starts
//   RENDER_START  latches the registers into the datapath programming, builds the chip's
//                 units, loads the volume and runs the frame
//   STATUS_READ   the STATUS register
//   DMA_READ      bytes of the colour or depth buffer from board memory (after the frame)
//   COUNTER_READ  the frame's counters (the JSON of --stats)
//
// The chip's construction-time parameters (its configuration, the scene's units and table
// sizes, the datapath programming that is not in the register map) come from the Scene it is
// built with; the registers of the map override the host's values (docs/command-stream.md
// says which are registers).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sequencer/chip.h"
#include "sequencer/link/frame.h"

namespace vpsim::sequencer {

// DMA address spaces.
enum class DmaSpace : std::uint32_t { Volume = 1, Colour = 2, Depth = 3 };

// Register map: docs/command-stream.md, "Register map" (command_processor.cpp).
inline constexpr std::uint64_t kChipId = 0x5650313000000001;  // "VP10", stream version 1
// STATUS bits.
inline constexpr std::uint64_t kStatusVolume = 1, kStatusDone = 2;

// The register values of a datapath programming, in map order (what the host writes).
std::vector<std::pair<std::uint32_t, std::uint64_t>> registers_of(const DatapathSetup& s);

class CommandProcessor {
 public:
  CommandProcessor(const Scene& scene, const ChipConfig& cfg, const pipelines::DatapathConfig& dp);
  ~CommandProcessor();

  // Executes one request; returns the response's data. Errors are vpsim::Error.
  std::vector<std::uint8_t> execute(const link::Frame& f);

  // The frame's options (testbench: VCD, progress, request trace), before RENDER_START.
  std::function<void(Chip&)> before_frame;
  VcdOptions vcd;
  std::function<void(int, int)> progress;

  bool done() const { return status_ & kStatusDone; }
  // After RENDER_START.
  Chip& chip();
  const FrameReport& report() const { return report_; }
  // Host CPU and wall seconds of the frame's run (the volume load excluded).
  double frame_cpu_seconds() const { return frame_cpu_; }
  double frame_wall_seconds() const { return frame_wall_; }
  std::uint64_t dma_bytes_written() const { return dma_written_; }  // volume DMA payload

 private:
  void write_register(std::uint32_t address, std::uint64_t value);
  void dma_write(link::PayloadReader& p);
  std::vector<std::uint8_t> dma_read(link::PayloadReader& p);
  void start();

  const Scene& scene_;
  ChipConfig cfg_;
  DatapathSetup setup_;  // the host's programming; the registers are applied at RENDER_START
  std::vector<std::uint64_t> regs_;  // by register map index
  FetchGrid grid_;
  std::vector<std::uint8_t> volume_;  // the DMA buffer: fetch units, x fastest
  std::vector<bool> unit_written_;
  std::uint64_t units_written_ = 0;
  std::unique_ptr<Chip> chip_;
  FrameReport report_;
  std::uint64_t status_ = 0;
  std::uint64_t dma_written_ = 0;
  double frame_cpu_ = 0.0, frame_wall_ = 0.0;
};

}  // namespace vpsim::sequencer
