#include "sequencer/sample_stepper.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>

#include "pipelines/depth_test.h"
#include "pipelines/interpolate.h"

namespace vpsim::sequencer {

namespace {
constexpr std::uint32_t kInert = 1;  // token flag: an inert sample (SampleDatapath)

// The positions of left-out part `p` of a row outside the part its cut planes keep.
std::uint64_t cut_plane_positions(const Section::RowKeep& k, int x0, const RowSpan& p) {
  const int first = std::max(p.first, x0 + k.cut_first), last = std::min(p.last, x0 + k.cut_last);
  return std::uint64_t(p.size() - RowSpan{first, last}.size());
}

// The scene's stages, the compositor last, over the banks of both accumulator sets.
pipelines::TimedPipelines make_pipelines(const ChipConfig& cfg, const SceneUnits& units) {
  std::vector<pipelines::StageSpec> stages = cfg.stages(units);
  const int compositor = static_cast<int>(stages.size()) - 1;
  return pipelines::TimedPipelines(cfg.pipelines, std::move(stages), compositor, 2 * cfg.banks());
}
}  // namespace

SampleStepper::SampleStepper(const ChipConfig& cfg, FrameState& f, const SampleGeometry& geo,
                             DatapathSetup& host, const SceneUnits& units, TableMemories& tables,
                             const RecordLayout& layout, rtl::DataSram<ZRecord>& zslices)
    : pipes(make_pipelines(cfg, units)),
      accumulators(cfg.accumulator_sram(), "compositor or pixel writer", "section"),
      bitmap(cfg.bitmap_sram()),
      cfg_(cfg),
      f_(f),
      geo_(geo),
      host_(host),
      dp_(host, tables, layout, cfg.skip_inert),
      zbuf_(zslices) {
  pipeline.resize(static_cast<std::size_t>(cfg.pipelines));
  for (int k = 0; k < layout.channels(); ++k) border_.c[k] = host.border_record[k];
  banks_ = cfg.banks();
  const auto banks = static_cast<std::size_t>(banks_);
  bank_mask_ = (banks & (banks - 1)) == 0 ? banks - 1 : 0;
  for (int i = 0; i < 2; ++i) {
    AccumulatorSet& s = sets_[i];
    s.base = std::uint64_t(i) * std::uint64_t(cfg.accumulator_rays);
    s.terminated = std::make_unique<bool[]>(static_cast<std::size_t>(cfg.accumulator_rays));
    s.busy = std::make_unique<bool[]>(static_cast<std::size_t>(cfg.accumulator_rays));
    s.pending = std::make_unique<std::uint32_t[]>(static_cast<std::size_t>(cfg.accumulator_rays));
    s.pending_failed =
        std::make_unique<std::uint32_t[]>(static_cast<std::size_t>(cfg.accumulator_rays));
    s.stopped = std::make_unique<bool[]>(static_cast<std::size_t>(cfg.accumulator_rays));
  }
  // The stages with a function between interpolation (at issue) and the compositor, which
  // come in StageKind's order (ChipConfig::stages).
  int last = -1;
  for (const auto& st : pipes.stages()) {
    const StageKind k = stage_kind(st.name);
    if (static_cast<int>(k) <= last)
      fail("BadParam", "sample stepper: stage '{}' out of the pipeline's order", st.name);
    last = static_cast<int>(k);
    if (k != StageKind::Interpolation && k != StageKind::Compositing) pure_ |= stage_bit(k);
  }
  // One register file entry per stage register: no more tokens can be in flight.
  const std::size_t entries = std::size_t(cfg.pipelines) * std::size_t(pipes.depth());
  regs_.resize(entries);
  for (std::size_t i = entries; i-- > 0;) free_.push_back(static_cast<std::uint32_t>(i));
  free_top_ = free_.size();
}

void SampleStepper::model_error(const std::string& m) {
  rtl::report_model_error(errors_, fmt::format("sample stepper at cycle {}: {}", now_, m));
}

void SampleStepper::set_depth(DepthStamps* d) {
  stamps_ = d && d->on() ? d : nullptr;
  depth_on_ = host_.depth.testing();
  // A buffer sent only to be written back is held, not tested.
  for (int k = 0; k < 2; ++k) reads_[k] = stamps_ && stamps_->used(k) && host_.depth.reads(k);
  layer_in_ = stamps_ && stamps_->used(2);
  if (host_.depth.writing() && !records_) {
    // One word per ray of both sets: a valid bit and a 24-bit code per filter in use.
    const int filters = (host_.depth.write[0] == DepthWrite::FirstHit ||
                         host_.depth.write[1] == DepthWrite::FirstHit) +
                        (host_.depth.write[0] == DepthWrite::Termination ||
                         host_.depth.write[1] == DepthWrite::Termination);
    const rtl::Sram acc = cfg_.accumulator_sram();
    records_ = std::make_unique<rtl::DataSram<pipelines::DepthRecord>>(
        rtl::Sram("depth records", acc.words(), 4 * filters, acc.read_ports(), acc.write_ports()),
        "compositor or pixel writer", "section");
    records_->set_errors(errors_);
  }
}

bool SampleStepper::start_section(Cycle c) {
  const Section& s = f_.plan->sections[section_];
  if (f_.accumulator_sets_busy >= 2) return false;
  if (stamps_ && !stamps_->ready(s.index, c)) {  // its depth stamps are still on their way
    if (stall_counted_ != c) ++depth_stall_cycles;
    stall_counted_ = c;
    return false;
  }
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
  a.tag = std::uint32_t(s.index) + 1;
  a.in_flight = 0;
  a.issued_all = false;
  a.rays = s.rays();
  a.bits_set = s.rays() - s.lit_rays;
  for (int i = 0; i < s.rays(); ++i) a.terminated[i] = !s.lit[static_cast<std::size_t>(i)];
  std::fill_n(a.busy.get(), s.rays(), false);
  std::fill_n(a.pending.get(), s.rays(), 0u);
  std::fill_n(a.pending_failed.get(), s.rays(), 0u);
  std::fill_n(a.stopped.get(), s.rays(), false);
  a.any_stopped = false;
  leap_next_ = 0;
  leap_ys_ = s.y0;
  row_cut_ = RowCut::None;
  // Flash clear of the set's accumulators (per-word valid bits): every word holds an empty
  // ray of this section.
  const pipelines::RayAccumulator empty;
  if (!layer_in_) {
    for (int i = 0; i < s.rays(); ++i) accumulators.write(a.base + std::uint64_t(i), empty, a.tag);
  } else {
    // The front layer: each ray starts from its colour_in entry; one whose alpha already
    // reaches the termination threshold is terminated before its first sample.
    const pipelines::CompositorConfig& k = host_.comp;
    for (int i = 0; i < s.rays(); ++i) {
      pipelines::RayAccumulator r;
      stamps_->colour(set_, s, s.x0 + i % width_, s.y0 + i / width_, 2, r.c);
      accumulators.write(a.base + std::uint64_t(i), r, a.tag);
      if (k.ert && !a.terminated[i] &&
          static_cast<__int128>(r.c[3]) * ((std::int64_t{1} << k.ert_bits) - 1) >=
              static_cast<__int128>(k.ert_code) << k.f) {
        a.terminated[i] = true;
        ++a.bits_set;
      }
    }
  }
  if (records_)  // flash clear: every ray of the section has recorded nothing
    for (int i = 0; i < s.rays(); ++i)
      records_->write(a.base + std::uint64_t(i), pipelines::DepthRecord{}, a.tag);
  set_state_ = &a;
  term_ = a.terminated.get();
  busy_ = a.busy.get();
  bank_base_ = set_ * banks_;
  span_ = RowSpan{};  // no row yet
  xs_ = 0;
  end_early_ = false;
  skipped_leap += s.leaped_slice_samples;
  // Slices left out in front of the section's near bound: every inside sample of them fails
  // the depth tests (with verdict Fail) and none precedes another sample of the section, so
  // each of a ray live at the start counts as the processed, failed sample the chip without
  // near skipping would have examined; those of rays terminated at the start (a front colour
  // layer's alpha) as skipped by termination. Not stepped: no cycle, no budget.
  for (const Section::LeapedSlice& l : s.near) {
    std::uint64_t live = 0, ert = 0;
    for (int y = s.y0; y <= s.y1; ++y) {
      const RowSpans sp = geo_.row_spans(l.zs, y, s.x0, s.x1);
      skipped_leap += std::uint64_t(width_ - sp.size());
      const bool* t = term_ + std::ptrdiff_t(y - s.y0) * width_ - s.x0;
      for (int i = 0; i < sp.n; ++i)
        for (int x = sp.span[i].first; x <= sp.span[i].last; ++x) ++(t[x] ? ert : live);
    }
    samples += live;
    samples_failed_depth += live;
    near_samples += live;
    skipped_ert += ert;
    ++near_slices;
  }
  if (s.slices.empty() && s.leaped.empty()) {  // nothing to sample (space leaping): final at once
    a.issued_all = true;
    finish(a, c);
    active_ = false;
    ++section_;
  }
  return true;
}

void SampleStepper::start_row() {
  const Section& s = f_.plan->sections[section_];
  spans_ = geo_.row_spans(zs_, ys_, s.x0, s.x1);
  clean_ = RowSpan{};  // set below with the DDA registers
  span_index_ = 0;
  span_ = spans_.empty() ? RowSpan{} : spans_.span[0];
  skipped_leap += std::uint64_t(width_ - spans_.size());
  xs_ = span_.first;
  row_base_ = std::ptrdiff_t(ys_ - s.y0) * width_ - s.x0;
  // Space leaping: the parts of the span the plan leaves out, passed (and charged) by
  // next_sample at the row's end.
  cut_[0] = cut_[1] = RowSpan{};
  cut_plane_part_ = 0;
  if (const Section::RowKeep* k = span_.empty() ? nullptr : s.keep(slice_, ys_)) {
    const int first = s.x0 + k->first, last = s.x0 + k->last;
    if (first > last) {
      cut_[0] = span_;
      row_cut_ = k->near ? RowCut::WholeNear : RowCut::Whole;
      span_.last = span_.first - 1;
    } else if (first > span_.first || last < span_.last) {
      cut_[0] = RowSpan{span_.first, first - 1};
      cut_[1] = RowSpan{last + 1, span_.last};
      row_cut_ = RowCut::Ends;
      span_ = RowSpan{first, last};
    }
    cut_plane_part_ =
        k->near ? 0
                : cut_plane_positions(*k, s.x0, cut_[0]) + cut_plane_positions(*k, s.x0, cut_[1]);
    xs_ = span_.first;
  }
  if (span_.empty()) {
    xs_ = span_.first;
    return;
  }
  // The DDA registers at the row's first inside sample (Fig. 6).
  xv_ = geo_.xv(xs_, ys_, zs_);
  yv_ = geo_.yv(xs_, ys_, zs_);
  d_ = host_.depth_at(xs_, ys_, zs_);
  // The row's samples whose four cells are neither border cells nor outside the slice's
  // footprint (for issue; the x_v, y_v registers step along the row as geo_'s do).
  const SliceWork& w = *work_;
  const int lo[2] = {std::max(0, w.x0), std::max(0, w.y0)};
  const int hi[2] = {std::min(host_.nx - 1, w.x1), std::min(host_.ny - 1, w.y1)};
  clean_ = geo_.cells_within(zs_, ys_, s.x0, s.x1, lo, hi);
}

void SampleStepper::step_x(int n) {
  xs_ += n;
  xv_ += n * host_.dxx;
  yv_ += n * host_.dyx;
  d_ += n * host_.dDx;
}

void SampleStepper::finish(AccumulatorSet& a, Cycle ready) {
  // Every sample has retired: the positions left out since each ray's last sample are
  // processed samples, or skipped by termination if that sample terminated the ray.
  // Those of near rows of a live ray are failed samples as well.
  for (int i = 0; i < a.rays; ++i)
    if (const std::uint32_t n = a.pending[i]) {
      if (!a.terminated[i])
        settle_live(a, std::size_t(i));
      else
        (a.stopped[i] ? skipped_depth : skipped_ert) += n;
      a.pending[i] = 0;
      a.pending_failed[i] = 0;
    }
  a.finished = true;
  a.ready = ready;
}

[[gnu::always_inline]] inline void SampleStepper::grant_row(const pipelines::Token* row,
                                                            std::uint64_t mask) {
  rtl::DataSram<pipelines::RayAccumulator>::Accesses acc(accumulators);
  rtl::DataSram<pipelines::DepthRecord>* const records = records_.get();
  SampleRegs* const regs = regs_.data();
  for (; mask; mask &= mask - 1) {
    const pipelines::Token& t = row[std::countr_zero(mask)];
    const AccumulatorSet& a = sets_[t.set];
    const std::uint64_t addr = a.base + t.ray;
    const std::uint32_t tag = a.tag;
    // The depth record beside the accumulator word (same grant); written back at retire.
    if (records) regs[t.data].rec = records->read_for_update(addr, tag);
    if (t.flags & kInert) {  // the read happens; the ray stays as it is (written back at retire)
      // Alpha 0 (inert samples exist only without a termination filter): first_hit records
      // nothing, the record goes back as it was.
      acc.read_for_update(addr, tag);
      continue;
    }
    SampleRegs& r = regs[t.data];
    // The stages between interpolation and the compositor (pure functions of the token's data
    // and of table SRAMs that are constant during the frame), in stage order.
    dp_.run_stages(pure_, r);
    // The granted accumulator read; the write-back happens at retire.
    dp_.composite(r, acc.read_for_update(addr, tag));
    if (records && !r.drop) record(r, r.c[3], r.acc.c[3]);
  }
  acc.done();
}

void SampleStepper::record(SampleRegs& r, std::int64_t a, std::int64_t acc) const {
  const pipelines::CompositorConfig& k = host_.comp;
  pipelines::depth_record(r.rec, static_cast<std::uint32_t>(pipelines::depth_code(r.depth, k)), a,
                          acc, k.mode == BlendMode::BackToFront, k.ert_code, k.ert_bits, host_.cf);
}

[[gnu::always_inline]] inline void SampleStepper::retire_row(const pipelines::Token* row,
                                                             std::uint64_t mask, Cycle c) {
  rtl::DataSram<pipelines::RayAccumulator>::Accesses acc(accumulators);
  rtl::DataSram<pipelines::DepthRecord>* const records = records_.get();
  const SampleRegs* const regs = regs_.data();
  std::uint32_t* const free = free_.data();
  std::size_t top = free_top_;
  for (; mask; mask &= mask - 1) {
    const pipelines::Token& t = row[std::countr_zero(mask)];
    AccumulatorSet& a = sets_[t.set];
    const std::uint64_t addr = a.base + t.ray;
    // Both branches write the depth record and clear the busy bit (the same steps after the
    // branch make GCC 12's loop 0.3-0.5 % of ct_head_headsq's frame longer).
    if (t.flags & kInert) {
      // The word as it was. No stage ran on the sample and clear_regs left it not terminated:
      // its registers are read only for the depth record.
      acc.fill(addr, a.tag);
      if (records) records->write(addr, regs[t.data].rec, a.tag);
      a.busy[t.ray] = false;
    } else {
      const SampleRegs& r = regs[t.data];
      acc.write(addr, r.acc, a.tag);
      if (records) records->write(addr, r.rec, a.tag);
      a.busy[t.ray] = false;
      if (r.terminated && !a.terminated[t.ray]) {
        a.terminated[t.ray] = true;
        ++rays_terminated;
        bitmap.write(1);
        if (++a.bits_set == a.rays && active_ && &a == &sets_[set_]) end_early_ = true;
      }
    }
    free[top++] = t.data;
    if (--a.in_flight == 0 && a.issued_all) finish(a, c + 1);
  }
  free_top_ = top;
  acc.done();
}

bool SampleStepper::advance_in_order(Cycle c) {
  bool moved = false;
  pipes.advance([&](const pipelines::Token& t) { grant_row(&t, 1); },
                [&](const pipelines::Token& t) {
                  retire_row(&t, 1, c);
                  moved = true;
                });
  return moved;
}

// The bitmap of the current section is full: every ray that meets the volume has terminated.
void SampleStepper::end_section_early() {
  const Section& s = f_.plan->sections[section_];
  std::uint64_t ert = 0, leap = 0;
  if (have_slice_) {
    if (xs_ <= span_.last) ert += std::uint64_t(span_.last - xs_ + 1);
    for (int i = span_index_ + 1; i < spans_.n; ++i) ert += std::uint64_t(spans_.span[i].size());
    if (row_cut_ != RowCut::None)
      ert += std::uint64_t(cut_[0].size() + cut_[1].size());  // not yet passed
    row_cut_ = RowCut::None;
    for (int y = ys_ + 1; y <= s.y1; ++y) {
      const RowSpans sp = geo_.row_spans(zs_, y, s.x0, s.x1);
      ert += std::uint64_t(sp.size());
      leap += std::uint64_t(width_ - sp.size());
    }
    ++slice_;
    have_slice_ = false;
  }
  const bool more_slices = slice_ < s.slices.size(), leap_more = leap_next_ < s.leaped.size();
  for (std::size_t k = slice_; k < s.slices.size(); ++k) {
    ert += s.slices[k].inside;
    leap += std::uint64_t(s.rays()) - s.slices[k].inside;
  }
  // Slices left out whole and not yet passed (the first of them perhaps from row leap_ys_).
  for (std::size_t k = leap_next_; k < s.leaped.size(); ++k) {
    const Section::LeapedSlice& l = s.leaped[k];
    if (k == leap_next_ && leap_ys_ > s.y0) {
      for (int y = leap_ys_; y <= s.y1; ++y) {
        const RowSpan sp = geo_.row_span(l.zs, y, s.x0, s.x1);
        ert += std::uint64_t(sp.size());
        leap += std::uint64_t(width_ - sp.size());
      }
    } else {
      ert += l.inside;
      leap += std::uint64_t(s.rays()) - l.inside;
    }
  }
  leap_next_ = s.leaped.size();
  const bool more = more_slices || leap_more;
  // The cause: the depth stop rule when it ended some ray of the section (without it the
  // section would not have ended here), else early ray termination.
  const bool depth = sets_[set_].any_stopped;
  (depth ? skipped_depth : skipped_ert) += ert;
  skipped_leap += leap;
  if (more || ert > 0) ++(depth ? sections_ended_depth : sections_ended);
  f_.section_ended[static_cast<std::size_t>(s.index)] = depth ? kEndedByDepth : kEndedByTermination;
  // Its slices already in the z-slice buffer are of no use any more.
  while (!f_.zslices.empty() &&
         f_.slices[static_cast<std::size_t>(f_.zslices.front().slice)].section == s.index)
    f_.zslices.pop_front();
  AccumulatorSet& a = sets_[set_];
  a.issued_all = true;
  active_ = false;
  ++section_;
  if (a.in_flight == 0) finish(a, now_);
}

bool SampleStepper::next_sample(Cause upstream, std::size_t& ray, Cause& cause, int& budget) {
  // The common case: the next position of the current row.
  if (xs_ <= span_.last && have_slice_ && budget > 0) {
    ray = std::size_t(row_base_ + xs_);
    if (!term_[ray] && (!busy_[ray] || cfg_.faults.accumulator_read_before_write) &&
        (!depth_on_ || depth_pass(ray, budget)))
      return true;
  }
  for (;;) {
    if (end_early_) {  // the depth stop rule filled the bitmap: the section ends next cycle
      cause = Cause::Terminated;
      return false;
    }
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
      // Slices left out whole (space leaping) that come before this one.
      if (!leap_slices_before(slice_, budget)) {
        cause = Cause::Terminated;
        return false;
      }
      if (slice_ == s.slices.size()) {  // the section's every slice is done
        AccumulatorSet& a = sets_[set_];
        a.issued_all = true;
        active_ = false;
        ++section_;
        if (a.in_flight == 0) finish(a, now_);  // every sample has already retired
        continue;
      }
      // Slices of sections that ended early, finished after the end: discarded.
      while (!f_.zslices.empty() &&
             f_.slices[static_cast<std::size_t>(f_.zslices.front().slice)].section != s.index)
        f_.zslices.pop_front();
      if (f_.zslices.empty() || f_.zslices.front().ready > now_) {
        cause = upstream == Cause::Busy ? Cause::Upstream
                : slice_ == 0           ? Cause::SectionSwitch
                : upstream == Cause::Memory || upstream == Cause::SectionSwitch ? Cause::Memory
                                                                                : Cause::Upstream;
        return false;
      }
      const ZSliceReady& z = f_.zslices.front();
      const SliceRef& ref = f_.slices[static_cast<std::size_t>(z.slice)];
      if (ref.slice != static_cast<int>(slice_))
        model_error(fmt::format("z-slice half {} holds slice {} of section {}, but slice {} is due",
                                z.half, ref.slice, ref.section, slice_));
      have_slice_ = true;
      work_ = &s.slices[slice_];
      zs_ = work_->zs;
      // The word of cell (0, 0) of the slice's half, modulo 2^64 (for cell_addresses).
      zpitch_ = std::uint64_t(work_->x1 - work_->x0 + 1);
      zorigin_ = std::uint64_t(z.half) * (zbuf_.words() / 2) -
                 std::uint64_t(work_->y0) * zpitch_ - std::uint64_t(work_->x0);
      ztag_ = std::uint32_t(z.slice) + 1;
      // Cell (x, y) of the footprint (x0 <= x <= x1, y0 <= y <= y1) has word
      // half · words / 2 + (y - y0) · pitch + (x - x0), at most that of (x1, y1): when that one
      // is inside the buffer, so is every word the clean part reads (its cells lie in the
      // footprint, start_row), and read4's bounds test would pass for each of its samples.
      zinside_ = work_->y1 >= work_->y0 && work_->x1 >= work_->x0 &&
                 std::uint64_t(z.half) * (zbuf_.words() / 2) +
                         std::uint64_t(work_->y1 - work_->y0) * zpitch_ +
                         std::uint64_t(work_->x1 - work_->x0) <
                     zbuf_.words();
      ys_ = s.y0;
      start_row();
    }
    if (xs_ > span_.last) {
      if (span_index_ + 1 < spans_.n) {  // leap to the row's next inside span
        span_ = spans_.span[++span_index_];
        step_x(span_.first - xs_);
        continue;
      }
      if (row_cut_ !=
          RowCut::None) {  // a row left out or shortened: one examined position (its bitmap test)
        if (budget == 0) {
          cause = Cause::Terminated;
          return false;
        }
        --budget;
        const bool near = row_cut_ == RowCut::WholeNear;
        leave_out(cut_[0], row_base_, near);
        leave_out(cut_[1], row_base_, near);
        leap_cut_positions += cut_plane_part_;
        ++(near ? near_rows : row_cut_ == RowCut::Whole ? leap_rows : leap_trims);
        row_cut_ = RowCut::None;
      }
      if (ys_ < s.y1) {
        ++ys_;
        start_row();
        continue;
      }
      // Slice done: its z-slice half is free again (every sample has read its records).
      f_.zslices.pop_front();
      have_slice_ = false;
      ++slices_sampled;
      ++slice_;
      continue;
    }
    if (budget == 0) {
      cause = Cause::Terminated;
      return false;
    }
    ray = std::size_t(row_base_ + xs_);
    if (term_[ray]) {
      ++(sets_[set_].stopped[ray] ? skipped_depth : skipped_ert);
      bitmap.read(1);
      --budget;
      step_x(1);
      continue;
    }
    if (busy_[ray] && !cfg_.faults.accumulator_read_before_write) {
      cause = Cause::Hazard;
      return false;
    }
    if (depth_on_ && !depth_pass(ray, budget)) continue;
    return true;
  }
}

