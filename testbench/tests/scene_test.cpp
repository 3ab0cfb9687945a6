// Scene files: strict keys, helpers, tables, phantoms, overrides.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include <fmt/format.h>

#include "sim/error.h"
#include "test_support.h"
#include "testbench/scene/camera.h"
#include "testbench/scene/phantom.h"
#include "testbench/scene/scene_file.h"
#include "testbench/scene/transfer_function.h"

using namespace vpsim;

namespace {

const char* kMinimal = R"(name: t
volume:
  phantom: {kind: sphere, size: [16, 16, 16]}
camera:
  image: [32, 24]
classification:
  table:
    size: 256
    points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]
)";

// kMinimal with the camera section last, so that lines appended to it are camera keys
// (line 10 on).
const char* kCameraLast = R"(name: t
volume:
  phantom: {kind: sphere, size: [16, 16, 16]}
classification:
  table:
    size: 256
    points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]
camera:
  image: [32, 24]
)";

std::string error_code(const std::function<void()>& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.code();
  }
  return "none";
}

}  // namespace

TEST(Scene, MinimalSceneHasDocumentedDefaults) {
  const Scene s = parse_scene(kMinimal, "t.yaml", ".");
  EXPECT_EQ(s.volume->dims, (std::array<int, 3>{16, 16, 16}));
  EXPECT_EQ(s.camera.width, 32);
  EXPECT_EQ(s.camera.height, 24);
  EXPECT_EQ(s.blend.mode, BlendMode::FrontToBack);
  EXPECT_FALSE(s.shading.enabled);
  EXPECT_TRUE(s.opacity_correction.enabled);
  EXPECT_EQ(s.z_sampling, 1.0);
  EXPECT_EQ(s.classification.table.size(), 256);
  ASSERT_EQ(s.fields.size(), 1u);
  EXPECT_EQ(s.fields[0].bits, 8);
  EXPECT_EQ(s.hash.size(), 16u);
}

