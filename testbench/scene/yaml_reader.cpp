#include "testbench/scene/yaml_reader.h"

#include <cmath>
#include <cstdlib>
#include <limits>

#include "sim/printable.h"

namespace vpsim {

MapReader::MapReader(YAML::Node node, std::string file, std::string where,
                     std::shared_ptr<const std::vector<std::string>> overrides)
    : node_(std::move(node)),
      file_(std::move(file)),
      where_(std::move(where)),
      overrides_(std::move(overrides)) {
  if (!node_.IsMap()) {
    const std::string name = where_.empty() ? "<document>" : where_;
    fail("BadValue", "{} must be a mapping of keys to values",
         where_.empty() ? fmt::format("{}: '{}' (line {})", file_, name, node_.Mark().line + 1)
                        : at_path(name, node_.Mark().line + 1));
  }
}

namespace {
// `outer` is `inner` or a section holding it ("camera" holds "camera.zoom" and "camera.m[0]").
bool holds(const std::string& outer, const std::string& inner) {
  return inner == outer ||
         (inner.size() > outer.size() && inner.compare(0, outer.size(), outer) == 0 &&
          (inner[outer.size()] == '.' || inner[outer.size()] == '['));
}
}  // namespace

const std::string* MapReader::override_for(const std::string& p, int line) const {
  if (!overrides_) return nullptr;
  // The last override whose key is the path or a section holding it set the value.
  for (auto it = overrides_->rbegin(); it != overrides_->rend(); ++it)
    if (holds(it->substr(0, it->find('=')), p)) return &*it;
  // A key without a line was made by an override of a key under it: -p camera.look_at.eye=...
  // creates camera.look_at (the first such override created it).
  if (line <= 0)
    for (const std::string& o : *overrides_)
      if (holds(p, o.substr(0, o.find('=')))) return &o;
  return nullptr;
}

std::string MapReader::at_path(const std::string& p, int line) const {
  if (const std::string* o = override_for(p, line))
    return fmt::format("-p {}: '{}'", printable(*o), p);
  return fmt::format("{}: '{}' (line {})", file_, p, line);
}

void MapReader::missing(const std::string& key) const {
  // A section an override created has no line: name the override instead.
  const int line = node_.Mark().line + 1;
  if (const std::string* o = where_.empty() ? nullptr : override_for(where_, line))
    fail("MissingKey", "-p {}: '{}' has no required key '{}'", printable(*o), where_, path(key));
  fail("MissingKey", "{}: required key '{}' is missing (line {})", file_, path(key), line);
}

std::string MapReader::at(const std::string& key) const {
  return at_path(path(key), line_of(key));
}

std::string MapReader::at(const std::string& key, const YAML::Node& n) const {
  return at_path(path(key), n.Mark().line >= 0 ? n.Mark().line + 1 : line_of(key));
}

bool MapReader::has(const std::string& key) const {
  return static_cast<bool>(node_[key]);
}

YAML::Node MapReader::raw(const std::string& key) {
  read_.insert(key);
  return node_[key];
}

int MapReader::line_of(const std::string& key) const {
  for (auto it = node_.begin(); it != node_.end(); ++it)
    if (it->first.as<std::string>() == key) return it->first.Mark().line + 1;
  return node_.Mark().line + 1;
}

MapReader MapReader::section(const std::string& key) {
  return MapReader(raw(key), file_, path(key), overrides_);
}

std::string MapReader::choice(const std::string& key, const std::vector<std::string>& allowed,
                              const std::string& fallback) {
  std::string v = get<std::string>(key, fallback);
  for (const auto& a : allowed)
    if (a == v) return v;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  fail("BadValue", "{} is '{}'; allowed: {}", at(key), printable(v), list);
}

void MapReader::finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (!read_.count(k))
      fail("UnknownKey", "{}",
           at_path(path(printable(k)), it->first.Mark().line + 1) + " is an unknown key");
  }
}

void MapReader::type_error(const std::string& key, const YAML::Node& n,
                           const char* expected) const {
  if (n.IsScalar())
    fail("BadValue", "{} must be {}, got '{}'", at(key, n), expected, printable(n.Scalar()));
  fail("BadValue", "{} must be {}", at(key, n), expected);
}

void MapReader::list_size(const std::string& key, const YAML::Node& n, std::size_t size) const {
  if (!n.IsSequence()) type_error(key, n, fmt::format("a list of {} numbers", size).c_str());
  if (n.size() != size) fail("BadValue", "{} needs {} numbers, got {}", at(key, n), size, n.size());
}

