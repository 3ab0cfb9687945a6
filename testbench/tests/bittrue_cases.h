// The bit-true regression set (testbench/regress_bittrue/<case>/) as the tests read it.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pipelines/datapath.h"
#include "testbench/tests/test_support.h"

namespace vpsim::test {

inline std::filesystem::path bittrue_dir() {
  return source_root() / "testbench" / "regress_bittrue";
}

// Case names (folders holding a scene.yaml), sorted.
inline std::vector<std::string> bittrue_cases() {
  std::vector<std::string> v;
  for (const auto& e : std::filesystem::directory_iterator(bittrue_dir()))
    if (e.is_directory() && std::filesystem::exists(e.path() / "scene.yaml"))
      v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The case's `datapath` file (one name=value per line), or the defaults when absent.
inline pipelines::DatapathConfig bittrue_datapath(const std::filesystem::path& dir) {
  pipelines::DatapathConfig cfg;
  std::istringstream in(read_text(dir / "datapath"));
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) pipelines::set_datapath_param(cfg, line);
  return cfg;
}

}  // namespace vpsim::test