TEST(Scene, UnknownKeyIsNamedWithItsLine) {
  std::string text = kMinimal;
  text += "blend: {mode: mip, colour: red}\n";
  std::string msg;
  EXPECT_EQ(error_code([&] { parse_scene(text, "t.yaml", "."); }, &msg), "UnknownKey");
  EXPECT_NE(msg.find("blend.colour"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 10"), std::string::npos) << msg;
  EXPECT_NE(msg.find("t.yaml"), std::string::npos) << msg;
}

TEST(Scene, TopLevelTypoIsRefused) {
  std::string msg;
  EXPECT_EQ(
      error_code([&] { parse_scene(std::string(kMinimal) + "z_smapling: 2\n", "t.yaml", "."); },
                 &msg),
      "UnknownKey");
  EXPECT_NE(msg.find("z_smapling"), std::string::npos);
}

TEST(Scene, BadValuesAreNamed) {
  EXPECT_EQ(error_code([&] { parse_scene(std::string(kMinimal) + "z_sampling: 9\n", "t", "."); }),
            "BadSamplingFactor");
  EXPECT_EQ(error_code([&] { parse_scene(std::string(kMinimal) + "z_sampling: abc\n", "t", "."); }),
            "BadValue");
  EXPECT_EQ(error_code(
                [&] { parse_scene(std::string(kMinimal) + "blend: {mode: maximum}\n", "t", "."); }),
            "BadValue");
  EXPECT_EQ(error_code([&] {
              parse_scene(
                  std::string(kMinimal) +
                      "blend: {mode: back_to_front}\nearly_ray_termination: {threshold: 0.9}\n",
                  "t", ".");
            }),
            "ErtNeedsFrontToBack");
  EXPECT_EQ(error_code([&] { parse_scene("volume: [1, 2\n", "t", "."); }), "MalformedFile");
  EXPECT_EQ(error_code([&] { parse_scene("", "t", "."); }), "MalformedFile");
  EXPECT_EQ(error_code([&] { load_scene("no/such/scene.yaml"); }), "MissingFile");
  // A field wider than the 8-bit voxel word cannot exist.
  EXPECT_EQ(
      error_code([&] { parse_scene(std::string(kMinimal) + "fields: [{bits: 12}]\n", "t", "."); }),
      "BadValue");
  // NaN in a given matrix.
  EXPECT_EQ(error_code([&] {
              parse_scene(std::string(kMinimal) +
                              "correction: [[.nan,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n",
                          "t", ".");
            }),
            "BadValue");
}

TEST(Scene, OverridesApplyBeforeParsingAndTyposStillFail) {
  Scene s = parse_scene(kMinimal, "t", ".", {"camera.image=[64, 48]", "blend.mode=mip"});
  EXPECT_EQ(s.camera.width, 64);
  EXPECT_EQ(s.blend.mode, BlendMode::Mip);
  EXPECT_EQ(error_code([&] { parse_scene(kMinimal, "t", ".", {"camera.imgae=[64, 48]"}); }),
            "UnknownKey");
  EXPECT_EQ(error_code([&] { parse_scene(kMinimal, "t", ".", {"noequals"}); }), "BadOverride");
  // The hash follows the text after overrides.
  EXPECT_NE(parse_scene(kMinimal, "t", ".").hash, s.hash);
}

// --- Keys an override created are named by the override, not by a line -------------------
// yaml-cpp gives nodes an override made no line (-1); a message printing "line {}" of such a
// node said "line 0". Each case: the code, the override named, and no "line 0".
TEST(Scene, KeysAnOverrideCreatedAreNamedByTheOverride) {
  struct Case {
    std::string text;
    std::vector<std::string> overrides;
    const char* code;
    std::string named;  // expected at the start of the message
  };
  const std::string no_volume = "camera: {image: [8, 8]}\n";
  const std::string look_at = std::string(kCameraLast) + "  look_at: {eye: [0, 0, 40]}\n";
  const Case cases[] = {
      // look_at created beside the file's orbit helper
      {std::string(kCameraLast) + "  azimuth: 10\n",
       {"camera.look_at.center=[0,0,0]"},
       "ConflictingKeys",
       "-p camera.look_at.center=[0,0,0]: 'camera.look_at': use either"},
      // the orbit helper created beside the file's look_at
      {look_at, {"camera.azimuth=10"}, "ConflictingKeys", "-p camera.azimuth=10: 'camera.azimuth'"},
      {std::string(kMinimal),
       {"camera.azimuth=10", "camera.view=[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"},
       "ConflictingKeys",
       "-p camera.view=[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]: 'camera.view'"},
      // a second volume source created under volume
      {kMinimal,
       {"volume.raw.dims=[4,4,4]"},
       "BadValue",
       "-p volume.raw.dims=[4,4,4]: 'volume' needs exactly one of file, raw, phantom"},
      // a section created by an override, without its required keys
      {no_volume,
       {"volume.raw.type=uint8"},
       "MissingKey",
       "-p volume.raw.type=uint8: 'volume.raw' has no required key 'volume.raw.dims'"},
      // an unknown key two levels below the override's first new section
      {kMinimal,
       {"camera.lookat.eye=[0,0,1]"},
       "UnknownKey",
       "-p camera.lookat.eye=[0,0,1]: 'camera.lookat'"},
      // lists replaced by an override
      {kMinimal, {"fields=[]"}, "BadValue", "-p fields=[]: 'fields' must list 1 to 4 fields"},
      {kMinimal,
       {"classification.tables=5"},
       "BadValue",
       "-p classification.tables=5: 'classification.tables' must list 1 to 3"},
      {kMinimal,
       {"classification.table.points=[]"},
       "BadValue",
       "-p classification.table.points=[]: 'classification.table.points' must be a list"},
      // a volume section an override created with no source
      {no_volume,
       {"volume.float_bits=8"},
       "BadValue",
       "-p volume.float_bits=8: 'volume' needs exactly one of file, raw, phantom (it has none)"},
  };
  for (const Case& c : cases) {
    std::string msg;
    EXPECT_EQ(error_code([&] { parse_scene(c.text, "t.yaml", ".", c.overrides); }, &msg), c.code)
        << c.overrides.front() << ": " << msg;
    EXPECT_EQ(msg.rfind(c.named, 0), 0u) << "expected '" << c.named << "' at the start of: " << msg;
    EXPECT_EQ(msg.find("line 0"), std::string::npos) << msg;
  }
}

TEST(Scene, KeysFromTheFileKeepTheirLineBesideOverrides) {
  // The same conflicts written in the file are named by file and line; an override of an
  // unrelated key changes nothing in that.
  const std::string text =
      std::string(kCameraLast) + "  azimuth: 10\n  look_at: {eye: [0, 0, 40]}\n";
  std::string msg;
  EXPECT_EQ(error_code([&] { parse_scene(text, "t.yaml", ".", {"blend.mode=mip"}); }, &msg),
            "ConflictingKeys");
  EXPECT_EQ(msg.rfind("t.yaml: 'camera.look_at' (line 11): use either", 0), 0u) << msg;
  // An override below a key the file has (look_at.center under the file's look_at) leaves
  // the key's line: the key is in the file.
  EXPECT_EQ(error_code([&] { parse_scene(text, "t.yaml", ".", {"camera.look_at.center=[0,0,0]"}); },
                       &msg),
            "ConflictingKeys");
  EXPECT_EQ(msg.rfind("t.yaml: 'camera.look_at' (line 11)", 0), 0u) << msg;
  EXPECT_EQ(error_code(
                [&] {
                  parse_scene(std::string(kMinimal) + "volume2: 1\n", "t.yaml", ".",
                              {"camera.zoom=2"});
                },
                &msg),
            "UnknownKey");
  EXPECT_NE(msg.find("t.yaml: 'volume2' (line 10)"), std::string::npos) << msg;
  EXPECT_EQ(error_code([&] { parse_scene("camera: {image: [8, 8]}\n", "t.yaml", "."); }, &msg),
            "MissingKey");
  EXPECT_NE(msg.find("the scene has no 'volume' section"), std::string::npos) << msg;
}

// --- A scene's volume on its own (vpsim info --scene) --------------------------------------
TEST(Scene, SceneVolumeDescribesRawPhantomAndFields) {
  const auto dir = std::filesystem::temp_directory_path() / "vpsim_scene_volume_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream raw(dir / "v.raw", std::ios::binary);
    const unsigned char bytes[] = {0, 1, 2, 3, 4, 5, 6, 200, 7, 8, 9, 10, 11, 12, 13, 14};
    raw.write(reinterpret_cast<const char*>(bytes), sizeof bytes);
  }
  const std::string raw_scene = R"(volume:
  raw: {files: [v.raw], dims: [2, 2, 2], type: uint16, endian: big, spacing: [0.5, 0.5, 2]}
fields: [{position: 4, bits: 8, format: unsigned_integer}]
correction: [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]
camera: {image: [8, 8], unread_by_info: 1}
)";
  const SceneVolume r = parse_scene_volume(raw_scene, "r.yaml", dir);
  EXPECT_EQ(r.source_key, "raw");
  EXPECT_EQ(r.volume->dims, (std::array<int, 3>{2, 2, 2}));
  EXPECT_EQ(r.volume->native_type, "uint16");
  EXPECT_DOUBLE_EQ(r.volume->native_min, 0x0001);  // big-endian words 0x0001 ...
  EXPECT_DOUBLE_EQ(r.volume->native_max, 0x0d0e);  // ... 0x0d0e
  EXPECT_DOUBLE_EQ(r.volume->spacing.z, 2.0);
  ASSERT_EQ(r.fields.size(), 1u);
  EXPECT_TRUE(r.fields_given);
  EXPECT_EQ(describe_fields(r.fields), "0: bits 4..11 (8 bits), unsigned_integer");
  ASSERT_TRUE(r.correction.has_value());
  EXPECT_EQ((*r.correction)[0][0], 2.0);
  // A phantom, the default field; overrides apply; a typo under volume is refused.
  const SceneVolume p =
      parse_scene_volume(kMinimal, "t.yaml", ".", {"volume.phantom.size=[8,6,4]"});
  EXPECT_EQ(p.source_key, "phantom");
  EXPECT_EQ(p.volume->dims, (std::array<int, 3>{8, 6, 4}));
  EXPECT_FALSE(p.fields_given);
  EXPECT_FALSE(p.correction.has_value());
  EXPECT_EQ(describe_fields(p.fields), "0: bits 0..7 (8 bits), unsigned_fraction");
  EXPECT_EQ(
      error_code([&] { parse_scene_volume(kMinimal, "t.yaml", ".", {"volume.phantom.sise=3"}); }),
      "UnknownKey");
  EXPECT_EQ(error_code([&] { parse_scene_volume("camera: {image: [8, 8]}\n", "t.yaml", "."); }),
            "MissingKey");
  EXPECT_EQ(error_code([&] { load_scene_volume(dir / "no_such_scene.yaml"); }), "MissingFile");
  // A scene named without a folder has an empty base directory: a missing file is still
  // FileNotFound (fs::absolute("") threw a std::filesystem_error before).
  EXPECT_EQ(error_code([&] {
              parse_scene_volume(
                  "volume: {raw: {pattern: 'none.{}', first: 1, last: 1, dims: [4, 4, 4], "
                  "type: uint8}}\n",
                  "t.yaml", "");
            }),
            "FileNotFound");
  std::filesystem::remove_all(dir);
}