bool SampleStepper::depth_pass(std::size_t ray, int& budget) {
  const Section& s = f_.plan->sections[section_];
  const auto code = static_cast<std::uint32_t>(pipelines::depth_code(d_, host_.comp));
  const std::uint32_t b0 = reads_[0] ? stamps_->depth(set_, s, xs_, ys_, 0) : 0;
  const std::uint32_t b1 = reads_[1] ? stamps_->depth(set_, s, xs_, ys_, 1) : 0;
  const pipelines::DepthVerdict v = pipelines::depth_verdict(host_.depth, code, b0, b1);
  if (v == pipelines::DepthVerdict::Pass) return true;
  AccumulatorSet& a = sets_[set_];
  ++samples;  // a processed sample that contributes nothing
  if (a.pending[ray]) settle_live(a, ray);
  ++samples_failed_depth;
  --budget;
  if (v == pipelines::DepthVerdict::Stop) {  // the ray is done: its bit of the bitmap
    term_[ray] = true;
    a.stopped[ray] = true;
    a.any_stopped = true;
    ++rays_stopped_depth;
    bitmap.write(1);
    if (++a.bits_set == a.rays) end_early_ = true;
  }
  step_x(1);
  return false;
}

void SampleStepper::leave_out(const RowSpan& sp, std::ptrdiff_t row_base, bool near) {
  std::uint32_t* pending = sets_[set_].pending.get();
  for (int x = sp.first; x <= sp.last; ++x) ++pending[row_base + x];
  if (near) {
    std::uint32_t* failed = sets_[set_].pending_failed.get();
    for (int x = sp.first; x <= sp.last; ++x) ++failed[row_base + x];
  } else {
    leap_positions += std::uint64_t(sp.size());
  }
  leap_moved_ = true;
}

