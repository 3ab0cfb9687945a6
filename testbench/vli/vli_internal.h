// Helpers shared by the host API's sources (not part of the API).
#pragma once

#include <functional>
#include <string>

#include "testbench/vli/vli.h"

namespace vpsim::vli {

// The Result of a refusal `code` with `message`.
Result fail_result(const std::string& code, const std::string& message);
// Runs `call`, turning a vpsim::Error (and std::bad_alloc, any other exception) into a Result.
Result guarded(const std::function<void()>& call);
// A YAML double-quoted string (names and paths in scene text).
std::string quoted(const std::string& s);

}  // namespace vpsim::vli
