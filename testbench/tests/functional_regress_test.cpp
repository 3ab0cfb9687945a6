// The bit-true regression set (testbench/regress_bittrue/): every case's functional image must
// have its expected digest and stay within its budget against the golden.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pipelines/datapath.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"
#include "testbench/scene/scene_file.h"
#include "testbench/tests/bittrue_cases.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

double budget_value(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1));
  ADD_FAILURE() << "budget has no " << key;
  return 0.0;
}

class BitTrueRegression : public ::testing::TestWithParam<std::string> {};

TEST_P(BitTrueRegression, DigestAndBudget) {
  const fs::path dir = test::bittrue_dir() / GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir());
  const pipelines::DatapathConfig cfg = test::bittrue_datapath(dir);
  const Scene s = load_scene(dir / "scene.yaml");
  const FunctionalResult f = render_functional(s, cfg);
  std::string expected = test::read_text(dir / "expected_digest");
  while (!expected.empty() && (expected.back() == '\n' || expected.back() == ' '))
    expected.pop_back();
  EXPECT_EQ(digest_hex(f.digest), expected)
      << GetParam() << ": the bit-true image changed. If intended, run "
      << "scripts/update_bittrue_digests.sh BUILD_DIR " << GetParam()
      << " and explain the change in the commit message.";
  const std::string budget = test::read_text(dir / "budget");
  const ErrorStats e = compare_images(f.image, render_golden(s), cfg.output_bits,
                                      s.blend.mode == BlendMode::SumAndCount);
  EXPECT_LE(e.max_lsb, budget_value(budget, "max_lsb")) << GetParam();
  EXPECT_LE(e.rmse, budget_value(budget, "rmse")) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Cases, BitTrueRegression, ::testing::ValuesIn(test::bittrue_cases()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vpsim
