// vpsim::Error — every refusal in vpsim has a name.
//
// Errors carry a short code (the name of the refusal, e.g. "CantSubsample", "UnknownKey",
// "MalformedFile") and a message that names the offending input. The CLI prints
// "error [Code]: message" and exits non-zero; nothing is silently altered.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace vpsim {

class Error : public std::runtime_error {
 public:
  Error(std::string code, const std::string& message)
      : std::runtime_error(message), code_(std::move(code)) {}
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
