// CombiningUnit — the classifier tree's three combining units (VLI opcode set, sim/scene.h
// CombineOp), one opcode per channel.
//
// Ports: in A, B = two RGBA results (U1.F each, F = color_frac); out = U1.F, clamped to
// [0, 1]. Arithmetic forms are exact in U1.F before the clamp; multiplies round the product
// half even to F bits, then scale by k = 1, 2, 4, 8 (a shift) and clamp; logic forms work on
// the channel codes of the table format (8-bit R, G, B, 12-bit A: code = round(v·(2^n - 1)),
// half up), and the resulting code is expanded back like a table entry (round(code·2^F /
// (2^n - 1))). Tree: 2 leaves final(L0, L1); 3 final(unit0(L0, L1), L2); 4 final(unit0(L0,
// L1), unit1(L2, L3)). Combinational; one result per sample (interpolate-first) or per
// voxel word (classify-first).
#pragma once

#include <array>
#include <cstdint>

#include "pipelines/classifier.h"
#include "pipelines/datapath.h"
#include "sim/scene.h"

namespace vpsim::pipelines {

inline int64_t combine_channel(CombineOp op, int64_t a, int64_t b, int bits, int f) {
  const int64_t one = int64_t{1} << f;
  const int o = static_cast<int>(op);
  auto clamp1 = [one](int64_t v) { return v < 0 ? 0 : (v > one ? one : v); };
  if (o < 16) {
    if (op == CombineOp::Zero) return 0;
    if (op == CombineOp::One) return one;
    if (op == CombineOp::A) return a;
    if (op == CombineOp::B) return b;
    const int64_t full = (int64_t{1} << bits) - 1;
    const int64_t ca = (a * full + (one >> 1)) >> f, cb = (b * full + (one >> 1)) >> f;
    int64_t r = 0;
    if (o & 1) r |= ca & cb;
    if (o & 2) r |= ca & ~cb;
    if (o & 4) r |= ~ca & cb;
    if (o & 8) r |= ~ca & ~cb;
    r &= full;
    return (2 * r * one + full) / (2 * full);
  }
  if (o < 24) {
    switch (op) {
      case CombineOp::APlusB:
        return clamp1(a + b);
      case CombineOp::APlus1MinusB:
        return clamp1(a + one - b);
      case CombineOp::OneMinusAPlusB:
        return clamp1(one - a + b);
      case CombineOp::TwoMinusAMinusB:
        return clamp1(2 * one - a - b);
      case CombineOp::OneMinusAMinusB:
        return clamp1(one - a - b);
      case CombineOp::BMinusA:
        return clamp1(b - a);
      case CombineOp::AMinusB:
        return clamp1(a - b);
      default:
        return clamp1(a + b - one);  // APlusBMinus1
    }
  }
  if (o < 32) {
    const int i = o - 24;
    const int64_t x = (i & 1) ? one - a : a, y = (i & 2) ? one - b : b;
    return (i & 4) ? (x > y ? x : y) : (x < y ? x : y);
  }
  const int i = o - 32;
  const int64_t x = (i & 2) ? one - a : a, y = (i & 1) ? one - b : b;
  const int64_t v = clamp1(round_shift_half_even(x * y, f) << (i >> 3));
  return (i & 4) ? one - v : v;
}

inline Rgba combine_unit(const std::array<CombineOp, 4>& ops, const Rgba& a, const Rgba& b, int f) {
  Rgba r;
  for (int c = 0; c < 4; ++c) r[c] = combine_channel(ops[c], a[c], b[c], c < 3 ? 8 : 12, f);
  return r;
}

// The tree over n leaves (1..4).
inline Rgba combine_tree(const Classification& cl, const Rgba* leaf, int n, int f) {
  if (n == 1) return leaf[0];
  if (n == 2) return combine_unit(cl.ops[2], leaf[0], leaf[1], f);
  const Rgba u0 = combine_unit(cl.ops[0], leaf[0], leaf[1], f);
  const Rgba u1 = n == 4 ? combine_unit(cl.ops[1], leaf[2], leaf[3], f) : leaf[2];
  return combine_unit(cl.ops[2], u0, u1, f);
}

}  // namespace vpsim::pipelines