namespace {
std::string range_text(double lo, double hi) {
  const double inf = std::numeric_limits<double>::infinity();
  if (hi == inf) return fmt::format("the range [{}, inf)", lo);
  return fmt::format("the range [{}, {}]", lo, hi);
}
}  // namespace

double MapReader::ranged(const std::string& key, const YAML::Node& n, NumRange r) const {
  const double v = convert<double>(key, n);
  if (!(v >= r.lo && v <= r.hi))
    fail("BadValue", "{} = {} is outside {}{}{}", at(key, n), v, range_text(r.lo, r.hi),
         r.why ? ": " : "", r.why ? r.why : "");
  return v;
}

long long MapReader::ranged_integer(const std::string& key, const YAML::Node& n, long long lo,
                                    long long hi) const {
  long long v = 0;
  if (!n.IsScalar()) type_error(key, n, "an integer");
  if (!YAML::convert<long long>::decode(n, v)) {
    // Not a 64-bit integer literal: a number with a fraction, one too large, or no number.
    double d = 0;
    if (!YAML::convert<double>::decode(n, d) || !std::isfinite(d)) {
      // A decimal number too large even for a double (1e400) is out of range, not a word.
      char* end = nullptr;
      const double h = std::strtod(n.Scalar().c_str(), &end);
      if (end && *end == '\0' && end != n.Scalar().c_str() && std::isinf(h))
        fail("BadValue", "{} = {} is out of range for a 64-bit integer (the range is {}..{})",
             at(key, n), printable(n.Scalar()), lo, hi);
      type_error(key, n, "an integer");
    }
    if (d != std::floor(d))
      fail("BadValue", "{} must be an integer, got {} (it is not rounded)", at(key, n),
           printable(n.Scalar()));
    if (std::fabs(d) >= 9.2e18)
      fail("BadValue", "{} = {} is out of range for a 64-bit integer (the range is {}..{})",
           at(key, n), printable(n.Scalar()), lo, hi);
    v = static_cast<long long>(d);
  }
  if (v < lo || v > hi)
    fail("BadValue", "{} = {} is outside the range {}..{}", at(key, n), v, lo, hi);
  return v;
}

double MapReader::number(const std::string& key, double fallback, NumRange r) {
  if (!has(key)) return fallback;
  return ranged(key, raw(key), r);
}

long long MapReader::integer(const std::string& key, long long fallback, long long lo,
                             long long hi) {
  if (!has(key)) return fallback;
  return ranged_integer(key, raw(key), lo, hi);
}

template <>
double MapReader::convert<double>(const std::string& key, const YAML::Node& n) const {
  double v = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) type_error(key, n, "a number");
  if (!std::isfinite(v)) type_error(key, n, "a finite number");
  return v;
}

template <>
int MapReader::convert<int>(const std::string& key, const YAML::Node& n) const {
  return static_cast<int>(
      ranged_integer(key, n, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
}

template <>
bool MapReader::convert<bool>(const std::string& key, const YAML::Node& n) const {
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) type_error(key, n, "true or false");
  return v;
}

template <>
std::string MapReader::convert<std::string>(const std::string& key, const YAML::Node& n) const {
  if (!n.IsScalar()) type_error(key, n, "a string");
  return n.Scalar();
}

template <>
std::vector<double> MapReader::convert<std::vector<double>>(const std::string& key,
                                                            const YAML::Node& n) const {
  if (!n.IsSequence()) type_error(key, n, "a list of numbers");
  std::vector<double> out;
  for (const auto& e : n) out.push_back(convert<double>(key, e));
  return out;
}

template <>
std::vector<std::string> MapReader::convert<std::vector<std::string>>(const std::string& key,
                                                                      const YAML::Node& n) const {
  if (!n.IsSequence()) type_error(key, n, "a list of strings");
  std::vector<std::string> out;
  for (const auto& e : n) out.push_back(convert<std::string>(key, e));
  return out;
}

void apply_override(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    fail("BadOverride", "-p {}: an override must have the form key.path=value",
         printable(assignment));
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    fail("BadOverride", "-p {}: the value is not valid YAML ({})", printable(assignment),
         printable(e.msg));
  }
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // Walk with fresh handles: yaml-cpp nodes are references, so assignment through a copy would
  // rebind the copy instead of writing into the tree.
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (parts[i].empty()) fail("BadOverride", "-p {}: empty key component", printable(assignment));
    YAML::Node next = chain.back()[parts[i]];
    if (!next.IsDefined() || next.IsNull())
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
    next = chain.back()[parts[i]];
    if (!next.IsMap())
      fail("BadOverride", "-p {}: '{}' is not a mapping", printable(assignment), parts[i]);
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

}  // namespace vpsim