void SampleStepper::settle_live(AccumulatorSet& a, std::size_t ray) {
  samples += a.pending[ray];
  a.pending[ray] = 0;
  if (const std::uint32_t n = a.pending_failed[ray]) {
    samples_failed_depth += n;
    near_samples += n;
    a.pending_failed[ray] = 0;
  }
}

bool SampleStepper::leap_slices_before(std::size_t upto, int& budget) {
  const Section& s = f_.plan->sections[section_];
  while (leap_next_ < s.leaped.size() && std::size_t(s.leaped[leap_next_].before) <= upto) {
    const Section::LeapedSlice& l = s.leaped[leap_next_];
    for (; leap_ys_ <= s.y1; ++leap_ys_) {
      const RowSpan sp = geo_.row_span(l.zs, leap_ys_, s.x0, s.x1);
      if (!sp.empty()) {
        if (budget == 0) return false;
        --budget;
        const Section::RowKeep& k = *s.leaped_row(leap_next_, leap_ys_);
        leave_out(sp, std::ptrdiff_t(leap_ys_ - s.y0) * width_ - s.x0, k.near);
        if (k.near) {
          ++near_rows;
        } else {
          leap_cut_positions += cut_plane_positions(k, s.x0, sp);
          ++leap_rows;
        }
      }
      skipped_leap += std::uint64_t(width_ - sp.size());
    }
    ++leap_slices;
    ++leap_next_;
    leap_ys_ = s.y0;
  }
  return true;
}