TEST(Scene, ViewportPutsPixelCentresOnIntegers) {
  const dmat4 vp = viewport_matrix(8, 4, 0.0, 1.0);
  // NDC -1 is the left edge of pixel 0 (x_i = -0.5); NDC +1 the right edge of pixel 7.
  EXPECT_DOUBLE_EQ((vp * dvec4(-1, -1, -1, 1)).x, -0.5);
  EXPECT_DOUBLE_EQ((vp * dvec4(1, 1, 1, 1)).x, 7.5);
  EXPECT_DOUBLE_EQ((vp * dvec4(1, 1, 1, 1)).y, 3.5);
  EXPECT_DOUBLE_EQ((vp * dvec4(0, 0, -1, 1)).z, 0.0);
  EXPECT_DOUBLE_EQ((vp * dvec4(0, 0, 1, 1)).z, 1.0);
}

TEST(Scene, OrbitCameraFramesTheBoundingSphere) {
  // 16^3 unit-spacing volume: centre (7.5,7.5,7.5), radius sqrt(3)*7.5. With zoom 1 the
  // smaller image side spans the sphere's diameter, so the centre lands on the image centre
  // and a point at distance r to the right lands on the right image edge.
  const Scene s = parse_scene(std::string(kMinimal) + "", "t", ".", {"camera.azimuth=30"});
  const dmat4 t = s.voxel_to_image();
  const dvec4 c = t * dvec4(7.5, 7.5, 7.5, 1.0);
  EXPECT_NEAR(c.x, (32 - 1) / 2.0, 1e-12);
  EXPECT_NEAR(c.y, (24 - 1) / 2.0, 1e-12);
  EXPECT_NEAR(c.z, 0.5, 1e-12);
}

