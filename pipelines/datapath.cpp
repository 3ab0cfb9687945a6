// DatapathConfig checks, listing and name=value setting.
#include "pipelines/datapath.h"

#include <fmt/format.h>

#include <cstdlib>

#include "sim/error.h"

namespace vpsim::pipelines {
namespace {

void range(const char* name, int v, int lo, int hi) {
  if (v < lo || v > hi) fail("BadDatapath", "datapath: {} = {} outside [{}, {}]", name, v, lo, hi);
}

}  // namespace

void DatapathConfig::validate() const {
  range("position_frac", position_frac, 8, 40);
  range("depth_frac", depth_frac, 16, 40);
  range("weight_bits", weight_bits, 1, 24);
  if (weight_bits > position_frac)
    fail("BadDatapath", "datapath: weight_bits {} > position_frac {}", weight_bits, position_frac);
  range("interp_extra_frac", interp_extra_frac, 0, 12);
  range("color_frac", color_frac, 8, 30);
  range("opacity_index_bits", opacity_index_bits, 4, 16);
  range("gcorr_frac", gcorr_frac, 4, 24);
  range("rmap_size", rmap_size, 2, 64);
  range("rmap_frac", rmap_frac, 4, 20);
  range("rmap_coord_frac", rmap_coord_frac, 1, 12);
  range("gm_table_size", gm_table_size, 2, 4096);
  range("sum_bits", sum_bits, 12, 40);
  range("count_bits", count_bits, 1, 40);
  range("ert_threshold_bits", ert_threshold_bits, 1, 16);
  range("depth_bits", depth_bits, 8, 24);
  if (output_bits != 8 && output_bits != 12 && output_bits != 16)
    fail("BadDatapath", "datapath: output_bits = {} (8, 12 or 16)", output_bits);
}

std::string DatapathConfig::describe() const {
  std::string s = fmt::format(
      "position_frac={} depth_frac={} weight_bits={} interp_extra_frac={} color_frac={} "
      "opacity_index_bits={} gcorr_frac={} rmap_size={} rmap_bilinear={} rmap_frac={} "
      "rmap_coord_frac={} gm_table_size={} sum_bits={} count_bits={} ert_threshold_bits={} "
      "depth_bits={} output_bits={}",
      position_frac, depth_frac, weight_bits, interp_extra_frac, color_frac, opacity_index_bits,
      gcorr_frac, rmap_size, rmap_bilinear ? 1 : 0, rmap_frac, rmap_coord_frac, gm_table_size,
      sum_bits, count_bits, ert_threshold_bits, depth_bits, output_bits);
  if (exact_classification) s += " exact_classification=1";
  if (exact_opacity) s += " exact_opacity=1";
  if (exact_shading) s += " exact_shading=1";
  if (exact_output) s += " exact_output=1";
  return s;
}

void set_datapath_param(DatapathConfig& c, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    fail("BadDatapath", "datapath parameter '{}' is not name=value", assignment);
  const std::string name = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0')
    fail("BadDatapath", "datapath parameter {}: '{}' is not an integer", name, text);
  const int iv = static_cast<int>(v);
  struct Int {
    const char* name;
    int DatapathConfig::*field;
  };
  static const Int ints[] = {{"position_frac", &DatapathConfig::position_frac},
                             {"depth_frac", &DatapathConfig::depth_frac},
                             {"weight_bits", &DatapathConfig::weight_bits},
                             {"interp_extra_frac", &DatapathConfig::interp_extra_frac},
                             {"color_frac", &DatapathConfig::color_frac},
                             {"opacity_index_bits", &DatapathConfig::opacity_index_bits},
                             {"gcorr_frac", &DatapathConfig::gcorr_frac},
                             {"rmap_size", &DatapathConfig::rmap_size},
                             {"rmap_frac", &DatapathConfig::rmap_frac},
                             {"rmap_coord_frac", &DatapathConfig::rmap_coord_frac},
                             {"gm_table_size", &DatapathConfig::gm_table_size},
                             {"sum_bits", &DatapathConfig::sum_bits},
                             {"count_bits", &DatapathConfig::count_bits},
                             {"ert_threshold_bits", &DatapathConfig::ert_threshold_bits},
                             {"depth_bits", &DatapathConfig::depth_bits},
                             {"output_bits", &DatapathConfig::output_bits}};
  for (const Int& i : ints)
    if (name == i.name) {
      c.*(i.field) = iv;
      c.validate();
      return;
    }
  struct Flag {
    const char* name;
    bool DatapathConfig::*field;
  };
  static const Flag flags[] = {{"rmap_bilinear", &DatapathConfig::rmap_bilinear},
                               {"exact_classification", &DatapathConfig::exact_classification},
                               {"exact_opacity", &DatapathConfig::exact_opacity},
                               {"exact_shading", &DatapathConfig::exact_shading},
                               {"exact_output", &DatapathConfig::exact_output}};
  for (const Flag& f : flags)
    if (name == f.name) {
      if (iv != 0 && iv != 1) fail("BadDatapath", "datapath flag {} = {} (0 or 1)", name, iv);
      c.*(f.field) = iv != 0;
      return;
    }
  fail("BadDatapath", "unknown datapath parameter '{}'", name);
}

}  // namespace vpsim::pipelines