void SampleStepper::cell_addresses(std::uint64_t origin, std::uint64_t pitch,
                                   const pipelines::CellWeight& cx,
                                   const pipelines::CellWeight& cy, std::uint64_t (&a)[4]) {
  const std::uint64_t row0 = origin + std::uint64_t(cy.i0) * pitch;
  const std::uint64_t row1 = origin + std::uint64_t(cy.i1) * pitch;
  a[0] = row0 + std::uint64_t(cx.i0);
  a[1] = row0 + std::uint64_t(cx.i1);
  a[2] = row1 + std::uint64_t(cx.i0);
  a[3] = row1 + std::uint64_t(cx.i1);
}

bool SampleStepper::read_cells(pipelines::CellWeight cx, pipelines::CellWeight cy,
                               const ZRecord* (&q)[4]) {
  // A cell index -1 or N is the border: the border register (border mode value) or the
  // nearest edge record (edge), selected in front of the z-slice buffer's read ports.
  const SliceWork& w = *work_;
  const int nx = host_.nx, ny = host_.ny;
  const bool border = pipelines::outside(cx, nx) || pipelines::outside(cy, ny);
  if (border && host_.border_edge) {
    pipelines::clamp_to_edge(cx, nx);
    pipelines::clamp_to_edge(cy, ny);
  }
  const bool value_border = border && !host_.border_edge;
  auto in_footprint = [&](int i, int lo, int hi, int n) {
    return (value_border && (i < 0 || i >= n)) || (i >= lo && i <= hi);
  };
  if (!in_footprint(cx.i0, w.x0, w.x1, nx) || !in_footprint(cx.i1, w.x0, w.x1, nx) ||
      !in_footprint(cy.i0, w.y0, w.y1, ny) || !in_footprint(cy.i1, w.y0, w.y1, ny)) {
    model_error(
        fmt::format("sample ({}, {}, {}) reads cells x_v {}..{}, y_v {}..{}, outside the slice's "
                    "z-interpolated footprint x_v {}..{}, y_v {}..{}",
                    xs_, ys_, zs_, cx.i0, cx.i1, cy.i0, cy.i1, w.x0, w.x1, w.y0, w.y1));
    return false;
  }
  std::uint64_t a[4];
  cell_addresses(zorigin_, zpitch_, cx, cy, a);
  // No border register: the four reads at once (one bounds and tag test); anything amiss,
  // or a border read, and they are made one by one.
  if (value_border || !zbuf_.read4(a, ztag_, q)) {
    auto rec = [&](std::uint64_t addr, int i, int j) -> const ZRecord* {
      if (value_border && (i < 0 || i >= nx || j < 0 || j >= ny)) return &border_;
      return &zbuf_.read(addr, ztag_);
    };
    q[0] = rec(a[0], cx.i0, cy.i0);
    q[1] = rec(a[1], cx.i1, cy.i0);
    q[2] = rec(a[2], cx.i0, cy.i1);
    q[3] = rec(a[3], cx.i1, cy.i1);
  }
  return true;
}

