// `vpsim describe [--json]`: every hardware, datapath and scene parameter (name, unit,
// default, range, description) and every counter of a cycle run's stats.json, so that sweep
// files and reports are written against a schema (docs/exploration.md).
//
// Hardware parameters are the registry of sim/params as ChipConfig::from_params declares
// them; counters are the statistics registry of a chip built (not run) on a small phantom
// with every unit (units: all) and the given -c/--hw configuration, with its epoch series;
// scene keys come from testbench/scene/scene_schema; datapath knobs from the table below,
// checked against DatapathConfig (describe_test).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "sequencer/chip.h"
#include "sequencer/chip_config.h"
#include "sim/params.h"
#include "testbench/cli/commands.h"
#include "testbench/scene/scene_file.h"
#include "testbench/scene/scene_schema.h"

namespace vpsim {

namespace {

using nlohmann::json;

struct DatapathKnob {
  const char* name;
  int min, max;
  const char* description;
};

// The -d knobs (docs/datapath.md): ranges as DatapathConfig::validate() checks them
// (describe_test sets each end and one step beyond through set_datapath_param).
const std::vector<DatapathKnob>& datapath_knobs() {
  static const std::vector<DatapathKnob> k = {
      {"position_frac", 8, 40, "fraction bits of sample positions and their DDA increments"},
      {"depth_frac", 16, 40, "fraction bits of the depth DDA"},
      {"weight_bits", 1, 24, "interpolation weights (at most position_frac)"},
      {"interp_extra_frac", 0, 12, "fraction bits kept below the value LSB after interpolation"},
      {"color_frac", 8, 30, "colour, alpha and accumulator fraction bits (U1.F)"},
      {"opacity_index_bits", 4, 16, "opacity-correction table index bits"},
      {"gcorr_frac", 4, 24, "gradient-correction coefficient fraction bits"},
      {"rmap_size", 2, 64, "reflectance cube-map face size S (S x S entries)"},
      {"rmap_bilinear", 0, 1, "bilinear reflectance-map lookup (1) or nearest (0)"},
      {"rmap_frac", 4, 20, "reflectance entry fraction bits (U4.F)"},
      {"rmap_coord_frac", 1, 12, "bilinear weight bits of the cube-map lookup"},
      {"gm_table_size", 2, 4096, "gradient-magnitude modulation table entries"},
      {"sum_bits", 12, 40, "sum-and-count: alpha sum bits (saturating)"},
      {"count_bits", 1, 40, "sum-and-count: sample count bits (saturating)"},
      {"ert_threshold_bits", 1, 16, "early-ray-termination threshold bits"},
      {"depth_bits", 8, 24, "depth output bits"},
      {"output_bits", 8, 16, "output pixel channel bits: 8, 12 or 16"},
      {"exact_classification", 0, 1, "attribution: exact classification instead of the table"},
      {"exact_opacity", 0, 1, "attribution: exact opacity correction instead of the table"},
      {"exact_shading", 0, 1, "attribution: exact Phong instead of the reflectance maps"},
      {"exact_output", 0, 1, "attribution: output pixels unrounded"},
  };
  return k;
}

int datapath_default(const std::string& name) {
  const pipelines::DatapathConfig d;
  // The defaults as DatapathConfig::describe() prints them ("name=value ...").
  const std::string all = d.describe() +
                          " exact_classification=0 exact_opacity=0 "
                          "exact_shading=0 exact_output=0";
  const std::string key = " " + name + "=";
  const auto at = (" " + all).find(key);
  if (at == std::string::npos) fail("Internal", "datapath knob '{}' has no default", name);
  return std::stoi((" " + all).substr(at + key.size()));
}

// A phantom small enough that building the chip on it costs milliseconds.
constexpr const char* kProbeScene = R"(
name: describe-probe
volume: {phantom: {kind: sphere, size: [8, 8, 8]}}
camera: {image: [8, 8]}
classification: {table: {size: 256, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}
shading: {enabled: true}
)";

void flatten_counters(const json& node, const std::string& prefix, json& out) {
  if (node.contains("unit") && node.contains("description") && !node["unit"].is_object()) {
    const char* kind = node.contains("bins")                                         ? "histogram"
                       : node.contains("per_epoch")                                  ? "series"
                       : node.contains("value") && node["value"].is_number_integer() ? "counter"
                                                                                     : "formula";
    json c = {{"name", prefix},
              {"unit", node["unit"]},
              {"description", node["description"]},
              {"kind", kind}};
    if (node.contains("bin_width")) c["bin_width"] = node["bin_width"];
    out.push_back(c);
    return;
  }
  for (const auto& [k, v] : node.items())
    flatten_counters(v, prefix.empty() ? k : prefix + "." + k, out);
}

json describe_json(const DescribeArgs& a) {
  json root;
  // Hardware: the parameters ChipConfig reads, as sim/params declares them.
  Params p = a.hw_config.empty() ? Params() : Params::from_yaml_file(a.hw_config);
  for (const std::string& o : a.hw_overrides) p.set_override(o);
  const sequencer::ChipConfig hw = sequencer::ChipConfig::from_params(p);
  p.check_all_used();
  json& h = root["hardware"] = json::array();
  for (const ParamInfo& i : p.declared()) {
    json e = {{"name", i.key},
              {"unit", i.doc.unit},
              {"default", i.required ? json(nullptr) : json(i.default_text)},
              {"description", i.doc.description}};
    if (i.doc.min) e["min"] = *i.doc.min;
    if (i.doc.max) e["max"] = *i.doc.max;
    if (!i.choices.empty()) e["choices"] = i.choices;
    h.push_back(e);
  }
  json& d = root["datapath"] = json::array();
  for (const DatapathKnob& k : datapath_knobs())
    d.push_back({{"name", k.name},
                 {"unit", k.max == 1 ? "flag" : "bits"},
                 {"default", std::to_string(datapath_default(k.name))},
                 {"min", k.min},
                 {"max", k.max},
                 {"description", k.description}});
  json& s = root["scene"] = json::array();
  for (const SceneKey& k : scene_keys())
    s.push_back({{"name", k.name},
                 {"unit", k.unit},
                 {"default", k.default_text},
                 {"range", k.range},
                 {"description", k.description}});
  // Counters: the registry of a chip with every unit on this configuration.
  sequencer::ChipConfig all = hw;
  all.all_units = true;
  const Scene probe = parse_scene(kProbeScene, "<describe probe>", ".");
  const sequencer::Chip chip(probe, all, pipelines::DatapathConfig{});
  json& c = root["counters"] = json::array();
  // As Chip::stats_json() composes them after a frame (the chip has not run: zero values).
  json stats = chip.stats().to_json(chip.stats().snapshot());
  stats["epochs"] = chip.epochs().to_json();
  flatten_counters(stats, "", c);
  return root;
}

}  // namespace

int run_describe(const DescribeArgs& a) {
  const json root = describe_json(a);
  if (a.json) {
    fmt::print("{}\n", root.dump(1));
    return 0;
  }
  auto text = [](const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); };
  for (const char* section : {"hardware", "datapath", "scene"}) {
    fmt::print("{} parameters ({}):\n", section, root[section].size());
    for (const json& e : root[section]) {
      std::string range;
      if (e.contains("range")) range = text(e["range"]);
      if (e.contains("min") || e.contains("max"))
        range = fmt::format("[{}..{}]", e.contains("min") ? text(e["min"]) : "",
                            e.contains("max") ? text(e["max"]) : "");
      if (e.contains("choices")) {
        range.clear();
        for (const json& ch : e["choices"]) range += (range.empty() ? "" : " | ") + text(ch);
      }
      fmt::print("  {:<40} {:<14} default {:<12} {:<16} {}\n", text(e["name"]), text(e["unit"]),
                 text(e["default"]), range, text(e["description"]));
    }
  }
  fmt::print("counters ({}):\n", root["counters"].size());
  for (const json& e : root["counters"])
    fmt::print("  {:<52} {:<10} {:<14} {}\n", text(e["name"]), text(e["kind"]), text(e["unit"]),
               text(e["description"]));
  return 0;
}

}  // namespace vpsim
