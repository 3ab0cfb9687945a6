#include "sim/params.h"

#include <yaml-cpp/yaml.h>

#include <fmt/format.h>
#include <charconv>
#include <cstdint>
#include <set>

#include "sim/error.h"
#include "sim/printable.h"

namespace vpsim {

namespace {

void flatten(const YAML::Node& node, const std::string& prefix, const std::string& origin,
             Params& out, std::set<std::string>& seen) {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      std::string k = kv.first.as<std::string>();
      std::string key = prefix.empty() ? k : prefix + "." + k;
      if (!seen.insert(key).second)
        fail("DuplicateKey", "{}:{}: key '{}' appears twice", origin, kv.first.Mark().line + 1,
             key);
      flatten(kv.second, key, origin, out, seen);
    }
  } else if (node.IsScalar()) {
    out.set(prefix, node.Scalar(), fmt::format("{}:{}", origin, node.Mark().line + 1));
  } else if (node.IsNull()) {
    if (!prefix.empty()) fail("BadParam", "{}: key '{}' has no value", origin, prefix);
  } else {
    fail("BadParam", "{}:{}: key '{}': lists are not parameters", origin, node.Mark().line + 1,
         prefix);
  }
}

template <typename T>
bool parse_int(const std::string& s, T& out, bool& overflow) {
  const char* b = s.data();
  const char* e = s.data() + s.size();
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) b += 2, base = 16;
  auto r = std::from_chars(b, e, out, base);
  overflow = r.ec == std::errc::result_out_of_range && r.ptr == e;
  return r.ec == std::errc() && r.ptr == e && b != e;
}

}  // namespace

Params::Params() : store_(std::make_shared<Store>()) {}

Params Params::from_yaml_string(const std::string& text, const std::string& origin) {
  Params p;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail("MalformedFile", "{}: {}", origin, e.what());
  }
  std::set<std::string> seen;
  if (!root.IsNull() && !root.IsMap()) fail("MalformedFile", "{}: top level must be a map", origin);
  flatten(root, "", origin, p, seen);
  return p;
}

Params Params::from_yaml_file(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    fail("CantRead", "cannot read configuration '{}'", path);
  } catch (const YAML::Exception& e) {
    fail("MalformedFile", "{}: {}", path, e.what());
  }
  Params p;
  std::set<std::string> seen;
  if (!root.IsNull() && !root.IsMap()) fail("MalformedFile", "{}: top level must be a map", path);
  flatten(root, "", path, p, seen);
  return p;
}

void Params::set(const std::string& key, const std::string& value, const std::string& origin) {
  if (key.empty()) fail("BadParam", "empty parameter key");
  store_->values[key] = Value{value, origin.empty() ? "override" : origin, false};
}

void Params::set_override(const std::string& kv) {
  auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    fail("BadParam", "override '{}' is not of the form key=value", kv);
  set(kv.substr(0, eq), kv.substr(eq + 1), "-p " + kv);
}

Params Params::scope(const std::string& prefix) const {
  Params p = *this;
  p.prefix_ = full(prefix);
  return p;
}

bool Params::has(const std::string& key) const {
  return store_->values.count(full(key)) != 0;
}

const Params::Value* Params::lookup(const std::string& fk, const ParamInfo& info) const {
  auto [it, inserted] = store_->declared.emplace(fk, info);
  if (!inserted &&
      (it->second.default_text != info.default_text || it->second.required != info.required))
    fail("DuplicateParam", "parameter '{}' declared twice with different defaults", fk);
  auto v = store_->values.find(fk);
  if (v == store_->values.end()) {
    if (info.required)
      fail("MissingKey", "required parameter '{}' ({}) is not set", fk, info.doc.description);
    return nullptr;
  }
  v->second.used = true;
  return &v->second;
}

template <typename T>
std::string Params::to_text(const T& v) {
  if constexpr (std::is_same_v<T, bool>)
    return v ? "true" : "false";
  else if constexpr (std::is_same_v<T, std::string>)
    return v;
  else
    return fmt::format("{}", v);
}

