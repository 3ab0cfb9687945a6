// `vpsim info` and `vpsim compare`.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <utility>

#include "sim/error.h"
#include "sim/math.h"
#include "sim/printable.h"
#include "testbench/cli/commands.h"
#include "testbench/image_io/image_io.h"
#include "testbench/scene/scene_file.h"
#include "testbench/volume_io/volume_io.h"

namespace vpsim {
namespace fs = std::filesystem;

namespace {

// `vpsim info --scene SCENE.yaml`: the scene's volume as `info` describes a file, then where
// it came from in the scene, the fields the scene reads and the scene's correction if it
// replaces the volume's.
int run_info_scene(const InfoArgs& args) {
  if (args.float_bits_given)
    fail("BadOption",
         "--float-bits applies to a volume file; a scene quantises float volumes to its "
         "volume.float_bits (-p volume.float_bits={} sets it)",
         args.float_bits);
  const SceneVolume sv = load_scene_volume(args.scene, args.overrides);
  fmt::print("{}", describe_volume(*sv.volume));
  fmt::print("{:<14}{} (volume.{})\n", "scene:", args.scene, sv.source_key);
  fmt::print("{:<14}{}{}\n", "fields:", describe_fields(sv.fields),
             sv.fields_given ? "" : " (the default: one field over the value bits)");
  if (sv.correction)
    fmt::print("scene correction (replaces the volume's, voxel -> object):\n{}",
               format_mat4(*sv.correction, "  "));
  return 0;
}

}  // namespace

int run_info(const InfoArgs& args) {
  if (args.path.empty() == args.scene.empty())
    fail("Usage",
         "info takes a volume file or DICOM folder, or --scene SCENE.yaml (exactly one; see "
         "vpsim info --help)");
  if (!args.scene.empty()) return run_info_scene(args);
  if (!args.overrides.empty())
    fail("BadOption", "-p {}: overrides apply to a scene (info --scene SCENE.yaml)",
         printable(args.overrides.front()));
  LoadOptions opt;
  opt.float_bits = args.float_bits;
  const Volume v = load_volume(args.path, opt);
  fmt::print("{}", describe_volume(v));
  return 0;
}

int run_compare(const CompareArgs& args) {
  // Non-negative (and not NaN): a negative bound would fail or pass every image.
  for (auto [name, v] : {std::pair{"--tolerance", args.tolerance},
                         {"--pixel-threshold", args.pixel_threshold},
                         {"--gain", args.gain}})
    if (!(v >= 0.0) || !std::isfinite(v))
      fail("BadValue", "{} {} must be a finite number >= 0", name, v);
  const Image a = read_exr(args.a);
  const Image b = read_exr(args.b);
  const CompareResult r = compare_images(a, b, args.pixel_threshold);
  fmt::print("{}", format_compare(r));
  std::string err = args.error_image;
  if (err.empty())
    err = (fs::path(args.a).parent_path() / (fs::path(args.a).stem().string() + "-vs-" +
                                             fs::path(args.b).stem().string() + "-error.png"))
              .string();
  // gain 0 = automatic: the largest difference maps to full scale
  const double gain = args.gain > 0.0 ? args.gain : (r.max_abs > 0.0 ? 1.0 / r.max_abs : 1.0);
  write_png(error_image(a, b, gain), err);
  const bool pass = r.max_abs <= args.tolerance;
  fmt::print("error image: {} (gain {:.6g})\n", err, gain);
  fmt::print("max |delta| {:.6g} {} tolerance {:.6g}: {}\n", r.max_abs, pass ? "<=" : ">",
             args.tolerance, pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

}  // namespace vpsim
