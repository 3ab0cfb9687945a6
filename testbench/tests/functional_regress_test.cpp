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
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

fs::path set_dir() {
  return test::source_root() / "testbench" / "regress_bittrue";
}

std::vector<std::string> case_names() {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(set_dir()))
    if (e.is_directory() && fs::exists(e.path() / "scene.yaml"))
      v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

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
  const fs::path dir = set_dir() / GetParam();
  VPSIM_REQUIRE_DATA(test::data_dir());
  pipelines::DatapathConfig cfg;
  if (fs::exists(dir / "datapath")) {
    std::istringstream in(read_text(dir / "datapath"));
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) pipelines::set_datapath_param(cfg, line);
  }
  const Scene s = load_scene(dir / "scene.yaml");
  const FunctionalResult f = render_functional(s, cfg);
  std::string expected = read_text(dir / "expected_digest");
  while (!expected.empty() && (expected.back() == '\n' || expected.back() == ' '))
    expected.pop_back();
  EXPECT_EQ(digest_hex(f.digest), expected)
      << GetParam() << ": the bit-true image changed. If intended, run "
      << "scripts/update_bittrue_digests.sh BUILD_DIR " << GetParam()
      << " and explain the change in the commit message.";
  const std::string budget = read_text(dir / "budget");
  const ErrorStats e = compare_images(f.image, render_golden(s), cfg.output_bits,
                                      s.blend.mode == BlendMode::SumAndCount);
  EXPECT_LE(e.max_lsb, budget_value(budget, "max_lsb")) << GetParam();
  EXPECT_LE(e.rmse, budget_value(budget, "rmse")) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Cases, BitTrueRegression, ::testing::ValuesIn(case_names()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vpsim
