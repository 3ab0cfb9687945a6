// Depth unit — the per-sample tests against the two depth buffers D0, D1, their combine, the
// rule that ends a ray whose later samples all fail, and the depth-buffer write filters
// (paper §4, VLI SetDepthTest / SetDepthCombineFunction / SetDepthUpdateFilter;
// docs/datapath.md rows 28–28c, docs/scene.md "Depth buffers").
//
// Widths: the sample's depth is the depth DDA value (row 7, depth_frac bits) rounded half up
// to a 24-bit code of the viewport range [0, 1] and saturated (row 28, pipelines::depth_code);
// a buffer entry is a 24-bit code (0 .. kMaxDepthCode). The test compares the two codes
// exactly as unsigned integers: `sample TEST buffer` (VLI: "sample depth less than depth
// buffer value"). The combine is pure logic. Nothing here rounds or saturates.
#pragma once

#include <cmath>
#include <cstdint>

#include "pipelines/datapath.h"
#include "sim/scene.h"

namespace vpsim::pipelines {

// The depth unit's registers (DatapathSetup::depth).
struct DepthTestConfig {
  DepthTest test[2] = {DepthTest::Always, DepthTest::Always};
  DepthCombine combine = DepthCombine::And;
  DepthWrite write[2] = {DepthWrite::None, DepthWrite::None};
  // Whether the sampleStepper's depth grows along the traversal order (the stop rule below
  // holds only then; set by the host from the sign of the depth DDA's slice increment).
  bool depth_grows = true;

  // Whether some sample can fail the combined test (false: the unit passes every sample).
  bool testing() const {
    if (combine == DepthCombine::All) return false;
    const bool a0 = test[0] == DepthTest::Always, a1 = test[1] == DepthTest::Always;
    if (combine == DepthCombine::And) return !(a0 && a1);
    if (combine == DepthCombine::Or) return !(a0 || a1);
    return true;  // Xor: always-always fails every sample
  }
  // Whether buffer k's entries decide anything (a test that is neither always nor never, with
  // testing on): the buffers the chip reads from board memory.
  bool reads(int k) const {
    return testing() && test[k] != DepthTest::Always && test[k] != DepthTest::Never;
  }
  bool writing() const { return write[0] != DepthWrite::None || write[1] != DepthWrite::None; }
  bool writes(int k) const { return write[k] != DepthWrite::None; }
  // Whether buffer k's entries must be at hand: read by the tests, or written (a pixel whose
  // filter records nothing keeps its entry).
  bool holds(int k) const { return reads(k) || writes(k); }
};

// One buffer's test: `sample TEST buffer` on 24-bit codes.
inline bool depth_test(DepthTest t, uint32_t sample, uint32_t buffer) {
  switch (t) {
    case DepthTest::Never:
      return false;
    case DepthTest::Less:
      return sample < buffer;
    case DepthTest::LessEqual:
      return sample <= buffer;
    case DepthTest::Equal:
      return sample == buffer;
    case DepthTest::GreaterEqual:
      return sample >= buffer;
    case DepthTest::Greater:
      return sample > buffer;
    case DepthTest::NotEqual:
      return sample != buffer;
    case DepthTest::Always:
      return true;
  }
  return false;
}

// The two results combined (VLI DepthCombineFunction): All accepts every sample (the tests
// are ignored), And both, Or either, Xor exactly one.
inline bool depth_combine(DepthCombine c, bool t0, bool t1) {
  switch (c) {
    case DepthCombine::All:
      return true;
    case DepthCombine::And:
      return t0 && t1;
    case DepthCombine::Or:
      return t0 || t1;
    case DepthCombine::Xor:
      return t0 != t1;
  }
  return false;
}

enum class DepthVerdict : uint8_t {
  Pass,  // the sample goes on through the pipeline
  Fail,  // the sample contributes nothing (no blend, no depth write)
  Stop,  // it fails, and so does every later sample of the ray: the ray is done
};

// The verdict on a sample of code `sample` against buffer codes b0, b1. Stop: with And, a
// buffer whose test no later sample can pass either — along growing depth (the codes of a
// ray's later samples are ≥ this one's, the DDA adding a positive increment and the code
// rounding monotonically) a failed Less, LessEqual or Equal with sample ≥ b (Less) / > b; along
// shrinking depth the mirror (Greater, GreaterEqual, Equal); Never at once.
inline DepthVerdict depth_verdict(const DepthTestConfig& k, uint32_t sample, uint32_t b0,
                                  uint32_t b1) {
  const bool t0 = depth_test(k.test[0], sample, b0), t1 = depth_test(k.test[1], sample, b1);
  if (depth_combine(k.combine, t0, t1)) return DepthVerdict::Pass;
  if (k.combine == DepthCombine::And) {
    const uint32_t b[2] = {b0, b1};
    const bool t[2] = {t0, t1};
    for (int i = 0; i < 2; ++i) {
      if (t[i]) continue;
      const DepthTest d = k.test[i];
      if (d == DepthTest::Never) return DepthVerdict::Stop;
      const bool beyond = k.depth_grows ? sample >= b[i] : sample <= b[i];
      if (!beyond) continue;
      if (k.depth_grows &&
          (d == DepthTest::Less || d == DepthTest::LessEqual || d == DepthTest::Equal))
        return DepthVerdict::Stop;
      if (!k.depth_grows &&
          (d == DepthTest::Greater || d == DepthTest::GreaterEqual || d == DepthTest::Equal))
        return DepthVerdict::Stop;
    }
  }
  return DepthVerdict::Fail;
}

// Whether every sample whose code lies in [lo, hi] fails the combined test, with verdict Fail
// and never Stop, against every entry pair b0 in [b_lo[0], b_hi[0]], b1 in [b_lo[1], b_hi[1]]
// (docs/cycle-model.md "Near-bound skipping"). Sufficient, not necessary: the sample codes and
// the entries are taken to vary independently over their ranges, so a true result holds for
// every real (sample, entry) pair inside them. Per buffer the outcomes its test can give over
// the ranges (pass, fail) are found exactly from the range ends; the combine then fails for
// every possible pair of outcomes. The stop rule (And only) must not apply to any of those
// samples: a skipped sample that the chip would have stopped its ray at would change the
// counters (rays_stopped, samples_skipped), so such ranges are not skipped.
inline bool depth_range_fails(const DepthTestConfig& k, uint32_t lo, uint32_t hi,
                              const uint32_t b_lo[2], const uint32_t b_hi[2]) {
  if (!k.testing() || lo > hi) return false;
  bool can_pass[2], can_fail[2];
  for (int i = 0; i < 2; ++i) {
    const uint32_t bl = b_lo[i], bh = b_hi[i];
    const bool meet = lo <= bh && bl <= hi;                // some s == b possible
    const bool single = lo == hi && bl == bh && lo == bl;  // s == b for every pair
    bool p = false, f = false;
    switch (k.test[i]) {
      case DepthTest::Never:
        f = true;
        break;
      case DepthTest::Always:
        p = true;
        break;
      case DepthTest::Less:  // pass s < b
        p = lo < bh;
        f = hi >= bl;
        break;
      case DepthTest::LessEqual:
        p = lo <= bh;
        f = hi > bl;
        break;
      case DepthTest::Greater:
        p = hi > bl;
        f = lo <= bh;
        break;
      case DepthTest::GreaterEqual:
        p = hi >= bl;
        f = lo < bh;
        break;
      case DepthTest::Equal:
        p = meet;
        f = !single;
        break;
      case DepthTest::NotEqual:
        p = !single;
        f = meet;
        break;
    }
    can_pass[i] = p;
    can_fail[i] = f;
  }
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const bool t0 = a == 1, t1 = b == 1;
      if ((t0 ? can_pass[0] : can_fail[0]) && (t1 ? can_pass[1] : can_fail[1]) &&
          depth_combine(k.combine, t0, t1))
        return false;
    }
  if (k.combine != DepthCombine::And) return true;  // the stop rule is And's only
  // depth_verdict's Stop: a failed test i beyond its entry (Never at once).
  for (int i = 0; i < 2; ++i) {
    const uint32_t bl = b_lo[i], bh = b_hi[i];
    switch (k.test[i]) {
      case DepthTest::Never:
        return false;
      case DepthTest::Less:  // fails and beyond: s >= b (growing)
        if (k.depth_grows && hi >= bl) return false;
        break;
      case DepthTest::LessEqual:  // s > b (growing)
        if (k.depth_grows && hi > bl) return false;
        break;
      case DepthTest::Greater:  // s <= b (shrinking)
        if (!k.depth_grows && lo <= bh) return false;
        break;
      case DepthTest::GreaterEqual:  // s < b (shrinking)
        if (!k.depth_grows && lo < bh) return false;
        break;
      case DepthTest::Equal:  // s > b growing, s < b shrinking
        if (k.depth_grows ? hi > bl : lo < bh) return false;
        break;
      default:
        break;
    }
  }
  return true;
}

