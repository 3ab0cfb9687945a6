// CommandProcessor — the chip's front end (docs/command-stream.md): the command decoder, the
// register file and the DMA engine. It executes the command stream a link::DeviceLink hands
// it, packet by packet:
//
//   WRITE_REG     register file writes (address and width checked; BadRegister, RegisterRange)
//   DMA_WRITE     the volume's fetch units into the DMA buffer (space VOLUME); the DMA engine
//                 writes them into board memory through the memory model (timed: a stream
//                 of write bursts, Chip::load) when the frame starts; the per-view tables
//                 into their DMA buffers (spaces 4..11), which the frame start writes into
//                 the table SRAMs
//   RENDER_START  latches the registers and tables into the datapath programming
//                 (program_from), builds the chip's units for it, loads the volume and the
//                 tables and runs the frame
//   STATUS_READ   the STATUS register
//   DMA_READ      bytes of the colour or depth buffer from board memory (after the frame)
//   COUNTER_READ  the frame's counters (the JSON of --stats)
//
// The chip is built from its hardware configuration (ChipConfig) and what the stream carried:
// the geometry registers (volume format, image size), the datapath registers and the tables.
// No scene and no host programming reach it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sequencer/chip.h"
#include "sequencer/link/frame.h"
#include "sequencer/register_map.h"

namespace vpsim::sequencer {

// The chip's programming rebuilt from a register file (values by register_map() index) and
// the tables' DMA bytes (by table space - kFirstTableSpace, with the entries written): the
// datapath setup its units use and the tables its SRAMs are loaded with. Refusals:
// RegisterRange (a value its register holds but the chip cannot use), BadDatapath (widths),
// NoTable (a table the programming uses is not wholly written), BadDmaAddress (entries past
// a table's size), BadTableEntry (an entry wider than its format).
struct TableDma {
  std::vector<std::uint8_t> bytes;
  std::vector<bool> written;  // per entry
};
struct ChipProgram {
  DatapathSetup setup;
  VolumeFormat volume;
  TableImage tables;
};
ChipProgram program_from(const std::vector<std::uint64_t>& regs, const TableDma (&tables)[8]);

class CommandProcessor {
 public:
  explicit CommandProcessor(const ChipConfig& cfg);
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
  std::uint64_t dma_bytes_written() const { return dma_written_; }      // volume DMA payload
  std::uint64_t table_bytes_written() const { return table_written_; }  // table DMA payload

 private:
  void write_register(std::uint32_t address, std::uint64_t value);
  void dma_write(link::PayloadReader& p);
  std::vector<std::uint8_t> dma_read(link::PayloadReader& p);
  void table_write(std::uint32_t space, std::uint64_t addr, const std::uint8_t* data,
                   std::size_t n);
  void leap_write(std::uint64_t addr, const std::uint8_t* data, std::size_t n);
  void depth_write(std::uint32_t space, std::uint64_t addr, const std::uint8_t* data,
                   std::size_t n);
  DepthInputs depth_inputs_from(const DatapathSetup& s) const;
  void start();

  ChipConfig cfg_;
  std::vector<std::uint64_t> regs_;  // by register map index
  bool volume_started_ = false;      // the first volume DMA fixed the volume format
  FetchGrid grid_;
  TableDma tables_[8];                // by table space - kFirstTableSpace
  TableDma leap_;                     // the space-leaping bitmap (space_leaping.block)
  TableDma depth_dma_[4];             // the depth unit's buffers (spaces 13..16)
  std::vector<std::uint8_t> volume_;  // the DMA buffer: fetch units, x fastest
  std::vector<bool> unit_written_;
  std::uint64_t units_written_ = 0;
  std::unique_ptr<Chip> chip_;
  FrameReport report_;
  std::uint64_t status_ = 0;
  std::uint64_t dma_written_ = 0, table_written_ = 0;
  double frame_cpu_ = 0.0, frame_wall_ = 0.0;
};

}  // namespace vpsim::sequencer
