// Multi-field classification: the combining units against the golden's double form for all 64
// opcodes, the scene keys, and whole renders in both classification orders.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>

#include "pipelines/combiner.h"
#include "sim/error.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/golden/pipeline.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

TEST(CombiningUnit, AllOpcodesMatchTheGoldenForm) {
  std::mt19937 rng(31);
  const int f = 16;
  const double one = 65536.0;
  for (int o = 0; o < 64; ++o) {
    const CombineOp op = static_cast<CombineOp>(o);
    for (int ch : {0, 3}) {
      const int bits = ch < 3 ? 8 : 12;
      const int full = (1 << bits) - 1;
      std::uniform_int_distribution<int> code(0, full);
      for (int t = 0; t < 2000; ++t) {
        // Inputs on the table grid (expanded codes), as the classifier delivers them.
        const int ca = code(rng), cb = code(rng);
        const int64_t a = (2 * int64_t{ca} * 65536 + full) / (2 * full);
        const int64_t b = (2 * int64_t{cb} * 65536 + full) / (2 * full);
        const int64_t r = pipelines::combine_channel(op, a, b, bits, f);
        const double g =
            golden::detail::combine_value(op, double(ca) / full, double(cb) / full, bits);
        // Arithmetic: the inputs are within 2^-17 of the codes, a product adds 2^-17, k ≤ 8
        // scales the input error: ≤ 8·2·2^-17 + 2^-17 of one.
        ASSERT_LE(std::abs(r / one - g), 17.0 / 131072.0) << "op " << o << " " << ca << " " << cb;
        ASSERT_GE(r, 0);
        ASSERT_LE(r, 65536);
      }
    }
  }
}

// 16-bit words: field 0 = low byte (a sphere), field 1 = high byte (Marschner-Lobb).
Scene two_field_scene(const std::string& classification) {
  const std::string text = R"(name: two-fields
volume:
  phantom: {kind: marschner-lobb, size: [29, 29, 29], bits: 16}
fields: [{position: 0, bits: 8}, {position: 8, bits: 8}]
camera: {image: [60, 60], azimuth: 23, elevation: 31, zoom: 1.1}
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.3, diffuse: 0.6, specular: 0.3, exponent: 10}
blend: {mode: front_to_back}
classification:
)" + classification;
  Scene s = parse_scene(text, "<two-field test>", ".");
  // Replace the low byte by a ball so the two fields differ.
  auto vol = std::make_shared<Volume>(*s.volume);
  const int n = vol->dims[0];
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = x - n / 2.0, dy = y - n / 2.0, dz = z - n / 2.0;
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz) / (n / 2.0);
        const int ball = static_cast<int>(std::clamp(255.0 * (1.2 - r), 0.0, 255.0));
        uint16_t& w = vol->words[vol->index(x, y, z)];
        w = static_cast<uint16_t>((w & 0xFF00) | ball);
      }
  s.volume = vol;
  return s;
}

const char* kTables = R"(  table:
    size: 256
    points: [[0, 0, 0, 0, 0], [0.5, 1.0, 0.2, 0.1, 0.2], [1.0, 1.0, 0.9, 0.2, 0.6]]
  tables:
    - field: 1
      table:
        size: 4096
        points: [[0, 0.1, 0.1, 1.0, 0.0], [0.6, 0.2, 0.8, 0.4, 0.5], [1.0, 0.9, 0.9, 0.9, 0.9]]
)";

struct MultiCase {
  const char* order;
  const char* combine;
};

// The case as gtest prints it (the discovered test's name carries it), not its bytes.
void PrintTo(const MultiCase& c, std::ostream* os) { *os << c.order << " " << c.combine; }

class MultiField : public ::testing::TestWithParam<MultiCase> {};

