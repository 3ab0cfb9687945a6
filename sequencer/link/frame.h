// The command stream's framing (docs/command-stream.md, "Framing"): every packet between the
// host and the chip is a 20-byte little-endian header and a payload,
//
//   magic u32 "VPCS" | version u16 | opcode u16 | sequence u32 | length u32 | crc32 u32
//
// where crc32 (zlib) covers the first 16 header bytes and the payload. The same framing is
// shared by every transport (in-process, file, USB). FrameReader parses a byte stream into
// frames incrementally and refuses, with a named error, a wrong magic (BadMagic), an unknown
// version (BadVersion), a payload over kMaxPayload (BadLength), a CRC mismatch (BadCrc) and a
// stream that ends inside a frame (Truncated).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vpsim::link {

inline constexpr std::uint32_t kMagic = 0x53435056;  // "VPCS" in file order
inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::size_t kHeaderBytes = 20;
inline constexpr std::uint32_t kMaxPayload = 1u << 20;  // 1 MiB

// Opcodes (docs/command-stream.md, "Commands"). Responses carry the request's opcode with
// bit 15 set and the request's sequence number.
enum class Opcode : std::uint16_t {
  WriteReg = 0x01,     // (u32 address, u64 value)*: register writes
  DmaWrite = 0x02,     // u32 space, u64 address, data: into board memory or a table SRAM
  RenderStart = 0x03,  // (empty): starts the frame
  StatusRead = 0x04,   // (empty) -> status register
  DmaRead = 0x05,      // u32 space, u64 address, u32 length -> data
  CounterRead = 0x06,  // (empty) -> (u16 name length, name, u64 value)*: frame counters
  End = 0x07,          // (empty): end of the stream
};
inline constexpr std::uint16_t kResponseBit = 0x8000;

const char* opcode_name(std::uint16_t op);  // "WRITE_REG", ...; "unknown" otherwise
bool known_opcode(std::uint16_t op);        // a request opcode of the list above

struct Frame {
  std::uint16_t opcode = 0;
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> payload;
};

// Header and payload with the CRC filled in. A payload over kMaxPayload is Error("BadLength").
std::vector<std::uint8_t> encode(const Frame& f);

class FrameReader {
 public:
  // `source` names the stream in error messages ("stream.vpcs", "USB 1-4", ...).
  explicit FrameReader(std::string source) : source_(std::move(source)) {}
  void feed(const std::uint8_t* data, std::size_t n);
  // The next complete frame, or false when more bytes are needed. Throws on a bad header or
  // CRC (the stream's byte offset in the message).
  bool next(Frame& out);
  // The stream has ended: bytes of an incomplete frame left are Error("Truncated").
  void finish() const;
  std::uint64_t offset() const { return consumed_; }

 private:
  std::string source_;
  std::vector<std::uint8_t> buf_;
  std::size_t pos_ = 0;
  std::uint64_t consumed_ = 0;  // stream offset of buf_[pos_]
};

// Little-endian payload builder and reader (a short read is Error("Truncated") naming `what`).
class PayloadWriter {
 public:
  PayloadWriter& u16(std::uint16_t v) { return put(v, 2); }
  PayloadWriter& u32(std::uint32_t v) { return put(v, 4); }
  PayloadWriter& u64(std::uint64_t v) { return put(v, 8); }
  PayloadWriter& bytes(const std::uint8_t* p, std::size_t n) {
    b_.insert(b_.end(), p, p + n);
    return *this;
  }
  std::vector<std::uint8_t>& data() { return b_; }

 private:
  PayloadWriter& put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
  std::vector<std::uint8_t> b_;
};

class PayloadReader {
 public:
  PayloadReader(const Frame& f) : f_(f) {}
  std::uint16_t u16(const char* what) { return static_cast<std::uint16_t>(get(2, what)); }
  std::uint32_t u32(const char* what) { return static_cast<std::uint32_t>(get(4, what)); }
  std::uint64_t u64(const char* what) { return get(8, what); }
  const std::uint8_t* bytes(std::size_t n, const char* what);
  std::size_t left() const { return f_.payload.size() - pos_; }

 private:
  std::uint64_t get(int n, const char* what);
  const Frame& f_;
  std::size_t pos_ = 0;
};

}  // namespace vpsim::link
