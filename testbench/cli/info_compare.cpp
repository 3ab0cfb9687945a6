// `vpsim info` and `vpsim compare`.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <utility>

#include "sim/error.h"
#include "testbench/cli/commands.h"
#include "testbench/image_io/image_io.h"
#include "testbench/volume_io/volume_io.h"

namespace vpsim {
namespace fs = std::filesystem;

int run_info(const InfoArgs& args) {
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