// Per ray, what the write filters record (codes; -1 = nothing recorded: the written buffer
// keeps its input entry).
struct DepthRecord {
  int32_t hit = -1;   // DepthWrite::FirstHit: the first composited sample with alpha > 0
  int32_t pick = -1;  // DepthWrite::Termination: the first sample after which A ≥ θ
};

// After a sample of code `code` has been composited with alpha `a` (U1.F, after every
// filter and the cut weight), leaving the ray's accumulated alpha `acc`: FirstHit records the
// first sample with a > 0 (back-to-front: the last one seen, the front-most); Termination
// records the first sample after which acc·(2^b − 1) ≥ θ_code·2^F (the early-ray-termination
// compare, whether or not termination is enabled; front-to-back only).
inline void depth_record(DepthRecord& r, uint32_t code, int64_t a, int64_t acc, bool btf,
                         int64_t theta_code, int theta_bits, int f) {
  if (a > 0 && (btf || r.hit < 0)) r.hit = static_cast<int32_t>(code);
  if (r.pick < 0 && !btf &&
      static_cast<__int128>(acc) * ((int64_t{1} << theta_bits) - 1) >=
          static_cast<__int128>(theta_code) << f)
    r.pick = static_cast<int32_t>(code);
}

// The code buffer k holds after the frame: what its filter recorded, else its input.
inline uint32_t depth_written(DepthWrite w, const DepthRecord& r, uint32_t input) {
  const int32_t v = w == DepthWrite::FirstHit ? r.hit : w == DepthWrite::Termination ? r.pick : -1;
  return v < 0 ? input : static_cast<uint32_t>(v);
}

// Colour layers (front layer colour_in, back layer colour_back): a premultiplied channel in
// [0, 1] as a U1.F accumulator code, round half even, in [0, 2^F].
inline int64_t layer_code(double v, int f) {
  const double x = std::nearbyint(std::ldexp(v, f));
  const double one = std::ldexp(1.0, f);
  return static_cast<int64_t>(x < 0.0 ? 0.0 : x > one ? one : x);
}

}  // namespace vpsim::pipelines
