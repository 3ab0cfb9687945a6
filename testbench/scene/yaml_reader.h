// Strict YAML map reading: every key must be read exactly once or the file is refused.
//
// A MapReader wraps one YAML mapping. Sections of a scene parser take the keys they know;
// `finish()` then refuses any key nobody read, naming it with the file and line. Type errors
// name the key, the expected type and the line too. Nothing defaults silently to a typo.
// Numbers are read with their range (number(), integer(), numbers(), integers()): a value
// outside it is refused naming the key, the value and the range. A value set by a command-line
// override is named by the override ("-p camera.zoom=abc"), not by a line of the file.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "sim/error.h"

namespace vpsim {

// The inclusive range of a numeric key and, for a physical range, why (for messages).
struct NumRange {
  double lo, hi;
  const char* why = nullptr;
};

class MapReader {
 public:
  // `where` names the section for messages, e.g. "camera"; `file` the scene file;
  // `overrides` the "key.path=value" assignments applied to the document.
  MapReader(YAML::Node node, std::string file, std::string where,
            std::shared_ptr<const std::vector<std::string>> overrides = nullptr);
  // Another mapping of the same document (a list element), named `where`.
  MapReader child(YAML::Node node, std::string where) const {
    return MapReader(std::move(node), file_, std::move(where), overrides_);
  }

  bool has(const std::string& key) const;
  YAML::Node raw(const std::string& key);  // marks the key read
  int line_of(const std::string& key) const;
  const std::string& file() const { return file_; }
  std::string path(const std::string& key) const {
    return where_.empty() ? key : where_ + "." + key;
  }
  // Where the value of `key` (or the node `n` under it) came from, for messages:
  // "scene.yaml: 'camera.zoom' (line 7)", or "-p camera.zoom=abc: 'camera.zoom'" when an
  // override set it.
  std::string at(const std::string& key) const;
  std::string at(const std::string& key, const YAML::Node& n) const;
  // This section, at the line of its key `key` ("scene.yaml: 'volume' (line 3)"), or the
  // override that created that key or the section ("-p volume.raw.dims=[4,4,4]: 'volume'").
  std::string here(const std::string& key) const { return at_path(where_, line_of(key)); }
  // Whether the value of `key` was set, or the key created, by a command-line override.
  bool overridden(const std::string& key) const {
    return override_for(path(key), line_of(key)) != nullptr;
  }

  // A finite number in [r.lo, r.hi].
  double number(const std::string& key, double fallback, NumRange r);
  // An integer (no fraction, no exponent overflow) in [lo, hi].
  long long integer(const std::string& key, long long fallback, long long lo, long long hi);
  // Fixed-size lists of numbers / integers, each element in range.
  template <std::size_t N>
  std::array<double, N> numbers(const std::string& key, const std::array<double, N>& fallback,
                                NumRange r) {
    if (!has(key)) return fallback;
    const YAML::Node n = raw(key);
    list_size(key, n, N);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = ranged(key, n[i], r);
    return out;
  }
  template <std::size_t N>
  std::array<long long, N> integers(const std::string& key,
                                    const std::array<long long, N>& fallback, long long lo,
                                    long long hi) {
    if (!has(key)) return fallback;
    const YAML::Node n = raw(key);
    list_size(key, n, N);
    std::array<long long, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = ranged_integer(key, n[i], lo, hi);
    return out;
  }
  // A value already read, checked against its range (for values computed from several keys).
  double ranged(const std::string& key, const YAML::Node& n, NumRange r) const;
  long long ranged_integer(const std::string& key, const YAML::Node& n, long long lo,
                           long long hi) const;

  template <typename T>
  T get(const std::string& key, const T& fallback) {
    if (!has(key)) return fallback;
    return convert<T>(key, raw(key));
  }
  template <typename T>
  T require(const std::string& key) {
    if (!has(key)) missing(key);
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
  [[noreturn]] void missing(const std::string& key) const;
  [[noreturn]] void type_error(const std::string& key, const YAML::Node& n,
                               const char* expected) const;
  void list_size(const std::string& key, const YAML::Node& n, std::size_t size) const;
  std::string at_path(const std::string& path, int line) const;
  // The override that set the value at `path` (its key is the path or a section holding it),
  // or, when the key has no line in the file (line <= 0: yaml-cpp marks nodes an override
  // created with line -1), the override of a key under it that created it; nullptr when the
  // value comes from the file.
  const std::string* override_for(const std::string& path, int line) const;
  YAML::Node node_;
  std::string file_;
  std::string where_;
  std::shared_ptr<const std::vector<std::string>> overrides_;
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
  if (v.size() != N) fail("BadValue", "{} needs {} numbers, got {}", r.at(key), N, v.size());
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
  return out;
}

// Applies "a.b.c=value" overrides to a YAML document (value parsed as YAML).
void apply_override(YAML::Node& root, const std::string& assignment);

}  // namespace vpsim
