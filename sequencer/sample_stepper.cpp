#include "sequencer/sample_stepper.h"

#include <algorithm>

namespace vpsim::sequencer {

namespace {
constexpr std::uint32_t kTerminates = 1;  // token flag: the ray ends with this sample

// The scene's stages, the compositor last, over the banks of both accumulator sets.
pipelines::TimedPipelines make_pipelines(const ChipConfig& cfg, const SceneUnits& units) {
  std::vector<pipelines::StageSpec> stages = cfg.stages(units);
  const int compositor = static_cast<int>(stages.size()) - 1;
  return pipelines::TimedPipelines(cfg.pipelines, std::move(stages), compositor, 2 * cfg.banks());
}
}  // namespace

SampleStepper::SampleStepper(const ChipConfig& cfg, FrameState& f, const SampleGeometry& geo,
                             DatapathPayload& payload, const SceneUnits& units,
                             TableMemories& tables)
    : pipes(make_pipelines(cfg, units)),
      cfg_(cfg),
      f_(f),
      geo_(geo),
      payload_(payload),
      tables_(tables) {
  pipeline.resize(static_cast<std::size_t>(cfg.pipelines));
  banks_ = cfg.banks();
  const auto banks = static_cast<std::size_t>(banks_);
  bank_mask_ = (banks & (banks - 1)) == 0 ? banks - 1 : 0;
  accumulators = cfg.accumulator_sram();
  bitmap = cfg.bitmap_sram();
  for (AccumulatorSet& s : sets_) {
    s.terminated = std::make_unique<bool[]>(static_cast<std::size_t>(cfg.accumulator_rays));
    s.busy = std::make_unique<bool[]>(static_cast<std::size_t>(cfg.accumulator_rays));
  }
}

bool SampleStepper::start_section(Cycle c) {
  const Section& s = f_.plan->sections[section_];
  if (f_.accumulator_sets_busy >= 2) return false;
  ++f_.accumulator_sets_busy;
  accumulators.occupancy(std::uint64_t(f_.accumulator_sets_busy) * std::uint64_t(s.rays()));
  active_ = true;
  have_slice_ = false;
  slice_ = 0;
  width_ = s.x1 - s.x0 + 1;
  // Sections alternate between the two sets: the pixel writer frees them in order, so the
  // set of section i is free again once section i - 2 is written out.
  set_ = static_cast<int>(section_ % 2);
  AccumulatorSet& a = sets_[set_];
  a.section = s.index;
  a.in_flight = 0;
  a.issued_all = false;
  std::fill_n(a.terminated.get(), s.rays(), false);
  std::fill_n(a.busy.get(), s.rays(), false);
  term_ = a.terminated.get();
  busy_ = a.busy.get();
  bank_base_ = set_ * banks_;
  span_ = RowSpan{};  // no row yet
  xs_ = 0;
  skipped_leap += s.leaped_slice_samples;
  payload_.begin_section(s.x0, s.y0, s.x1, s.y1);
  if (s.slices.empty()) {  // nothing to sample (space leaping): final at once
    a.issued_all = true;
    finish(a, c);
    active_ = false;
    ++section_;
  }
  return true;
}

void SampleStepper::start_row() {
  const Section& s = f_.plan->sections[section_];
  span_ = geo_.row_span(zs_, ys_, s.x0, s.x1);
  skipped_leap += std::uint64_t(width_ - span_.size());
  xs_ = span_.first;
  row_base_ = std::ptrdiff_t(ys_ - s.y0) * width_ - s.x0;
}

void SampleStepper::finish(AccumulatorSet& a, Cycle ready) {
  a.finished = true;
  a.ready = ready;
}

void SampleStepper::retire(const pipelines::Token& t, Cycle c) {
  AccumulatorSet& a = sets_[t.set];
  accumulators.write(1);
  a.busy[t.ray] = false;
  if (t.flags & kTerminates) {
    a.terminated[t.ray] = true;
    ++rays_terminated;
    bitmap.write(1);
  }
  if (--a.in_flight == 0 && a.issued_all) finish(a, c + 1);
}

bool SampleStepper::next_sample(Cause upstream, std::size_t& ray, Cause& cause) {
  // The common case: the next position of the current row.
  if (xs_ <= span_.last && have_slice_) {
    ray = std::size_t(row_base_ + xs_);
    if (!term_[ray] && !busy_[ray]) return true;
  }
  for (;;) {
    if (!active_) {
      if (section_ >= f_.plan->sections.size()) {
        cause = Cause::Idle;
        return false;
      }
      cause = Cause::SectionSwitch;
      return false;  // the caller starts the next section
    }
    const Section& s = f_.plan->sections[section_];
    if (!have_slice_) {
      if (f_.zslices.empty() || f_.zslices.front() > now_) {
        cause = upstream == Cause::Busy ? Cause::Upstream
                : slice_ == 0           ? Cause::SectionSwitch
                : upstream == Cause::Memory || upstream == Cause::SectionSwitch ? Cause::Memory
                                                                                : Cause::Upstream;
        return false;
      }
      have_slice_ = true;
      zs_ = s.slices[slice_].zs;
      payload_.prepare_slice(zs_);
      ys_ = s.y0;
      start_row();
    }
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
      if (++slice_ == s.slices.size()) {
        AccumulatorSet& a = sets_[set_];
        a.issued_all = true;
        active_ = false;
        ++section_;
        if (a.in_flight == 0) finish(a, now_);  // every sample has already retired
      }
      continue;
    }
    ray = std::size_t(row_base_ + xs_);
    if (term_[ray]) {
      ++skipped_ert;
      bitmap.read(1);
      ++xs_;
      continue;
    }
    if (busy_[ray]) {
      cause = Cause::Hazard;
      return false;
    }
    return true;
  }
}

