#include "sequencer/pixel_writer.h"

#include <algorithm>

namespace vpsim::sequencer {

bool PixelWriter::tick(Cycle c, Tick now_ps) {
  if (queue_.empty()) {  // the common case: nothing to write
    cycles.add(Cause::Idle);
    last_ = Cause::Idle;
    return false;
  }
  Cause cause = Cause::Idle;
  int sent = 0;
  const Cycle mcycle = mem_.clock().cycle_at_or_after(now_ps);
  while (sent < cfg_.pixel_issue_per_cycle && !queue_.empty()) {
    const SectionDone& d = queue_.front();
    if (d.ready > c) {
      cause = Cause::Upstream;
      break;
    }
    const Section& s = f_.plan->sections[static_cast<std::size_t>(d.section)];
    if (!open_) {
      open_ = true;
      sx_ = s.x0 / 2;
      sy_ = s.y0 / 2;
      burst_ = 0;
    }
    const std::uint64_t addr = image_.burst_address(sx_, sy_, 0, burst_);
    if (!mem_.send(addr, true, mcycle)) {
      cause = Cause::Memory;
      break;
    }
    f_.burst_owner.push_back(-1);
    ++sent;
    bytes_written += mem_.burst_bytes();
    if (++burst_ < image_.bursts_per_block()) continue;
    burst_ = 0;
    ++stamps;
    const int px = std::min(2, s.x1 + 1 - 2 * sx_), py = std::min(2, s.y1 + 1 - 2 * sy_);
    pixels += std::uint64_t(px * py);
    if (++sx_ > s.x1 / 2) {
      sx_ = s.x0 / 2;
      if (++sy_ > s.y1 / 2) {
        open_ = false;
        queue_.pop_front();
        --f_.accumulator_sets_busy;
      }
    }
  }
  if (sent > 0) cause = Cause::Busy;
  cycles.add(cause);
  last_ = cause;
  return sent > 0;
}

void PixelWriter::describe(std::ostream& os) const {
  os << "    pixel writer: " << queue_.size() << " sections waiting"
     << (queue_.empty() ? "" : ", head section " + std::to_string(queue_.front().section)) << "\n";
}

}  // namespace vpsim::sequencer
