// Small valid input files written by hand, shared by the fuzz seed generator (seeds.cpp) and
// the reader tests: each is written from its format's specification, independently of the
// reader it feeds.
#pragma once

#include <cstdint>
#include <string>

namespace vpsim::sample_files {

// A NumPy .npy file (format version `major`: 1, 2 or 3): the magic, the version, the header
// length (2 bytes for v1, 4 after), the header dict padded with spaces to a multiple of 64
// bytes and ended by a newline, then the data.
inline std::string npy(const std::string& dict, const std::string& data, int major = 1) {
  const std::size_t pre = major == 1 ? 10 : 12;
  std::string h = dict;
  while ((pre + h.size() + 1) % 64) h += ' ';
  h += '\n';
  std::string out("\x93NUMPY", 6);
  out += char(major);
  out += '\0';
  const std::uint32_t n = std::uint32_t(h.size());
  out += {char(n & 0xff), char(n >> 8)};
  if (major != 1) out += {char(n >> 16), char(n >> 24)};
  return out + h + data;
}

}  // namespace vpsim::sample_files
