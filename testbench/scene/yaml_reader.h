// Strict YAML map reading: every key must be read exactly once or the file is refused.
//
// A MapReader wraps one YAML mapping. Sections of a scene parser take the keys they know;
// `finish()` then refuses any key nobody read, naming it with the file and line. Type errors
// name the key, the expected type and the line too. Nothing defaults silently to a typo.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "sim/error.h"

namespace vpsim {

class MapReader {
 public:
  // `where` names the section for messages, e.g. "camera"; `file` the scene file.
  MapReader(YAML::Node node, std::string file, std::string where);

  bool has(const std::string& key) const;
  YAML::Node raw(const std::string& key);  // marks the key read
  int line_of(const std::string& key) const;
  const std::string& file() const { return file_; }
  std::string path(const std::string& key) const {
    return where_.empty() ? key : where_ + "." + key;
  }

  template <typename T>
  T get(const std::string& key, const T& fallback) {
    if (!has(key)) return fallback;
    return convert<T>(key, raw(key));
  }
  template <typename T>
  T require(const std::string& key) {
    if (!has(key))
      fail("MissingKey", "{}: required key '{}' is missing (line {})", file_, path(key),
           node_.Mark().line + 1);
    return convert<T>(key, raw(key));
  }
  // A nested mapping as its own reader (the key is marked read).
  MapReader section(const std::string& key);
  // One of the allowed strings.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed,
                     const std::string& fallback);

  // Throws "UnknownKey" naming the first key that was never read.
  void finish() const;

  template <typename T>
  T convert(const std::string& key, const YAML::Node& n) const;

 private:
  [[noreturn]] void type_error(const std::string& key, const YAML::Node& n,
                               const char* expected) const;
  YAML::Node node_;
  std::string file_;
  std::string where_;
  std::set<std::string> read_;
};

// Declared here, defined in yaml_reader.cpp for the types the scene uses.
template <>
double MapReader::convert<double>(const std::string&, const YAML::Node&) const;
template <>
int MapReader::convert<int>(const std::string&, const YAML::Node&) const;
template <>
bool MapReader::convert<bool>(const std::string&, const YAML::Node&) const;
template <>
std::string MapReader::convert<std::string>(const std::string&, const YAML::Node&) const;
template <>
std::vector<double> MapReader::convert<std::vector<double>>(const std::string&,
                                                            const YAML::Node&) const;
template <>
std::vector<std::string> MapReader::convert<std::vector<std::string>>(const std::string&,
                                                                      const YAML::Node&) const;

// Reads a fixed-size numeric vector ("expected 3 numbers").
template <std::size_t N>
std::array<double, N> get_array(MapReader& r, const std::string& key,
                                const std::array<double, N>& fallback) {
  if (!r.has(key)) return fallback;
  auto v = r.convert<std::vector<double>>(key, r.raw(key));
  if (v.size() != N)
    fail("BadValue", "{}: '{}' (line {}) needs {} numbers, got {}", r.file(), r.path(key),
         r.line_of(key), N, v.size());
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
  return out;
}

// Applies "a.b.c=value" overrides to a YAML document (value parsed as YAML).
void apply_override(YAML::Node& root, const std::string& assignment);

}  // namespace vpsim
