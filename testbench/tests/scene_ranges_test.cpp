// Scene values checked on load against their documented ranges (docs/scene.md, Ranges): the
// error names the key, the value and the range; integers are integers; overrides are named
// by the override; sizes whose buffers cannot be allocated are refused up front; input bytes
// are escaped in messages. Inputs are made by the tests.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>

#include "sim/error.h"
#include "sim/printable.h"
#include "testbench/scene/scene_file.h"

using namespace vpsim;
namespace fs = std::filesystem;

namespace {

const std::string kBase = R"(volume: {phantom: {kind: sphere, size: [16, 16, 16]}}
camera: {image: [24, 24]}
classification: {table: {size: 256, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}
)";

struct Refusal {
  std::string code, message;
};

Refusal refusal(const std::string& extra, const std::vector<std::string>& overrides = {},
                const fs::path& base = ".") {
  try {
    parse_scene(kBase + extra, "t.yaml", base, overrides);
  } catch (const Error& e) {
    return {e.code(), e.what()};
  }
  return {"none", ""};
}

// The refusal has `code` and its message holds every one of `parts`.
void expect_refused(const Refusal& r, const std::string& code,
                    const std::vector<std::string>& parts) {
  EXPECT_EQ(r.code, code) << r.message;
  for (const auto& p : parts)
    EXPECT_NE(r.message.find(p), std::string::npos) << p << " in: " << r.message;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("vpsim_scene_ranges_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(SceneRanges, ShadingValuesOutsidePhysicalRanges) {
  expect_refused(refusal("shading: {material: {specular_color: [1e300, 0, 0]}}\n"), "BadValue",
                 {"shading.material.specular_color", "1e+300", "[0, 1]", "colour"});
  expect_refused(refusal("shading: {lights: [{intensity: 1e308}]}\n"), "BadValue",
                 {"shading.lights[0].intensity", "1e+308", "[0, 15]"});
  expect_refused(refusal("shading: {lights: [{intensity: -5}]}\n"), "BadValue",
                 {"shading.lights[0].intensity", "-5", "non-negative"});
  expect_refused(refusal("shading: {material: {specular: 1e308}}\n"), "BadValue",
                 {"shading.material.specular", "1e+308", "[0, 15]"});
  expect_refused(refusal("shading: {material: {exponent: 0.5}}\n"), "BadValue",
                 {"shading.material.exponent", "0.5", "[1, 4096]"});
  expect_refused(refusal("shading: {material: {diffuse: -0.1}}\n"), "BadValue",
                 {"shading.material.diffuse", "-0.1"});
  // In range: accepted.
  EXPECT_NO_THROW(parse_scene(kBase +
                                  "shading: {lights: [{intensity: 15}], material: "
                                  "{specular: 15, exponent: 4096, specular_color: [1, 0, 1]}}\n",
                              "t.yaml", "."));
}

TEST(SceneRanges, BorderValueIsAVoxelWordOfTheVolume) {
  // kBase's volume has 8-bit words: 0..255.
  expect_refused(refusal("border: {value: 256}\n"), "BadValue", {"border.value", "256", "0..255"});
  expect_refused(refusal("border: {value: -1}\n"), "BadValue", {"border.value", "-1"});
  expect_refused(refusal("border: {mode: wrap}\n"), "BadValue", {"border.mode", "wrap"});
  const Scene s = parse_scene(kBase + "border: {mode: edge, value: 255}\n", "t.yaml", ".");
  EXPECT_EQ(s.border.mode, BorderMode::Edge);
  EXPECT_EQ(s.border.value, 255u);
  EXPECT_EQ(parse_scene(kBase, "t.yaml", ".").border.mode, BorderMode::Value);
}

TEST(SceneRanges, CropAndMatrices) {
  expect_refused(refusal("crop: {lo: [-1e300, 0, 0]}\n"), "BadValue", {"crop.lo", "-1e+300"});
  expect_refused(refusal("crop: {hi: [1e300, 15, 15]}\n"), "BadValue", {"crop.hi", "1e+300"});
  EXPECT_NO_THROW(parse_scene(kBase + "crop: {lo: [2, 2, 2], hi: [13, 13, 13]}\n", "t.yaml", "."));
  expect_refused(refusal("", {"camera.model=[[1e-6,0,0,0],[0,1e-6,0,0],[0,0,1e-6,0],[0,0,0,1]]"}),
                 "SingularTransform", {"-p camera.model=", "scales a voxel step"});
  expect_refused(refusal("", {"camera.model=[[1e300,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"}),
                 "BadValue", {"camera.model", "1e+300"});
  EXPECT_NO_THROW(parse_scene(kBase, "t.yaml", ".",
                              {"camera.model=[[2,0,0,0],[0,0.5,0,0],[0,0,1,0],[0,0,0,1]]"}));
}

TEST(SceneRanges, IntegersAreIntegersInTheirRange) {
  expect_refused(refusal("", {"volume.phantom.size=[5.9, 4.2, 6.99]"}), "BadValue",
                 {"volume.phantom.size", "must be an integer", "5.9"});
  // 99999999999 is named as itself, not as a wrapped 32-bit value.
  const Refusal big = refusal("", {"camera.image=[99999999999,1]"});
  expect_refused(big, "BadValue",
                 {"-p camera.image=[99999999999,1]", "99999999999", "outside the range 1..16384"});
  EXPECT_EQ(big.message.find("-2147483648"), std::string::npos) << big.message;
  expect_refused(refusal("", {"camera.image=[1e30,1]"}), "BadValue",
                 {"camera.image", "out of range for a 64-bit integer"});
  expect_refused(refusal("", {"camera.image=[1e400,1]"}), "BadValue",
                 {"camera.image", "1e400 is out of range for a 64-bit integer"});
  expect_refused(refusal("", {"camera.image=[abc,1]"}), "BadValue",
                 {"camera.image", "must be an integer, got 'abc'"});
  expect_refused(refusal("", {"camera.image=[16385,16]"}), "BadValue", {"16385", "1..16384"});
  expect_refused(refusal("", {"volume.phantom.bits=12"}), "BadValue",
                 {"-p volume.phantom.bits=12: 'volume.phantom.bits' = 12", "8 or 16"});
}

TEST(SceneRanges, OverridesAreNamedNotTheFileLine) {
  const Refusal r = refusal("", {"camera.azimuth=abc"});
  expect_refused(r, "BadValue", {"-p camera.azimuth=abc: 'camera.azimuth'", "a number"});
  EXPECT_EQ(r.message.find("line 1"), std::string::npos) << r.message;
  // The same value in the file names the file and line.
  expect_refused(refusal("z_sampling: abc\n"), "BadValue", {"t.yaml: 'z_sampling' (line 4)"});
  expect_refused(refusal("", {"camera.azimuth=1000"}), "BadValue",
                 {"-p camera.azimuth=1000", "1000", "[-360, 360]"});
}

TEST(SceneRanges, SizesThatCannotBeAllocatedAreRefused) {
  // 2^48 voxels: 5.6e14 bytes, more than any host.
  expect_refused(refusal("", {"volume.phantom.size=[65536,65536,65536]"}), "TooLarge",
                 {"volume.phantom.size", "562949953421312 bytes"});
  // 4096^3 (137 GB) and a 16384^2 image (21 GB) wherever the host's limit is below them.
  const double limit = scene_memory_limit();
  if (2.0 * 4096.0 * 4096.0 * 4096.0 > limit)
    expect_refused(refusal("", {"volume.phantom.size=[4096,4096,4096]"}), "TooLarge",
                   {"137438953472 bytes"});
  if (80.0 * 16384.0 * 16384.0 > limit)
    expect_refused(refusal("", {"camera.image=[16384,16384]"}), "TooLarge",
                   {"camera.image", "bytes"});
  EXPECT_GT(limit, 1e8);
}

TEST(SceneRanges, RawValuesAndFilesCheckedUpFront) {
  const fs::path dir = temp_dir("raw");
  {
    std::ofstream f(dir / "v.raw", std::ios::binary);
    for (int i = 0; i < 8; ++i) f.put(static_cast<char>(i * 30));
  }
  const std::string raw = "volume: {raw: {files: [v.raw], dims: [2, 2, 2], type: uint8";
  auto scene = [&](const std::string& extra) {
    std::string t = kBase;
    t.replace(0, t.find('\n') + 1, raw + extra + "}}\n");
    return t;
  };
  auto refuse = [&](const std::string& extra) -> Refusal {
    try {
      parse_scene(scene(extra), "t.yaml", dir);
    } catch (const Error& e) {
      return {e.code(), e.what()};
    }
    return {"none", ""};
  };
  EXPECT_NO_THROW(parse_scene(scene(""), "t.yaml", dir));
  // A 32-bit mask may use all 32 bits; 33 do not fit.
  EXPECT_NO_THROW(parse_scene(scene(", mask: 0xffffffff"), "t.yaml", dir));
  expect_refused(refuse(", mask: 0x100000000"), "BadValue",
                 {"volume.raw.mask", "4294967296", "0..4294967295"});
  // A negative header would overflow the reader's offsets.
  expect_refused(refuse(", header_bytes: -1"), "BadValue",
                 {"volume.raw.header_bytes", "-1", "0.."});
  std::string t = scene("");
  t.replace(t.find("dims: [2, 2, 2]"), 15, "dims: [5.9, 4.2, 6.99]");
  Refusal dims;
  try {
    parse_scene(t, "t.yaml", dir);
  } catch (const Error& e) {
    dims = {e.code(), e.what()};
  }
  expect_refused(dims, "BadValue", {"volume.raw.dims", "must be an integer", "5.9"});
  fs::remove_all(dir);
}

TEST(SceneRanges, RawPatternCountAndFilesCheckedBeforeReading) {
  const fs::path dir = temp_dir("pattern");
  const auto t0 = std::chrono::steady_clock::now();
  auto pattern = [&](const std::string& range) {
    std::string t = kBase;
    t.replace(0, t.find('\n') + 1,
              "volume: {raw: {pattern: 's.{}', " + range + ", dims: [2, 2, 2], type: uint8}}\n");
    try {
      parse_scene(t, "t.yaml", dir);
    } catch (const Error& e) {
      return Refusal{e.code(), e.what()};
    }
    return Refusal{"none", ""};
  };
  expect_refused(pattern("first: 1, last: 2147483647"), "BadValue",
                 {"2147483647 files for 2 z-slices"});
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(secs, 2.0);
  { std::ofstream(dir / "s.1") << "ab"; }
  expect_refused(pattern("first: 1, last: 2"), "FileNotFound", {"s.2", "number 2 of 2"});
  fs::remove_all(dir);
}

TEST(SceneRanges, InputBytesAreEscaped) {
  EXPECT_EQ(printable("a\x01\xff"
                      "b\n"),
            "a\\x01\\xffb\\n");
  EXPECT_EQ(printable("caf\xc3\xa9 \xe2\x88\x92"), "caf\xc3\xa9 \xe2\x88\x92");  // UTF-8 kept
  EXPECT_EQ(printable("\xc3"), "\\xc3");  // truncated sequence
  EXPECT_EQ(printable(std::string(100, 'x'), 10), "xxxxxxxxxx...");
  EXPECT_EQ(printable("a\nb", 80, true), "a\nb");
  const Refusal r = refusal("z_sampling: \"\\x07\\e[31m\"\n");
  EXPECT_EQ(r.code, "BadValue");
  EXPECT_NE(r.message.find("\\x07\\x1b[31m"), std::string::npos) << r.message;
  for (char c : r.message) EXPECT_FALSE(c > 0 && c < 0x20) << int(c) << " in " << r.message;
}

TEST(SceneRanges, MalformedBinaryTextIsEscaped) {
  // yaml-cpp quotes the offending byte (here a NUL, which would also cut the message short).
  std::string text = "name: \"a\\";
  text += '\0';
  text += "b\"\n";
  try {
    parse_scene(text, "t.yaml", ".");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "MalformedFile");
    const std::string m = e.what();
    EXPECT_NE(m.find("\\x00"), std::string::npos) << m;
  }
}