template <typename T>
T Params::parse(const std::string& fk, const Value& v, const ParamDoc& doc) const {
  T out{};
  bool ok = true;
  if constexpr (std::is_same_v<T, bool>) {
    if (v.text == "true" || v.text == "yes" || v.text == "on" || v.text == "1")
      out = true;
    else if (v.text == "false" || v.text == "no" || v.text == "off" || v.text == "0")
      out = false;
    else
      ok = false;
  } else if constexpr (std::is_same_v<T, std::string>) {
    out = v.text;
  } else if constexpr (std::is_integral_v<T>) {
    bool overflow = false;
    ok = parse_int(v.text, out, overflow);
    if (overflow)
      fail("ParamOutOfRange",
           "{}: parameter '{}' = {} is out of range for its type ({}-bit {} integer; the "
           "parameter's range is [{}, {}] {})",
           v.origin, fk, printable(v.text), 8 * sizeof(T),
           std::is_signed_v<T> ? "signed" : "unsigned",
           doc.min ? fmt::format("{}", *doc.min) : "-inf",
           doc.max ? fmt::format("{}", *doc.max) : "inf", doc.unit);
  } else {
    std::size_t used = 0;
    try {
      out = static_cast<T>(std::stod(v.text, &used));
    } catch (...) {
      ok = false;
    }
    ok = ok && used == v.text.size();
  }
  if (!ok)
    fail("BadParam", "{}: parameter '{}' = '{}' is not a valid value ({})", v.origin, fk,
         printable(v.text), doc.description);
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    double d = static_cast<double>(out);
    if ((doc.min && d < *doc.min) || (doc.max && d > *doc.max))
      fail("ParamOutOfRange", "{}: parameter '{}' = {} is outside [{}, {}] {}", v.origin, fk,
           v.text, doc.min ? fmt::format("{}", *doc.min) : "-inf",
           doc.max ? fmt::format("{}", *doc.max) : "inf", doc.unit);
  }
  return out;
}

template <typename T>
T Params::get(const std::string& key, const T& def, const ParamDoc& doc) const {
  std::string fk = full(key);
  const Value* v = lookup(fk, ParamInfo{fk, doc, to_text(def), false, {}});
  return v ? parse<T>(fk, *v, doc) : def;
}

template <typename T>
T Params::require(const std::string& key, const ParamDoc& doc) const {
  std::string fk = full(key);
  const Value* v = lookup(fk, ParamInfo{fk, doc, "", true, {}});
  return parse<T>(fk, *v, doc);
}

std::string Params::choice(const std::string& key, const std::string& def,
                           const std::vector<std::string>& choices, const ParamDoc& doc) const {
  std::string fk = full(key);
  const Value* v = lookup(fk, ParamInfo{fk, doc, def, false, choices});
  std::string s = v ? v->text : def;
  for (const auto& c : choices)
    if (c == s) return s;
  fail("BadParam", "{}: parameter '{}' = '{}' is not one of: {}", v ? v->origin : "default", fk, s,
       fmt::join(choices, ", "));
}

std::vector<std::string> Params::unused_keys() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : store_->values)
    if (!v.used) out.push_back(k + " (" + v.origin + ")");
  return out;
}

void Params::check_all_used() const {
  auto u = unused_keys();
  if (!u.empty()) fail("UnknownKey", "unknown or unread key(s): {}", fmt::join(u, ", "));
}

std::vector<ParamInfo> Params::declared() const {
  std::vector<ParamInfo> out;
  for (const auto& [k, i] : store_->declared) out.push_back(i);
  return out;
}

std::string Params::help() const {
  std::string s;
  for (const auto& [k, i] : store_->declared) {
    std::string range;
    if (i.doc.min || i.doc.max)
      range = fmt::format(" [{}..{}]", i.doc.min ? fmt::format("{}", *i.doc.min) : "",
                          i.doc.max ? fmt::format("{}", *i.doc.max) : "");
    if (!i.choices.empty()) range = fmt::format(" {{{}}}", fmt::join(i.choices, "|"));
    s += fmt::format("{:<36} {:<12} {:<10}{} {}\n", k, i.required ? "(required)" : i.default_text,
                     i.doc.unit, range, i.doc.description);
  }
  return s;
}

#define VPSIM_PARAM_TYPE(T)                                                       \
  template T Params::get<T>(const std::string&, const T&, const ParamDoc&) const; \
  template T Params::require<T>(const std::string&, const ParamDoc&) const;
VPSIM_PARAM_TYPE(bool)
VPSIM_PARAM_TYPE(int)
VPSIM_PARAM_TYPE(unsigned)
VPSIM_PARAM_TYPE(long)
VPSIM_PARAM_TYPE(unsigned long)
VPSIM_PARAM_TYPE(long long)
VPSIM_PARAM_TYPE(unsigned long long)
VPSIM_PARAM_TYPE(double)
VPSIM_PARAM_TYPE(std::string)
#undef VPSIM_PARAM_TYPE

}  // namespace vpsim
