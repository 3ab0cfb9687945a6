#include "testbench/scene/yaml_reader.h"

#include <cmath>

namespace vpsim {

MapReader::MapReader(YAML::Node node, std::string file, std::string where)
    : node_(std::move(node)), file_(std::move(file)), where_(std::move(where)) {
  if (!node_.IsMap())
    fail("BadValue", "{}: '{}' (line {}) must be a mapping of keys to values", file_,
         where_.empty() ? "<document>" : where_, node_.Mark().line + 1);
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
  return MapReader(raw(key), file_, path(key));
}

std::string MapReader::choice(const std::string& key, const std::vector<std::string>& allowed,
                              const std::string& fallback) {
  std::string v = get<std::string>(key, fallback);
  for (const auto& a : allowed)
    if (a == v) return v;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  fail("BadValue", "{}: '{}' (line {}) is '{}'; allowed: {}", file_, path(key), line_of(key), v,
       list);
}

void MapReader::finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (!read_.count(k))
      fail("UnknownKey", "{}: unknown key '{}' (line {})", file_, path(k),
           it->first.Mark().line + 1);
  }
}

void MapReader::type_error(const std::string& key, const YAML::Node& n,
                           const char* expected) const {
  fail("BadValue", "{}: '{}' (line {}) must be {}", file_, path(key), n.Mark().line + 1, expected);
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
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v)) type_error(key, n, "an integer");
  if (v < -(1LL << 31) || v >= (1LL << 31)) type_error(key, n, "an integer in 32-bit range");
  return static_cast<int>(v);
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
    fail("BadOverride", "override '{}' must have the form key.path=value", assignment);
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    fail("BadOverride", "override '{}': value is not valid YAML ({})", assignment, e.msg);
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
    if (parts[i].empty()) fail("BadOverride", "override '{}': empty key component", assignment);
    YAML::Node next = chain.back()[parts[i]];
    if (!next.IsDefined() || next.IsNull())
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
    next = chain.back()[parts[i]];
    if (!next.IsMap())
      fail("BadOverride", "override '{}': '{}' is not a mapping", assignment, parts[i]);
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

}  // namespace vpsim
