// Helpers shared by the tests: where the real volumes are, and skipping when they are absent
// (failing under CI=true).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace vpsim::test {

// ../shared/data relative to the project root, or $VPSIM_DATA_DIR when set.
inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("VPSIM_DATA_DIR")) return env;
  return std::filesystem::path(VPSIM_SOURCE_ROOT) / ".." / "shared" / "data";
}

inline std::filesystem::path source_root() {
  return VPSIM_SOURCE_ROOT;
}

// CI=true: a test whose data is missing fails instead of skipping.
inline bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci && std::string(ci) == "true";
}

}  // namespace vpsim::test

// Skips the current test with a clear message when a data file or folder is missing (fails
// it when CI=true).
#define VPSIM_REQUIRE_DATA(path)                                                           \
  do {                                                                                     \
    if (!std::filesystem::exists(path)) {                                                  \
      if (::vpsim::test::in_ci())                                                          \
        FAIL() << "CI=true and data not found: " << (path).string()                        \
               << " (expected ../shared/data beside the project; set VPSIM_DATA_DIR)";     \
      GTEST_SKIP() << "data not found: " << (path).string()                                \
                   << " (expected ../shared/data beside the project; set VPSIM_DATA_DIR)"; \
    }                                                                                      \
  } while (0)
