// Helpers shared by the tests: where the real volumes are, and skipping when they are absent
// (failing under CI=true).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>
#include <vector>

#include "sim/error.h"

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

// A scratch folder per test (under the system temp folder, named by `prefix`, the run's seed
// and the test), emptied on creation and removed at the end. A parameterised test's name has a
// '/' ("Name/3"), which is replaced: the folder must be one level, or its parent would stay.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix) {
    std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(test.begin(), test.end(), '/', '_');
    path_ = std::filesystem::temp_directory_path() /
            (prefix + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + test);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  // Writes `bytes` to `name` (sub-folders made as needed); returns its path.
  std::filesystem::path write(const std::string& name, const std::string& bytes) const {
    const std::filesystem::path p = path_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return p;
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// f() must throw vpsim::Error with `code`, and its message must contain every one of `words`.
template <typename F>
void expect_error(const std::string& code, std::initializer_list<std::string> words, F&& f) {
  try {
    f();
    ADD_FAILURE() << "no vpsim::Error, expected " << code;
  } catch (const vpsim::Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    for (const auto& w : words)
      EXPECT_NE(std::string(e.what()).find(w), std::string::npos)
          << "message lacks '" << w << "': " << e.what();
  }
}

inline std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Scene overrides of the depth tests' small oblique view: a 32³ phantom into 32², azimuth 30,
// elevation 20, unshaded, early termination off.
inline std::vector<std::string> oblique_phantom_view() {
  return {"volume.phantom.size=[32,32,32]",
          "camera.image=[32,32]",
          "camera.azimuth=30",
          "camera.elevation=20",
          "shading.enabled=false",
          "early_ray_termination.enabled=false"};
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
