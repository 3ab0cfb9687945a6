// vpsim::Error — every refusal in vpsim has a name.
//
// Errors carry a short code (the name of the refusal, e.g. "CantSubsample", "UnknownKey",
// "MalformedFile") and a message that names the offending input. The CLI prints
// "error [Code]: message" and exits non-zero; nothing is silently altered.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "sim/printable.h"

namespace vpsim {

class Error : public std::runtime_error {
 public:
  // The message is kept printable (sim/printable.h): a refusal that quotes an input file's
  // bytes carries them as \xNN, so no caller can print raw binary.
  Error(std::string code, const std::string& message)
      : std::runtime_error(printable(message, std::string::npos, /*keep_lines=*/true)),
        code_(std::move(code)) {}
  const std::string& code() const { return code_; }

 private:
  std::string code_;
};

// Throws vpsim::Error with a fmt-formatted message.
template <typename... Args>
[[noreturn]] void fail(const std::string& code, fmt::format_string<Args...> f, Args&&... args) {
  throw Error(code, fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace vpsim