[[gnu::always_inline]] inline void SampleStepper::clear_regs(SampleRegs& r, std::int64_t depth) {
  r.drop = false;
  r.terminated = false;
  r.nonzero = false;
  r.classified = false;
  r.inert = false;
  r.u = 0;
  r.depth = depth;
}

[[gnu::always_inline]] inline void SampleStepper::interpolate(SampleRegs& r,
                                                              const ZRecord* const (&q)[4],
                                                              std::int32_t wx, std::int32_t wy) {
  if (dp_.early_classify()) {
    dp_.interpolate_early(r, *q[0], *q[1], *q[2], *q[3], wx, wy);
    if (r.inert) dp_.count_inert();
  } else {
    dp_.interpolate(r, *q[0], *q[1], *q[2], *q[3], wx, wy);
  }
}

void SampleStepper::issue(int p, std::size_t ray) {
  const std::uint32_t slot = free_[--free_top_];
  SampleRegs& r = regs_[slot];
  clear_regs(r, d_);
  // The cut planes' weight of the DDA position (the sampleStepper's plane-distance unit).
  if (host_.cut_planes > 0) r.cut = host_.cut_weight(xv_, yv_, geo_.zv(zs_));
  // Interpolation: the cell weights of the DDA position and the four records around it.
  const pipelines::CellWeight cx = pipelines::cell_weight(xv_, host_.pf, host_.wb, host_.nx);
  const pipelines::CellWeight cy = pipelines::cell_weight(yv_, host_.pf, host_.wb, host_.ny);
  // In the row's clean part (start_row) no cell is a border cell and every one lies in the
  // footprint, so read_cells' border and footprint tests pass and it makes read4's four
  // reads: read4 is made at once. When read4 finds anything amiss (an address beyond the
  // SRAM, a word without the slice's tag, as when a faulty z-interpolator overwrote the
  // half) it does nothing and read_cells makes the reads one by one, which report it as
  // they always do: same message, same cycle, same counts.
  const ZRecord* q[4];
  std::uint64_t addr[4];
  const bool clean = xs_ >= clean_.first && xs_ <= clean_.last;
  if (clean) cell_addresses(zorigin_, zpitch_, cx, cy, addr);
  bool read = true;
  if (!clean || !zbuf_.read4(addr, ztag_, q)) [[unlikely]]
    read = read_cells(cx, cy, q);
  if (read) interpolate(r, q, cx.w, cy.w);
  pipelines::Token t;
  t.seq = seq_++;
  t.ray = static_cast<std::uint32_t>(ray);
  t.bank = static_cast<std::uint32_t>(std::size_t(bank_base_) + bank_of(ray));
  t.set = static_cast<std::uint32_t>(set_);
  t.data = slot;
  t.flags = r.inert ? kInert : 0;
  pipes.issue(p, t);
  busy_[ray] = true;
  AccumulatorSet& a = *set_state_;
  ++a.in_flight;
  // Positions left out since the ray's last sample: it had not terminated (else this position
  // would be skipped), and that sample has retired (the interlock).
  ++samples;
  if (a.pending[ray]) settle_live(a, ray);
  step_x(1);
}

