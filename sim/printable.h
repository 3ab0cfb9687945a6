// printable() — text from an input, safe to print in a message.
//
// A refusal may quote what it refused (a YAML scalar, a header field, an override). Input
// files can hold any bytes; a message must not write raw binary to the terminal. printable()
// keeps printable ASCII and well-formed UTF-8, writes every other byte as \xNN (and tab,
// newline, carriage return as \t, \n, \r unless `keep_lines`), and shortens text longer than
// `max` bytes to its first `max` with "..." after it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace vpsim {

inline std::string printable(std::string_view s, std::size_t max = 80, bool keep_lines = false) {
  std::string out;
  const std::size_t n = s.size() < max ? s.size() : max;
  // Length of a well-formed UTF-8 sequence starting at s[i] (0 if none).
  auto utf8_len = [&](std::size_t i) -> std::size_t {
    const auto b = static_cast<unsigned char>(s[i]);
    const std::size_t len = b >= 0xC2 && b <= 0xDF   ? 2
                            : b >= 0xE0 && b <= 0xEF ? 3
                            : b >= 0xF0 && b <= 0xF4 ? 4
                                                     : 0;
    if (len == 0 || i + len > s.size()) return 0;
    for (std::size_t k = 1; k < len; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      if (c < 0x80 || c > 0xBF) return 0;
    }
    return len;
  };
  for (std::size_t i = 0; i < n;) {
    const auto b = static_cast<unsigned char>(s[i]);
    if (b >= 0x20 && b < 0x7F) {
      out += static_cast<char>(b);
      ++i;
    } else if (keep_lines && (b == '\n' || b == '\t')) {
      out += static_cast<char>(b);
      ++i;
    } else if (b == '\n' || b == '\t' || b == '\r') {
      out += b == '\n' ? "\\n" : b == '\t' ? "\\t" : "\\r";
      ++i;
    } else if (const std::size_t len = b >= 0x80 ? utf8_len(i) : 0; len > 0) {
      out.append(s.substr(i, len));
      i += len;
    } else {
      out += fmt::format("\\x{:02x}", b);
      ++i;
    }
  }
  if (s.size() > n) out += "...";
  return out;
}

}  // namespace vpsim
