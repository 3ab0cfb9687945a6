#include "sequencer/sample_datapath.h"

#include "pipelines/combiner.h"
#include "pipelines/gradient_correction.h"
#include "sim/error.h"

namespace vpsim::sequencer {

using namespace pipelines;

StageKind stage_kind(const std::string& name) {
  static const std::pair<const char*, StageKind> kinds[] = {
      {"interpolation", StageKind::Interpolation},
      {"gradient", StageKind::Gradient},
      {"classification", StageKind::Classification},
      {"opacity_correction", StageKind::OpacityCorrection},
      {"filters", StageKind::Filters},
      {"shading", StageKind::Shading},
      {"compositing", StageKind::Compositing}};
  for (const auto& [n, k] : kinds)
    if (name == n) return k;
  fail("BadParam", "no pipeline stage is called '{}'", name);
}

SampleDatapath::SampleDatapath(DatapathSetup& host, TableMemories& tables,
                               const RecordLayout& layout, bool skip_inert)
    : host_(host), tables_(tables), nc_(layout.channels()), ncol_(layout.ncol), grad_(layout.grad) {
  const CompositorConfig& k = host.comp;
  const bool inert_mode = k.weighted && k.depth_mode == DepthOutput::FirstNonZero &&
                          (k.mode == BlendMode::FrontToBack || k.mode == BlendMode::BackToFront) &&
                          !(k.ert && k.ert_code == 0) &&
                          // A termination write filter can record a sample of alpha 0 (a ray
                          // that starts at or above the threshold): every sample is computed.
                          host.depth.write[0] != DepthWrite::Termination &&
                          host.depth.write[1] != DepthWrite::Termination;
  // Alpha is known at issue unless opacity modulation needs the gradient first.
  early_ = skip_inert && inert_mode && !(host.need_magnitude && host.gm.opacity);
  if (host.classify_first) {
    key_first_ = 3, key_count_ = 1;  // the interpolated alpha
  } else {
    key_first_ = 0, key_count_ = host.multi ? 4 : 1;
  }
  texels_ = host.cfg.rmap_bilinear ? 4 : 1;
  // An inert sample has had only its key channels interpolated; the hardware's interpolation
  // channels make the others' lerps too.
  inert_lerps_ = std::uint64_t(kBilinearLerps * (nc_ - key_count_));
  if (host.need_magnitude)
    stages_ = host.shade ? &stages_as<true, true> : &stages_as<true, false>;
  else
    stages_ = host.shade ? &stages_as<false, true> : &stages_as<false, false>;
}

void SampleDatapath::interpolate_wide(SampleRegs& r, const ZRecord& r00, const ZRecord& r01,
                                      const ZRecord& r10, const ZRecord& r11, std::int32_t wx,
                                      std::int32_t wy) {
  if (nc_ == 4)
    bilinear_range<0, 4>(r, r00, r01, r10, r11, wx, wy);
  else
    bilinear_range<0, 7>(r, r00, r01, r10, r11, wx, wy);
}

void SampleDatapath::interpolate_cell(SampleRegs& r, const ZRecord& r00, const ZRecord& r01,
                                      const ZRecord& r10, const ZRecord& r11, std::int32_t wx,
                                      std::int32_t wy) {
  if (!zero_alpha_.empty()) {
    // One field (nc_ 1, or 4 with the gradient): every channel (the value and the gradient in
    // one bilinear4; an inert sample's gradient is not read), then the value's alpha by the
    // cache.
    if (grad_)
      bilinear_range<0, 4>(r, r00, r01, r10, r11, wx, wy);
    else
      bilinear_range<0, 1>(r, r00, r01, r10, r11, wx, wy);
    const auto v = static_cast<std::uint32_t>(r.s[0]);
    if ((zero_alpha_[v >> 6] >> (v & 63)) & 1) {
      inert_by_table(r);
      return;
    }
    classify_one(r);
    r.classified = true;
    return;
  }
  // The key channels first (value; interpolated alpha; the field values), then the rest.
  if (host_.classify_first)
    bilinear_range<3, 4>(r, r00, r01, r10, r11, wx, wy);
  else if (host_.multi)
    bilinear_range<0, 4>(r, r00, r01, r10, r11, wx, wy);
  else
    bilinear_range<0, 1>(r, r00, r01, r10, r11, wx, wy);
  classify_colour(r);
  r.classified = true;
  r.inert = r.c[3] == 0;
  if (r.inert) {
    xy_lerps += inert_lerps_;
    return;
  }
  if (host_.classify_first) {
    bilinear_range<0, 3>(r, r00, r01, r10, r11, wx, wy);
    classify_colour(r);  // the colour divider needs R, G, B
  }
  if (grad_) {
    if (ncol_ == 1)
      bilinear_range<1, 4>(r, r00, r01, r10, r11, wx, wy);
    else
      bilinear_range<4, 7>(r, r00, r01, r10, r11, wx, wy);
  }
}

void SampleDatapath::tables_loaded() {
  zero_alpha_.clear();
  zero_below_ = 0;
  if (!early_ || host_.classify_first || host_.multi || host_.up > 8) return;
  const std::vector<Rgba>& lut = tables_.lut_words(0);
  const std::size_t values = std::size_t{1} << (16 + host_.up);
  zero_alpha_.assign(values / 64, 0);
  for (std::size_t v = 0; v < values; ++v)
    if (lut[std::size_t(host_.classifier.index(std::int64_t(v)))][3] == 0)
      zero_alpha_[v >> 6] |= std::uint64_t{1} << (v & 63);
  while (zero_below_ < values && ((zero_alpha_[zero_below_ >> 6] >> (zero_below_ & 63)) & 1))
    ++zero_below_;
}

template <bool Magnitude, bool Shade>
void SampleDatapath::stages_as(SampleDatapath& d, std::uint32_t stages, SampleRegs& r) {
  // No stage changes an inert sample (its table reads are counted at issue: count_inert).
  if (r.inert) return;
  if (stages & stage_bit(StageKind::Gradient)) d.gradient<Magnitude>(r);
  if (stages & stage_bit(StageKind::Classification)) d.classify<Magnitude>(r);
  if (stages & stage_bit(StageKind::OpacityCorrection)) d.correct_opacity(r);
  if (stages & stage_bit(StageKind::Filters)) d.filter(r);
  if (Shade && (stages & stage_bit(StageKind::Shading))) d.shade<Magnitude>(r);
}

template <bool Magnitude>
void SampleDatapath::gradient(SampleRegs& r) {
  if (!grad_) return;
  const std::int32_t* d = r.s + ncol_;
  r.nonzero = block_normalise(host_.gcorr.apply(d), r.n, &r.shift);
  r.u = Magnitude && r.nonzero ? host_.gmu.relative_magnitude(r.n, r.shift) : 0;
}

template <bool Magnitude>
void SampleDatapath::classify(SampleRegs& r) {
  if (!r.classified) classify_colour(r);
  modulate<Magnitude>(r);
}

void SampleDatapath::classify_fields(SampleRegs& r) {
  const int cf = host_.cf;
  if (host_.classify_first) {
    for (int k = 0; k < 4; ++k) r.c[k] = r.s[k];
    if (host_.cf_weighted)
      for (int k = 0; k < 3; ++k) r.c[k] = unweight_color(r.s[k], r.s[3], cf);
  } else {
    Rgba leaf[4];
    for (int l = 0; l < host_.leaves; ++l) {
      const Classifier& cl = l == 0 ? host_.classifier : host_.leaf_classifier[std::size_t(l - 1)];
      leaf[l] = tables_.lut(l, std::size_t(cl.index(r.s[l])));
    }
    r.c = combine_tree(host_.cls, leaf, host_.leaves, cf);
  }
}

// Gradient-magnitude modulation of the opacity and of the shading terms.
template <bool Magnitude>
void SampleDatapath::modulate(SampleRegs& r) {
  constexpr int kF = GradientMagnitudeUnit::kFactorFrac;
  constexpr std::int64_t kOne = std::int64_t{1} << kF;
  r.fe = r.fd = r.fs = kOne;
  if constexpr (Magnitude) {
    const GradientModulation& gm = host_.gm;
    const std::int64_t f = gm.any() ? tables_.gm(host_.gmu.index(r.u)) : kOne;
    if (gm.opacity) r.c[3] = round_shift_half_even(r.c[3] * f, kF);
    if (gm.emissive) r.fe = f;
    if (gm.diffuse) r.fd = f;
    if (gm.specular) r.fs = f;
  }
}

void SampleDatapath::correct_opacity(SampleRegs& r) {
  if (!host_.correct) return;
  r.c[3] = tables_.opacity(host_.opacity.index(r.c[3]));
}

void SampleDatapath::filter(SampleRegs& r) const {
  const FilterRegisters& f = host_.filters;
  // The accumulated-alpha range needs the ray accumulator: the compositor tests it.
  if ((f.gm && (r.u < f.gm_lo || r.u > f.gm_hi)) ||
      (f.alpha && (r.c[3] < f.alpha_lo || r.c[3] > f.alpha_hi)) ||
      !host_.face_passes(r.s + ncol_))
    r.drop = true;
}

template <bool Magnitude>
void SampleDatapath::shade(SampleRegs& r) {
  // The default widths as constants.
  at_widths<kDefaultWidths.rmap_frac, kDefaultWidths.color_frac>(
      [&](auto rf, auto cf) { shade_at<Magnitude>(r, rf, cf); }, host_.cfg.rmap_frac, host_.cf);
}

template <bool Magnitude, class Rf, class Cf>
void SampleDatapath::shade_at(SampleRegs& r, Rf rf, Cf cf) {
  // Every sample reads its texels of both maps (a zero gradient reads and discards them).
  tables_.count_texels(std::uint64_t(texels_));
  const Reflectance sums =
      r.nonzero ? host_.rmap.lookup(r.n, [this](std::size_t i) { return tables_.texel(i); })
                : Reflectance{};
  // Without modulation the factors are 1.0 (modulate; classification precedes shading in
  // every pipeline, ChipConfig::stages), which apply_material_unmodulated folds exactly.
  const Reflectance k = Magnitude ? apply_material(sums, host_.material, r.fe, r.fd, r.fs, rf,
                                                   GradientMagnitudeUnit::kFactorFrac)
                                  : apply_material_unmodulated(sums, host_.material, rf);
  for (int c = 0; c < 3; ++c) r.c[c] = shade_channel(r.c[c], host_.spec_color[c], k, cf, rf);
}

void SampleDatapath::composite(SampleRegs& r, const RayAccumulator& acc) {
  r.acc = acc;
  r.terminated = false;
  if (r.drop || r.inert) return;
  const FilterRegisters& f = host_.filters;
  if (f.acc && !(acc.c[3] >= f.acc_lo && acc.c[3] <= f.acc_hi)) {
    r.drop = true;
    return;
  }
  // A sample of cut-plane weight 0 is dropped before it is counted (the Sequencer leaves such
  // samples out: docs/cycle-model.md, "Cut-plane leaping").
  if (host_.cut_planes > 0 && r.cut == 0) {
    r.drop = true;
    return;
  }
  if (host_.shade && host_.comp.mode != BlendMode::SumAndCount &&
      host_.comp.mode != BlendMode::None && !r.nonzero && r.c[3] > 0 &&
      pipelines::lit_by_direction(host_.material, r.fd, r.fs))
    ++shaded_zero_gradient;
  // The cut planes' weight (pipelines/cut_plane.h).
  if (host_.cut_planes > 0) pipelines::apply_cut(r.c, r.cut, host_.comp.weighted, host_.cf);
  r.terminated = pipelines::composite(r.acc, r.c, r.depth, host_.comp);
}

}  // namespace vpsim::sequencer
