#include "sequencer/sample_stepper.h"

#include <algorithm>

namespace vpsim::sequencer {

SampleStepper::SampleStepper(const ChipConfig& cfg, FrameState& f, const SampleGeometry& geo,
                             DatapathPayload& payload, bool gradients, bool shaded)
    : cfg_(cfg), f_(f), geo_(geo), payload_(payload) {
  latency_ = cfg.latency.total(gradients, shaded);
  pipeline.resize(static_cast<std::size_t>(cfg.pipelines));
  accumulators =
      rtl::Sram("ray accumulators", 2 * std::uint64_t(cfg.accumulator_rays), 8, cfg.pipelines);
  bitmap =
      rtl::Sram("termination bitmap", 2 * std::uint64_t(cfg.accumulator_rays), 1, cfg.pipelines);
  term_.resize(static_cast<std::size_t>(cfg.accumulator_rays));
  retire_.resize(static_cast<std::size_t>(cfg.accumulator_rays));
}

bool SampleStepper::start_section(Cycle c, std::vector<SectionDone>& out) {
  const Section& s = f_.plan->sections[section_];
  if (f_.accumulator_sets_busy >= 2) return false;
  ++f_.accumulator_sets_busy;
  accumulators.occupancy(std::uint64_t(f_.accumulator_sets_busy) * std::uint64_t(s.rays()));
  active_ = true;
  have_slice_ = false;
  slice_ = 0;
  width_ = s.x1 - s.x0 + 1;
  std::fill(term_.begin(), term_.begin() + s.rays(), 0);
  std::fill(retire_.begin(), retire_.begin() + s.rays(), 0);
  max_retire_ = c;
  skipped_leap += s.leaped_slice_samples;
  payload_.begin_section(s.x0, s.y0, s.x1, s.y1);
  if (s.slices.empty()) {
    out.push_back({s.index, c});
    active_ = false;
    ++section_;
    ++sections_done;
  }
  return true;
}

void SampleStepper::start_row() {
  const Section& s = f_.plan->sections[section_];
  span_ = geo_.row_span(zs_, ys_, s.x0, s.x1);
  skipped_leap += std::uint64_t(width_ - span_.size());
  xs_ = span_.first;
}

int SampleStepper::tick(Cycle c, Cause upstream, std::vector<SectionDone>& out) {
  const int n = cfg_.pipelines;
  int issued = 0;
  Cause cause = Cause::Idle;
  while (issued < n) {
    if (!active_) {
      if (section_ >= f_.plan->sections.size()) {
        cause = Cause::Idle;
        break;
      }
      if (!start_section(c, out)) {
        cause = Cause::SectionSwitch;
        break;
      }
      continue;
    }
    const Section& s = f_.plan->sections[section_];
    if (!have_slice_) {
      if (f_.zslices.empty() || f_.zslices.front() > c) {
        cause = upstream == Cause::Busy ? Cause::Upstream
                : slice_ == 0           ? Cause::SectionSwitch
                : upstream == Cause::Memory || upstream == Cause::SectionSwitch ? Cause::Memory
                                                                                : Cause::Upstream;
        break;
      }
      have_slice_ = true;
      zs_ = s.slices[slice_].zs;
      payload_.prepare_slice(zs_);
      ys_ = s.y0;
      start_row();
    }
    // Next sample position of the slice.
    if (xs_ > span_.last) {
      if (ys_ < s.y1) {
        ++ys_;
        start_row();
        continue;
      }
      // Slice done: its z-slice half is free again.
      f_.zslices.pop_front();
      have_slice_ = false;
      ++slices_sampled;
      ++gslice_;
      if (++slice_ == s.slices.size()) {
        out.push_back({s.index, max_retire_});
        active_ = false;
        ++section_;
        ++sections_done;
      }
      continue;
    }
    const std::size_t ray = std::size_t(ys_ - s.y0) * std::size_t(width_) + std::size_t(xs_ - s.x0);
    if (term_[ray]) {
      ++skipped_ert;
      bitmap.read(1);
      ++xs_;
      continue;
    }
    if (retire_[ray] > c) {
      cause = Cause::Hazard;
      break;
    }
    // Issue into pipeline `issued`.
    if (payload_.sample(xs_, ys_, zs_)) {
      term_[ray] = 1;
      ++rays_terminated;
      bitmap.write(1);
    }
    retire_[ray] = c + Cycle(latency_);
    max_retire_ = std::max(max_retire_, retire_[ray]);
    accumulators.read(1);
    accumulators.write(1);
    ++samples;
    ++issued;
    ++xs_;
  }
  for (int p = 0; p < n; ++p)
    pipeline[static_cast<std::size_t>(p)].add(p < issued ? Cause::Busy : cause);
  if (issued > 0) cause = Cause::Busy;
  cycles.add(cause);
  last_ = cause;
  return issued;
}

void SampleStepper::describe(std::ostream& os) const {
  os << "    sample stepper: section " << section_ << "/" << f_.plan->sections.size()
     << (active_ ? ", active" : "") << ", slice " << slice_ << (have_slice_ ? " (held)" : "")
     << ", row " << ys_ << ", accumulator sets busy " << f_.accumulator_sets_busy << "/2, last "
     << cause_name(last_) << "\n";
}

}  // namespace vpsim::sequencer