TEST_P(MultiField, GoldenAgreesAndFunctionalWithinBudget) {
  const MultiCase& c = GetParam();
  const Scene s = two_field_scene(std::string("  order: ") + c.order + "\n" + kTables +
                                  "  combine: " + c.combine + "\n");
  ASSERT_EQ(s.classification.leaves(), 2);
  const Image g = render_golden(s), rc = render_raycast(s);
  for (std::size_t i = 0; i < g.rgba.size(); ++i)
    ASSERT_NEAR(g.rgba[i], rc.rgba[i], 1e-6 * std::max(1.0, std::abs(g.rgba[i])));
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  double mx = 0.0, s2 = 0.0;
  std::size_t over = 0;
  const std::size_t n = g.rgba.size() / 4;
  for (std::size_t i = 0; i < n; ++i) {
    double pm = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double d = std::abs(f.image.rgba[4 * i + k] - g.rgba[4 * i + k]) * 255.0;
      pm = std::max(pm, d);
      s2 += d * d;
    }
    mx = std::max(mx, pm);
    over += pm > 4.0;
  }
  const double rmse = std::sqrt(s2 / (4.0 * n));
  std::printf("[ figures  ] %s %s: max %.3f LSB rmse %.4f over4 %zu\n", c.order, c.combine, mx,
              rmse, over);
  // Arithmetic opcodes: the composite budget. Logic opcodes on interpolate-first: the golden
  // rounds its interpolated table value to a code, the datapath looks up the nearest entry,
  // so a code can differ by one and flip bits: only the share of such pixels is bounded.
  const bool logic = std::string(c.combine).find("xor") != std::string::npos ||
                     std::string(c.combine).find("and") != std::string::npos;
  if (logic) {
    EXPECT_LE(static_cast<double>(over) / n, 0.05);
  } else {
    EXPECT_LE(mx, 6.0);
    EXPECT_LE(rmse, 0.5);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Ops, MultiField,
    ::testing::Values(MultiCase{"interpolate_first", "{final: max_a_b}"},
                      MultiCase{"interpolate_first", "{final: [a_plus_b, a, b, a_plus_b]}"},
                      MultiCase{"interpolate_first", "{final: [mul1_a_b, mul2_a_b, a, mul1_a_b]}"},
                      MultiCase{"interpolate_first", "{final: [b, b, b, one_minus_mul1_1a_1b]}"},
                      MultiCase{"classify_first", "{final: [min_1a_b, a, b, max_a_b]}"},
                      MultiCase{"classify_first", "{final: [xor, or, and, a_minus_b]}"},
                      MultiCase{"interpolate_first", "{final: [a, b, and, max_a_b]}"}),
    // Names from the case, not from the parameter's bytes (two pointers, which differ from
    // build to build and would make the discovered test names differ too; PrintTo above).
    [](const ::testing::TestParamInfo<MultiCase>& i) {
      return std::string(i.param.order) + "_" + std::to_string(i.index);
    });

TEST(MultiField, FourTablesAndAGradientField) {
  const std::string leaves = std::string(kTables) + R"(    - field: 0
      table: {size: 256, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 0.3]]}
    - field: 1
      table: {size: 256, points: [[0, 1, 1, 1, 0.4], [1, 0, 0, 0, 0]]}
  combine: {unit0: max_a_b, unit1: a_plus_b, final: [mul1_a_b, a, b, max_a_b]}
  gradient_field: 1
)";
  const Scene s = two_field_scene("  order: interpolate_first\n" + leaves);
  ASSERT_EQ(s.classification.leaves(), 4);
  EXPECT_EQ(s.classification.shading_field(), 1);
  const Image g = render_golden(s);
  const FunctionalResult f = render_functional(s, pipelines::DatapathConfig{});
  double mx = 0.0;
  for (std::size_t i = 0; i < g.rgba.size(); ++i)
    mx = std::max(mx, std::abs(f.image.rgba[i] - g.rgba[i]) * 255.0);
  EXPECT_LE(mx, 6.0);
}

TEST(MultiField, SceneKeysAreChecked) {
  auto parse = [](const std::string& combine) {
    return two_field_scene(std::string("  order: classify_first\n") + kTables + combine);
  };
  EXPECT_NO_THROW(parse("  combine: {final: one_minus_mul8_1a_b}\n"));
  EXPECT_THROW(parse("  combine: {unit0: mul1_a_b}\n"), Error);    // multiply outside final
  EXPECT_THROW(parse("  combine: {final: frobnicate}\n"), Error);  // unknown opcode
  EXPECT_THROW(parse("  combine: {final: [a, b]}\n"), Error);      // one or four
  EXPECT_THROW(parse("  gradient_field: 7\n"), Error);
  // Two 4096-entry tables are refused (VLI: only one).
  EXPECT_THROW(two_field_scene(R"(  table: {size: 4096, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}
  tables: [{field: 1, table: {size: 4096, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}]
)"),
               Error);
}

}  // namespace
}  // namespace vpsim