int SampleStepper::issue_run(int n) {
  return pipelines::at_widths<pipelines::kDefaultWidths.position_frac,
                              pipelines::kDefaultWidths.weight_bits>(
      [&](auto pf, auto wb) { return issue_run_at(n, pf, wb); }, host_.pf, host_.wb);
}

// issue() for the n positions in turn, the same steps in the same order on the same state,
// with what does not change during the run held in locals (the stores into the register
// file and the counters would otherwise make the compiler load it again for every sample):
// the slice's addressing and tag, the DDA increments, the set's arrays, the free list; the
// DDA registers step by adds as step_x's do. Ray first + p is in bank (bank of first + p)
// mod banks, stepped with a wrap. The counters issue() adds to one by one (samples, the
// set's in flight, seq_, the registers' entries) are added once for the k samples issued:
// nothing reads them in between. The cut-plane weight is not set (no cut planes), and the
// clean part's reads are read4's (see issue()), without its bounds test, which they pass
// (zinside_): when a tag is not the slice's, the run stops before that sample, with every
// register as issue() leaves it after the samples before, and issue() makes it, reporting
// what is wrong as it always does.
template <class Pf, class Wb>
int SampleStepper::issue_run_at(int n, Pf pf, Wb wb) {
  const std::int64_t dxx = host_.dxx, dyx = host_.dyx, dDx = host_.dDx;
  std::int64_t xv = xv_, yv = yv_, d = d_;
  const std::uint64_t zorigin = zorigin_, zpitch = zpitch_;
  const std::uint32_t ztag = ztag_;
  const std::size_t first = std::size_t(row_base_ + xs_);
  const std::size_t banks = std::size_t(banks_);
  std::size_t bank = bank_of(first);
  const auto bank_base = std::uint32_t(bank_base_), set = std::uint32_t(set_);
  const std::uint32_t* free = free_.data();
  std::size_t top = free_top_;
  SampleRegs* regs = regs_.data();
  bool* busy = busy_;
  AccumulatorSet& a = *set_state_;
  const std::uint32_t* pending = a.pending.get();
  pipelines::Token* in = pipes.inputs(n);
  const std::uint64_t seq = seq_;
  int k = 0;
  for (; k < n; ++k) {
    const std::size_t ray = first + std::size_t(k);
    const pipelines::CellWeight cx = pipelines::cell_weight_at(xv, pf, wb);
    const pipelines::CellWeight cy = pipelines::cell_weight_at(yv, pf, wb);
    std::uint64_t addr[4];
    cell_addresses(zorigin, zpitch, cx, cy, addr);
    const ZRecord* q[4];
    if (!zbuf_.read4_inside(addr, ztag, q)) [[unlikely]]
      break;
    const std::uint32_t slot = free[--top];
    SampleRegs& r = regs[slot];
    clear_regs(r, d);
    interpolate(r, q, cx.w, cy.w);
    pipelines::Token& t = in[k];
    t.seq = seq + std::uint64_t(k);
    t.ray = static_cast<std::uint32_t>(ray);
    t.bank = bank_base + static_cast<std::uint32_t>(bank);
    t.set = set;
    t.data = slot;
    t.flags = r.inert ? kInert : 0;
    busy[ray] = true;
    if (pending[ray]) settle_live(a, ray);
    if (++bank == banks) bank = 0;
    xv += dxx;
    yv += dyx;
    d += dDx;
  }
  pipes.entered(k);
  free_top_ = top;
  seq_ = seq + std::uint64_t(k);
  a.in_flight += std::uint64_t(k);
  samples += std::uint64_t(k);
  xs_ += k;
  xv_ = xv;
  yv_ = yv;
  d_ = d;
  return k;
}

