#include "sequencer/link/frame.h"

#include <zlib.h>

#include "sim/error.h"

namespace vpsim::link {
namespace {

std::uint64_t le(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t(p[i]) << (8 * i);
  return v;
}

std::uint32_t crc_of(const std::uint8_t* header, const std::uint8_t* payload, std::size_t n) {
  uLong c = crc32(0L, Z_NULL, 0);
  c = crc32(c, header, 16);
  // zlib's length is a uInt; payloads are at most kMaxPayload bytes.
  if (n) c = crc32(c, payload, static_cast<uInt>(n));
  return static_cast<std::uint32_t>(c);
}

}  // namespace

const char* opcode_name(std::uint16_t op) {
  switch (op & ~kResponseBit) {
    case 0x01:
      return "WRITE_REG";
    case 0x02:
      return "DMA_WRITE";
    case 0x03:
      return "RENDER_START";
    case 0x04:
      return "STATUS_READ";
    case 0x05:
      return "DMA_READ";
    case 0x06:
      return "COUNTER_READ";
    case 0x07:
      return "END";
    default:
      return "unknown";
  }
}

bool known_opcode(std::uint16_t op) {
  return op >= 0x01 && op <= 0x07;
}

std::vector<std::uint8_t> encode(const Frame& f) {
  if (f.payload.size() > kMaxPayload)
    fail("BadLength", "a {} packet of {} payload bytes is over the limit of {}",
         opcode_name(f.opcode), f.payload.size(), kMaxPayload);
  PayloadWriter w;
  w.u32(kMagic).u16(kVersion).u16(f.opcode).u32(f.sequence);
  w.u32(static_cast<std::uint32_t>(f.payload.size()));
  std::vector<std::uint8_t>& b = w.data();
  w.u32(crc_of(b.data(), f.payload.data(), f.payload.size()));
  b.insert(b.end(), f.payload.begin(), f.payload.end());
  return std::move(b);
}

void FrameReader::feed(const std::uint8_t* data, std::size_t n) {
  if (pos_ > 0 && pos_ == buf_.size()) {
    buf_.clear();
    pos_ = 0;
  }
  buf_.insert(buf_.end(), data, data + n);
}

bool FrameReader::next(Frame& out) {
  const std::size_t have = buf_.size() - pos_;
  if (have < kHeaderBytes) return false;
  const std::uint8_t* h = buf_.data() + pos_;
  const std::uint32_t magic = static_cast<std::uint32_t>(le(h, 4));
  if (magic != kMagic)
    fail("BadMagic", "{}: byte {}: 0x{:08x} is not a packet header (magic 0x{:08x} \"VPCS\")",
         source_, consumed_, magic, kMagic);
  const std::uint16_t version = static_cast<std::uint16_t>(le(h + 4, 2));
  if (version != kVersion)
    fail("BadVersion", "{}: byte {}: packet of stream version {}; this build reads version {}",
         source_, consumed_, version, kVersion);
  const std::uint16_t opcode = static_cast<std::uint16_t>(le(h + 6, 2));
  const std::uint32_t seq = static_cast<std::uint32_t>(le(h + 8, 4));
  const std::uint32_t length = static_cast<std::uint32_t>(le(h + 12, 4));
  if (length > kMaxPayload)
    fail("BadLength", "{}: byte {}: packet {} ({}) declares {} payload bytes, over the limit of {}",
         source_, consumed_, seq, opcode_name(opcode), length, kMaxPayload);
  if (have < kHeaderBytes + length) return false;
  const std::uint32_t crc = static_cast<std::uint32_t>(le(h + 16, 4));
  const std::uint32_t want = crc_of(h, h + kHeaderBytes, length);
  if (crc != want)
    fail("BadCrc",
         "{}: byte {}: packet {} ({}, {} bytes) has CRC32 0x{:08x}, its bytes give 0x{:08x}",
         source_, consumed_, seq, opcode_name(opcode), length, crc, want);
  out.opcode = opcode;
  out.sequence = seq;
  out.payload.assign(h + kHeaderBytes, h + kHeaderBytes + length);
  pos_ += kHeaderBytes + length;
  consumed_ += kHeaderBytes + length;
  return true;
}

void FrameReader::finish() const {
  const std::size_t left = buf_.size() - pos_;
  if (left)
    fail("Truncated", "{}: the stream ends {} bytes into a packet at byte {}", source_, left,
         consumed_);
}

const std::uint8_t* PayloadReader::bytes(std::size_t n, const char* what) {
  if (left() < n)
    fail("Truncated", "{} packet {}: {} needs {} bytes, {} left", opcode_name(f_.opcode),
         f_.sequence, what, n, left());
  const std::uint8_t* p = f_.payload.data() + pos_;
  pos_ += n;
  return p;
}

std::uint64_t PayloadReader::get(int n, const char* what) {
  return le(bytes(static_cast<std::size_t>(n), what), n);
}

}  // namespace vpsim::link