bool SampleStepper::tick(Cycle c, Cause upstream, std::vector<SectionDone>& out) {
  now_ = c;
  bool moved = false;
  pipes.advance([&](const pipelines::Token& t) {
    retire(t, c);
    moved = true;
  });
  const int n = cfg_.pipelines;
  int issued = 0, held = 0;
  Cause cause = Cause::Idle;
  bool starved = false;
  for (int p = 0; p < n; ++p) {
    UnitCycles& pc = pipeline[static_cast<std::size_t>(p)];
    if (!pipes.can_accept(p)) {
      pc.add(Cause::Downstream);
      ++held;
      continue;
    }
    std::size_t ray = 0;
    while (!starved && !next_sample(upstream, ray, cause)) {
      if (cause == Cause::SectionSwitch && !active_ && section_ < f_.plan->sections.size() &&
          start_section(c))
        continue;
      starved = true;
    }
    if (starved) {
      pc.add(cause);
      continue;
    }
    // Into pipeline p: the payload computes the sample now; the token carries the result's
    // effect on the termination bitmap to the compositor.
    pipelines::Token t;
    t.seq = samples;
    t.ray = static_cast<std::uint32_t>(ray);
    const std::size_t bank = bank_mask_ ? (ray & bank_mask_) : ray % std::size_t(banks_);
    t.bank = static_cast<std::uint32_t>(std::size_t(bank_base_) + bank);
    t.set = static_cast<std::uint32_t>(set_);
    t.flags = payload_.sample(xs_, ys_, zs_) ? kTerminates : 0;
    pipes.issue(p, t);
    busy_[ray] = true;
    ++sets_[set_].in_flight;
    accumulators.read(1);
    ++samples;
    ++issued;
    ++xs_;
    pc.add(Cause::Busy);
  }
  // Hand finished sections to the pixel writer in section order.
  for (bool more = true; more;) {
    more = false;
    for (AccumulatorSet& a : sets_)
      if (a.finished && a.section == hand_over_) {
        out.push_back({a.section, a.ready});
        a.finished = false;
        ++hand_over_;
        ++sections_done;
        more = true;
      }
  }
  if (issued > 0)
    cause = Cause::Busy;
  else if (held == n)
    cause = Cause::Downstream;
  cycles.add(cause);
  last_ = cause;
  if (issued > 0) tables_.samples(std::uint64_t(issued));
  return issued > 0 || moved;
}

void SampleStepper::describe(std::ostream& os) const {
  os << "    sample stepper: section " << section_ << "/" << f_.plan->sections.size()
     << (active_ ? ", active" : "") << ", slice " << slice_ << (have_slice_ ? " (held)" : "")
     << ", row " << ys_ << ", accumulator sets busy " << f_.accumulator_sets_busy << "/2, last "
     << cause_name(last_) << "\n";
  pipes.describe(os);
}

}  // namespace vpsim::sequencer
