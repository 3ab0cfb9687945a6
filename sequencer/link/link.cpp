#include "sequencer/link/link.h"

#include <algorithm>

#include "sim/error.h"

namespace vpsim::link {

std::vector<std::uint8_t> DeviceLink::respond(const Frame& f) {
  Frame r;
  r.opcode = static_cast<std::uint16_t>(f.opcode | kResponseBit);
  r.sequence = f.sequence;
  PayloadWriter w;
  try {
    if (f.sequence != expect_)
      fail("DroppedPacket", "the chip expected packet {} and received packet {} ({}): {} lost",
           expect_, f.sequence, opcode_name(f.opcode),
           f.sequence > expect_ ? "packets were" : "the stream is out of order or repeated");
    ++expect_;
    if (!known_opcode(f.opcode))
      fail("UnknownOpcode", "packet {}: opcode 0x{:04x} is not a command of stream version {}",
           f.sequence, f.opcode, kVersion);
    const std::vector<std::uint8_t> data = handler_(f);
    w.u32(kOk).bytes(data.data(), data.size());
  } catch (const Error& e) {
    const std::string& code = e.code();
    const std::string msg = e.what();
    w.u32(kFailed).u16(static_cast<std::uint16_t>(code.size()));
    w.bytes(reinterpret_cast<const std::uint8_t*>(code.data()), code.size());
    w.bytes(reinterpret_cast<const std::uint8_t*>(msg.data()),
            std::min<std::size_t>(msg.size(), kMaxPayload - 6 - code.size()));
  }
  r.payload = std::move(w.data());
  ++packets_;
  return encode(r);
}

std::vector<std::uint8_t> DeviceLink::receive(const std::uint8_t* data, std::size_t n) {
  std::vector<std::uint8_t> out;
  reader_.feed(data, n);
  Frame f;
  while (reader_.next(f)) {
    const std::vector<std::uint8_t> r = respond(f);
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

HostLink::HostLink(Transport& t, int window)
    : t_(t), window_(window), responses_("responses over " + t.name()) {
  if (window < 1 || window > 1024)
    fail("OutOfRange", "link window {} packets: must be 1..1024", window);
}

void HostLink::send(const Frame& f) {
  while (static_cast<int>(in_flight_.size()) >= window_) wait_one();
  const std::vector<std::uint8_t> bytes = encode(f);
  if (record_) {
    record_->write(reinterpret_cast<const char*>(bytes.data()),
                   static_cast<std::streamsize>(bytes.size()));
    if (!*record_) fail("WriteFailed", "could not write packet {} to the stream file", f.sequence);
  }
  Frame head;
  head.opcode = f.opcode;
  head.sequence = f.sequence;
  in_flight_.push_back(std::move(head));
  high_water_ = std::max(high_water_, static_cast<int>(in_flight_.size()));
  t_.send(bytes);
  ++sent_;
  bytes_ += bytes.size();
}

void HostLink::post(Opcode op, std::vector<std::uint8_t> payload) {
  Frame f;
  f.opcode = static_cast<std::uint16_t>(op);
  f.sequence = next_++;
  f.payload = std::move(payload);
  send(f);
}

void HostLink::post_raw(const Frame& f) {
  next_ = f.sequence + 1;
  send(f);
}

std::vector<std::uint8_t> HostLink::call(Opcode op, std::vector<std::uint8_t> payload) {
  post(op, std::move(payload));
  std::vector<std::uint8_t> data;
  while (!in_flight_.empty()) data = wait_one();
  return data;
}

void HostLink::drain() {
  while (!in_flight_.empty()) wait_one();
}

std::vector<std::uint8_t> HostLink::wait_one() {
  const Frame& want = in_flight_.front();
  Frame r;
  std::uint8_t buf[65536];
  for (;;) {
    if (responses_.next(r)) break;
    const std::size_t n = t_.receive(buf, sizeof buf);
    if (n) {
      responses_.feed(buf, n);
      continue;
    }
    if (!t_.pump()) {
      // Nothing came and the chip has nothing left to do: the packet never reached it.
      responses_.finish();
      fail("NoResponse",
           "{}: no response to packet {} ({}): the packet was lost before the chip (the chip "
           "acknowledged {} of {} packets)",
           t_.name(), want.sequence, opcode_name(want.opcode), sent_ - in_flight_.size(), sent_);
    }
  }
  PayloadReader p(r);
  const std::uint32_t status = p.u32("status");
  // An error is reported whichever packet it answers (a packet lost before it: DroppedPacket).
  if (status == kOk && (r.opcode != (want.opcode | kResponseBit) || r.sequence != want.sequence))
    fail("BadResponse", "{}: response {} ({}) does not answer the oldest packet {} ({})", t_.name(),
         r.sequence, opcode_name(r.opcode), want.sequence, opcode_name(want.opcode));
  in_flight_.pop_front();
  if (status == kOk) {
    const std::size_t n = p.left();
    const std::uint8_t* d = p.bytes(n, "data");
    return std::vector<std::uint8_t>(d, d + n);
  }
  const std::uint16_t clen = p.u16("error code length");
  const std::uint8_t* c = p.bytes(clen, "error code");
  const std::size_t mlen = p.left();
  const std::uint8_t* m = p.bytes(mlen, "error message");
  throw Error(std::string(c, c + clen), "chip: " + std::string(m, m + mlen));
}

void InProcessTransport::send(const std::vector<std::uint8_t>& bytes) {
  std::vector<std::uint8_t> b = bytes;
  if (fault && !fault(b)) return;
  to_chip_.push_back(std::move(b));
}

bool InProcessTransport::pump() {
  if (to_chip_.empty()) return false;
  while (!to_chip_.empty()) {
    const std::vector<std::uint8_t> b = std::move(to_chip_.front());
    to_chip_.pop_front();
    const std::vector<std::uint8_t> r = d_.receive(b.data(), b.size());
    from_chip_.insert(from_chip_.end(), r.begin(), r.end());
  }
  return true;
}

std::size_t InProcessTransport::receive(std::uint8_t* buf, std::size_t max) {
  const std::size_t n = std::min(max, from_chip_.size() - from_pos_);
  std::copy_n(from_chip_.begin() + static_cast<std::ptrdiff_t>(from_pos_), n, buf);
  from_pos_ += n;
  if (from_pos_ == from_chip_.size()) {
    from_chip_.clear();
    from_pos_ = 0;
  }
  return n;
}

std::uint64_t replay_file(const std::string& path, HostLink& host) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("NotFound", "cannot open the stream file {}", path);
  FrameReader reader(path);
  std::uint64_t packets = 0;
  std::vector<std::uint8_t> buf(1 << 16);
  Frame f;
  for (;;) {
    in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
    const std::size_t n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    reader.feed(buf.data(), n);
    while (reader.next(f)) {
      host.post_raw(f);
      ++packets;
    }
  }
  reader.finish();
  host.drain();
  return packets;
}

}  // namespace vpsim::link
