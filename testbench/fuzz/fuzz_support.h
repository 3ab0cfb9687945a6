// Fuzz harness support: every harness is one LLVMFuzzerTestOneInput over one reader.
//
// The readers take paths, so an input is written to a file in a private scratch folder
// (under $TMPDIR) with the extension that selects the reader, and read back. The contract
// under test: a reader either returns a volume or throws vpsim::Error. Anything else (another
// exception, an abort, a sanitizer report, an allocation over libFuzzer's -malloc_limit_mb, a
// hang over -timeout) is a defect. (Messages are printable by construction: sim/error.h.)
#pragma once

#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "sim/error.h"

namespace vpsim::fuzz {

// The harness's scratch folder (created once per process, removed at exit).
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const char* t = std::getenv("TMPDIR");
    std::filesystem::path d =
        std::filesystem::path(t && *t ? t : "/tmp") / ("vpsim-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    static struct Cleanup {
      std::filesystem::path p;
      ~Cleanup() {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    } cleanup{d};
    return d;
  }();
  return dir;
}

// Writes `size` bytes to scratch()/name and returns the path.
inline std::filesystem::path write_input(const std::string& name, const std::uint8_t* data,
                                         std::size_t size) {
  const std::filesystem::path p = scratch() / name;
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!f) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", p.c_str());
    std::abort();
  }
  return p;
}

// Runs `read` and accepts its outcome when it returns or throws vpsim::Error; anything else
// escapes (and ends the run as a defect).
template <class F>
int accept_outcome(F&& read) {
  try {
    read();
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace vpsim::fuzz
