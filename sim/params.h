// vpsim parameters, declared at the point of use.
//
// A Params object holds the key/value pairs of a configuration (a YAML file flattened to
// dotted keys, plus `key=value` overrides). Code reads a parameter where it uses it and
// declares it in the same call: description, unit, default (or required) and range.
//
//   int n = p.get<int>("channels", 8, {"memory channels", "channels", 1, 64});
//
// A missing required key, a value that does not parse or is out of range, and a duplicate
// YAML key are errors naming the key. After setup, check_all_used() refuses any key that no
// code read, so a typo cannot pass silently. scope("memory") gives a view whose keys are
// prefixed "memory."; views share one store. declared() lists everything read, for --help
// style documentation.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vpsim {

struct ParamDoc {
  ParamDoc(const char* d) : description(d) {}  // NOLINT: implicit on purpose
  ParamDoc(std::string d, std::string u = "") : description(std::move(d)), unit(std::move(u)) {}
  ParamDoc(std::string d, std::string u, double lo, double hi)
      : description(std::move(d)), unit(std::move(u)), min(lo), max(hi) {}
  std::string description;
  std::string unit;
  std::optional<double> min, max;  // inclusive range, numbers only
};

struct ParamInfo {
  std::string key;
  ParamDoc doc;
  std::string default_text;  // empty when required
  bool required = false;
  std::vector<std::string> choices;
};

class Params {
 public:
  Params();
  static Params from_yaml_file(const std::string& path);
  static Params from_yaml_string(const std::string& text, const std::string& origin = "<yaml>");

  // Sets or replaces a value (full key, not scoped). "key=value" form for -p overrides.
  void set(const std::string& key, const std::string& value, const std::string& origin = "");
  void set_override(const std::string& key_eq_value);

  Params scope(const std::string& prefix) const;
  const std::string& prefix() const { return prefix_; }
  bool has(const std::string& key) const;

  template <typename T>
  T get(const std::string& key, const T& def, const ParamDoc& doc) const;
  template <typename T>
  T require(const std::string& key, const ParamDoc& doc) const;
  // A string restricted to one of `choices`.
  std::string choice(const std::string& key, const std::string& def,
                     const std::vector<std::string>& choices, const ParamDoc& doc) const;

  // Throws Error("UnknownKey") naming every key that was set but never read.
  void check_all_used() const;
  std::vector<std::string> unused_keys() const;
  std::vector<ParamInfo> declared() const;
  std::string help() const;  // a table of every declared parameter

 private:
  struct Value {
    std::string text, origin;
    bool used = false;
  };
  struct Store {
    std::map<std::string, Value> values;
    std::map<std::string, ParamInfo> declared;
  };
  std::string full(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  const Value* lookup(const std::string& full_key, const ParamInfo& info) const;
  template <typename T>
  T parse(const std::string& full_key, const Value& v, const ParamDoc& doc) const;
  template <typename T>
  static std::string to_text(const T& v);

  std::shared_ptr<Store> store_;
  std::string prefix_;
};

}  // namespace vpsim