TEST(TransferFunction, SamplesControlPointsIntoVliFormat) {
  const ClassTable t = build_table({{0.0, 0, 0, 0, 0}, {1.0, 1, 0.5, 0.25, 1}}, 256);
  ASSERT_EQ(t.size(), 256);
  EXPECT_EQ(t.entries[0].a, 0);
  EXPECT_EQ(t.entries[255].r, 255);
  EXPECT_EQ(t.entries[255].a, 4095);
  // entry 51 samples x = 51/255 = 0.2: r = round(255*0.2) = 51, g =
  // round(127.5*0.2)=round(25.5)=26, a = round(4095*0.2) = 819
  EXPECT_EQ(t.entries[51].r, 51);
  EXPECT_EQ(t.entries[51].g, 26);
  EXPECT_EQ(t.entries[51].a, 819);
  EXPECT_THROW(build_table({{0.5, 0, 0, 0, 0}, {0.2, 0, 0, 0, 0}}, 256), Error);
  EXPECT_THROW(build_table({{0.0, 0, 0, 0, 2.0}}, 256), Error);
  EXPECT_THROW(build_table({{0.0, 0, 0, 0, 0}}, 1000), Error);
}

TEST(TransferFunction, TableFileIsStrict) {
  const auto dir = std::filesystem::temp_directory_path() / "vpsim_tf_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "good.txt");
    f << "# r g b a\n";
    for (int i = 0; i < 256; ++i) f << i << " 0 0 " << i * 16 << "\n";
  }
  EXPECT_EQ(read_table_file(dir / "good.txt").entries[255].a, 255 * 16);
  {
    std::ofstream f(dir / "short.txt");
    f << "1 2 3 4\n";
  }
  EXPECT_EQ(error_code([&] { read_table_file(dir / "short.txt"); }), "MalformedFile");
  {
    std::ofstream f(dir / "range.txt");
    for (int i = 0; i < 256; ++i) f << "0 0 0 5000\n";
  }
  EXPECT_EQ(error_code([&] { read_table_file(dir / "range.txt"); }), "MalformedFile");
}