bool SampleStepper::tick(Cycle c, Cause upstream, std::vector<SectionDone>& out) {
  now_ = c;
  bool moved = false;
  leap_moved_ = false;
  // With the interlock a ray has one sample in flight, so the cycle's retiring and granted
  // tokens are of different rays: different accumulator and depth record words, register
  // file entries, busy and termination bits. A grant reads none of what a retirement
  // changes (the free list, the set's count and finish, the bitmap) and a retirement nothing
  // a grant changes (the datapath's counters, the words' pending bits), so the rows'
  // calls, every retirement first, do what advance()'s do. (A retirement reports nothing but
  // a word beyond the SRAM, which a ray's word base + ray never is, so no report changes
  // order either.) Without the interlock (the read-before-write fault) a ray's next sample
  // may be granted in the cycle its previous one retires, and the order decides whether the
  // read finds the word still pending: pipeline by pipeline, as always.
  if (!cfg_.faults.accumulator_read_before_write) [[likely]] {
    pipes.advance_rows([&](const pipelines::Token* row, std::uint64_t m) { grant_row(row, m); },
                       [&](const pipelines::Token* row, std::uint64_t m) {
                         retire_row(row, m, c);
                         moved = true;
                       });
  } else {
    moved = advance_in_order(c);
  }
  if (end_early_) {
    end_early_ = false;
    if (active_) {
      end_section_early();
      moved = true;
    }
  }
  const int n = cfg_.pipelines;
  int issued = 0, held = 0;
  int budget = cfg_.positions_per_cycle();
  Cause cause = Cause::Idle;
  bool starved = false;
  // The steady state: every input register is free and the row's next n positions are of
  // live rays whose previous samples have retired. The loop below would then take its
  // common case for each pipeline in turn, with the same tests on the same state: an issue
  // moves x_s on by one and marks only its own ray busy, so position p of the run is the one
  // pipeline p would find; the tests are made once for the n of them. The issues are the
  // loop's, in its order, so a fault they report (a tag, the footprint) is reported as before.
  int p = 0;
  if (pipes.all_accept() && have_slice_ && !depth_on_ && budget >= n && xs_ + n - 1 <= span_.last) {
    const std::size_t first = std::size_t(row_base_ + xs_);
    const bool interlock = !cfg_.faults.accumulator_read_before_write;
    bool blocked = false;
    for (std::size_t r = first; r < first + std::size_t(n); ++r)
      blocked |= term_[r] | (interlock & busy_[r]);
    if (!blocked) {
      if (zinside_ && host_.cut_planes == 0 && xs_ >= clean_.first && xs_ + n - 1 <= clean_.last)
        p = issue_run(n);
      for (; p < n; ++p) issue(p, first + std::size_t(p));
      for (p = 0; p < n; ++p) pipeline[static_cast<std::size_t>(p)].add(Cause::Busy);
      budget -= n;
      issued = n;
    }
  }
  for (; p < n; ++p) {
    UnitCycles& pc = pipeline[static_cast<std::size_t>(p)];
    if (!pipes.can_accept(p)) {
      pc.add(Cause::Downstream);
      ++held;
      continue;
    }
    // The common case first (next_sample's own first test, without its call): the next
    // position of the current row, of a live ray whose previous sample has retired.
    std::size_t ray = std::size_t(row_base_ + xs_);
    if (!starved && xs_ <= span_.last && have_slice_ && budget > 0 && !depth_on_ && !term_[ray] &&
        (!busy_[ray] || cfg_.faults.accumulator_read_before_write)) {
      issue(p, ray);
      --budget;
      ++issued;
      pc.add(Cause::Busy);
      continue;
    }
    while (!starved && !next_sample(upstream, ray, cause, budget)) {
      if (cause == Cause::SectionSwitch && !active_ && section_ < f_.plan->sections.size() &&
          start_section(c))
        continue;
      starved = true;
    }
    if (starved) {
      pc.add(cause);
      continue;
    }
    issue(p, ray);
    --budget;
    ++issued;
    pc.add(Cause::Busy);
  }
  // Hand finished sections to the pixel writer in section order (none when no set is
  // finished: the walk is skipped).
  for (bool more = sets_[0].finished || sets_[1].finished; more;) {
    more = false;
    for (int i = 0; i < 2; ++i) {
      AccumulatorSet& a = sets_[i];
      if (a.finished && a.section == hand_over_) {
        out.push_back({a.section, i, a.ready});
        a.finished = false;
        ++hand_over_;
        ++sections_done;
        more = true;
      }
    }
  }
  if (issued > 0)
    cause = Cause::Busy;
  else if (held == n)
    cause = Cause::Downstream;
  cycles.add(cause);
  last_ = cause;
  return issued > 0 || moved || leap_moved_;
}

void SampleStepper::describe(std::ostream& os) const {
  os << "    sample stepper: section " << section_ << "/" << f_.plan->sections.size()
     << (active_ ? ", active" : "") << ", slice " << slice_ << (have_slice_ ? " (held)" : "")
     << ", row " << ys_ << ", accumulator sets busy " << f_.accumulator_sets_busy << "/2, last "
     << cause_name(last_) << "\n";
  pipes.describe(os);
}

}  // namespace vpsim::sequencer
