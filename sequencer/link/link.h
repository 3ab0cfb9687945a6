// The command stream's link layer (docs/command-stream.md, "Flow control"): the host end
// (HostLink) numbers its packets and keeps at most `window` of them unacknowledged (credits);
// the chip end (DeviceLink) checks that packets arrive in sequence (a gap is
// Error("DroppedPacket")), hands each to the chip's command handler and answers each with one
// response (status, then data or the named error). The same two ends are used over every
// transport: in-process (InProcessTransport), a file (FileRecorder writes what the host
// sends; replay_file feeds a file to a chip) and USB (testbench/board).
#pragma once

#include <cstdint>
#include <deque>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "sequencer/link/frame.h"

namespace vpsim::link {

// Response status words.
inline constexpr std::uint32_t kOk = 0, kFailed = 1;

// Moves the host's bytes to the chip and the chip's back.
class Transport {
 public:
  virtual ~Transport() = default;
  virtual void send(const std::vector<std::uint8_t>& bytes) = 0;  // host -> chip
  // Up to `max` bytes from the chip; 0 when none are waiting. After a receive that returned 0
  // and a pump() that made no progress, the chip has nothing more to say.
  virtual std::size_t receive(std::uint8_t* buf, std::size_t max) = 0;
  // Lets the chip process what it was sent (in-process); false when it did nothing.
  virtual bool pump() { return false; }
  virtual std::string name() const = 0;
};

// The chip end: a handler per request; what it throws (vpsim::Error) goes back as the
// response's named error.
class DeviceLink {
 public:
  using Handler = std::function<std::vector<std::uint8_t>(const Frame&)>;
  DeviceLink(std::string source, Handler h) : reader_(std::move(source)), handler_(std::move(h)) {}
  // Takes bytes from the host; returns the responses' bytes to the complete packets.
  std::vector<std::uint8_t> receive(const std::uint8_t* data, std::size_t n);
  std::uint64_t packets() const { return packets_; }

 private:
  std::vector<std::uint8_t> respond(const Frame& f);
  FrameReader reader_;
  Handler handler_;
  std::uint32_t expect_ = 0;
  std::uint64_t packets_ = 0;
};

// The host end.
class HostLink {
 public:
  HostLink(Transport& t, int window = 8);
  // Sends a request without waiting for its response unless the window is full.
  void post(Opcode op, std::vector<std::uint8_t> payload);
  // A request whose response data is needed: sends it and waits for everything before it.
  std::vector<std::uint8_t> call(Opcode op, std::vector<std::uint8_t> payload = {});
  // A packet of a recorded stream, sent with its own sequence number (replay).
  void post_raw(const Frame& f);
  // Waits for every outstanding response.
  void drain();
  // Also writes every packet sent to `os` (recording); nullptr stops.
  void record(std::ostream* os) { record_ = os; }
  std::uint64_t packets_sent() const { return sent_; }
  std::uint64_t bytes_sent() const { return bytes_; }
  int window() const { return window_; }
  int high_water() const { return high_water_; }  // most packets ever in flight

 private:
  void send(const Frame& f);
  std::vector<std::uint8_t> wait_one();
  Transport& t_;
  int window_;
  FrameReader responses_;
  std::deque<Frame> in_flight_;  // requests sent, not acknowledged (sequence, opcode)
  std::uint32_t next_ = 0;
  std::uint64_t sent_ = 0, bytes_ = 0;
  int high_water_ = 0;
  std::ostream* record_ = nullptr;
};

// The chip in the same process: what the host sends reaches the DeviceLink when pumped.
class InProcessTransport final : public Transport {
 public:
  explicit InProcessTransport(DeviceLink& d) : d_(d) {}
  void send(const std::vector<std::uint8_t>& bytes) override;
  std::size_t receive(std::uint8_t* buf, std::size_t max) override;
  bool pump() override;
  std::string name() const override { return "in-process"; }
  // Fault injection (tests): a filter applied to each packet's bytes as sent; it may change
  // them or return false to drop the packet.
  std::function<bool(std::vector<std::uint8_t>&)> fault;

 private:
  DeviceLink& d_;
  std::deque<std::vector<std::uint8_t>> to_chip_;
  std::vector<std::uint8_t> from_chip_;
  std::size_t from_pos_ = 0;
};

// Replays the packets of a recorded stream file through `host` (its own framing checks, then
// the chip's); returns the packets replayed. A file that cannot be read is Error("NotFound").
std::uint64_t replay_file(const std::string& path, HostLink& host);

}  // namespace vpsim::link