TEST(Phantom, SheppLoganHasItsDocumentedStructure) {
  const Volume v = make_phantom({"shepp-logan", {64, 64, 64}, 8, {1, 1, 1}, 0.8});
  // Centre of the head (0,0,0): inside ellipsoids 1 and 2 only -> 1.0 - 0.8 = 0.2 -> code 51.
  EXPECT_EQ(v.at(32, 32, 32), 51);  // voxel 32 is at +0.016, still inside only 1 and 2
  // Corner: outside everything.
  EXPECT_EQ(v.at(0, 0, 0), 0);
  EXPECT_NO_THROW(v.validate());
  EXPECT_THROW(make_phantom({"nonsense", {8, 8, 8}, 8, {1, 1, 1}, 0.8}), Error);
  EXPECT_THROW(make_phantom({"sphere", {0, 8, 8}, 8, {1, 1, 1}, 0.8}), Error);
}

TEST(Scene, DefaultSceneParses) {
  const Scene s = default_scene();
  EXPECT_EQ(s.volume->dims, (std::array<int, 3>{128, 128, 128}));
  EXPECT_TRUE(s.shading.enabled);
  EXPECT_EQ(s.classification.table.size(), 4096);
}

TEST(Scene, RegressionScenesAllParse) {
  const auto root = vpsim::test::source_root() / "testbench" / "regress";
  VPSIM_REQUIRE_DATA(vpsim::test::data_dir());
  int n = 0;
  for (const auto& d : std::filesystem::directory_iterator(root)) {
    const auto f = d.path() / "scene.yaml";
    if (!std::filesystem::exists(f)) continue;
    SCOPED_TRACE(f.string());
    EXPECT_NO_THROW(load_scene(f));
    ++n;
  }
  EXPECT_GT(n, 0);
}

namespace {
double max_abs_diff(const dmat4& a, const dmat4& b) {
  double m = 0.0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m = std::max(m, std::abs(a[c][r] - b[c][r]));
  return m;
}
}  // namespace

TEST(Scene, LookAtFromFrontEqualsOrbitAtZero) {
  // A look-at from the +z side of the volume centre at distance d, up = y, frames the same
  // sphere as the orbit view with all angles 0: the two voxel->image maps are equal up to
  // rounding (entries are O(10); double rounding leaves ~1e-13).
  const Scene orbit = parse_scene(kMinimal, "t", ".", {"camera.azimuth=0"});
  const Scene look = parse_scene(kMinimal, "t", ".",
                                 {"camera.look_at={eye: [7.5, 7.5, 50], center: [7.5, 7.5, 7.5]}"});
  EXPECT_LT(max_abs_diff(orbit.voxel_to_image(), look.voxel_to_image()), 1e-12);
}

TEST(Scene, ExplicitMatricesOverrideHelpers) {
  const Scene orbit = parse_scene(kMinimal, "t", ".", {"camera.azimuth=0"});
  auto rows = [](const dmat4& m) {
    std::string s = "[";
    for (int r = 0; r < 4; ++r) {
      s += r ? ", [" : "[";
      for (int c = 0; c < 4; ++c) s += fmt::format("{}{:.17g}", c ? ", " : "", m[c][r]);
      s += "]";
    }
    return s + "]";
  };
  const Scene given = parse_scene(kMinimal, "t", ".",
                                  {"camera.model=" + rows(orbit.camera.model),
                                   "camera.projection=" + rows(orbit.camera.projection)});
  EXPECT_EQ(max_abs_diff(orbit.voxel_to_image(), given.voxel_to_image()), 0.0);
  // orbit helpers and a model matrix together are a conflict, not a silent choice
  EXPECT_EQ(error_code([&] {
              parse_scene(kMinimal, "t", ".",
                          {"camera.azimuth=10", "camera.model=" + rows(orbit.camera.model)});
            }),
            "ConflictingKeys");
}

// --- Value coding of signed data (docs/volumes.md, "Value coding") --------------------------
TEST(Scene, SignedDataIsCodedFromItsMinimumAndTheSceneCanRecodeIt) {
  const auto dir = std::filesystem::temp_directory_path() / "vpsim_scene_coding_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream raw(dir / "ct.raw", std::ios::binary);
    const int16_t hu[8] = {-1024, -1000, 0, 40, 300, 1000, 2000, 3071};  // little-endian host
    raw.write(reinterpret_cast<const char*>(hu), sizeof hu);
  }
  const std::string base = R"(volume:
  raw: {files: [ct.raw], dims: [2, 2, 2], type: int16}
camera: {image: [8, 8]}
classification: {table: {size: 4096, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}
)";
  const Scene s = parse_scene(base, "c.yaml", dir);
  EXPECT_EQ(s.volume->value_bits, 12);  // 0 .. 4095
  EXPECT_EQ(s.volume->words[0], 0);
  EXPECT_EQ(s.volume->words[7], 4095);
  EXPECT_DOUBLE_EQ(s.volume->mapping.offset, -1024.0);
  ASSERT_EQ(s.fields.size(), 1u);
  EXPECT_EQ(s.fields[0].bits, 12);  // the default field: one HU per entry of the 4096 table
  EXPECT_NE(describe_scene(s).find("field 0: bits 0..11 of the 16-bit word (12 bits, classified)"),
            std::string::npos)
      << describe_scene(s);

  const Scene old = parse_scene(base, "c.yaml", dir, {"volume.code_offset=-32768"});
  EXPECT_EQ(old.volume->value_bits, 16);
  EXPECT_EQ(old.volume->words[0], 32768 - 1024);
  EXPECT_EQ(old.volume->words[7], 32768 + 3071);
  EXPECT_DOUBLE_EQ(old.volume->mapping.to_native(old.volume->words[3]), 40.0);
  EXPECT_EQ(old.volume->mapping.description, "code = value + 32768 (int16, volume.code_offset)");

  auto refusal = [&](const std::vector<std::string>& o) {
    try {
      parse_scene(base, "c.yaml", dir, o);
    } catch (const Error& e) {
      return std::string(e.code()) + ": " + e.what();
    }
    return std::string("accepted");
  };
  // Codes below 0: the offset is above the smallest value.
  const std::string r0 = refusal({"volume.code_offset=0"});
  EXPECT_EQ(r0.rfind("ValueOutOfRange", 0), 0u) << r0;
  EXPECT_NE(r0.find("-p volume.code_offset=0"), std::string::npos) << r0;
  // An 8-bit field cannot hold codes up to 4095: values 256 apart would share entries.
  const std::string a = refusal({"fields=[{position: 0, bits: 8}]"});
  EXPECT_EQ(a.rfind("FieldAliases", 0), 0u) << a;
  EXPECT_NE(a.find("bits: 12"), std::string::npos) << a;
  EXPECT_EQ(refusal({"fields=[{position: 0, bits: 12}]"}), "accepted");
  EXPECT_EQ(refusal({"fields=[{position: 0, bits: 8}, {position: 8, bits: 8}]"}), "accepted");
}
