// Scene files (YAML; schema in docs/scene.md) and the embedded default scene.
//
// Every key is read or refused: an unknown or unread key is an error naming the key, the file
// and the line. Relative paths are looked up from the working directory first, then from the
// scene file's folder and each of its parents (so a scene under testbench/regress/<case>/
// can name ../shared/data/... relative to the project root).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/scene.h"

namespace vpsim {

// Loads a scene file; `overrides` are "key.path=value" assignments applied before parsing.
Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// Parses scene text; `source` names it in messages, `base_dir` anchors relative paths.
Scene parse_scene(const std::string& yaml_text, const std::string& source,
                  const std::filesystem::path& base_dir,
                  const std::vector<std::string>& overrides = {});

// Parses scene text that has no `volume` section over a volume the caller made (the host API,
// docs/host-api.md): every other section is read and checked as in parse_scene, against this
// volume. A `volume` section in the text is ConflictingKeys.
Scene parse_scene_over(const std::string& yaml_text, const std::string& source,
                       const std::filesystem::path& base_dir, std::shared_ptr<const Volume> volume);

// A scene's volume without the rest of the scene (`vpsim info --scene`): the `volume:` section
// whatever its source (file, raw, phantom), the fields read from its voxels (`fields:`, or
// the default field), and the scene's own correction matrix when it gives one. Only those
// sections are read, with the same checks as load_scene; overrides apply as there.
struct SceneVolume {
  std::shared_ptr<Volume> volume;
  std::string source_key;  // "file", "raw" or "phantom"
  std::vector<Field> fields;
  bool fields_given = false;        // false: the default field
  std::optional<dmat4> correction;  // set when the scene replaces the volume's correction
};
SceneVolume load_scene_volume(const std::filesystem::path& file,
                              const std::vector<std::string>& overrides = {});
SceneVolume parse_scene_volume(const std::string& yaml_text, const std::string& source,
                               const std::filesystem::path& base_dir,
                               const std::vector<std::string>& overrides = {});
// "0: bits 0..11 (12 bits), unsigned_fraction; 1: ..."
std::string describe_fields(const std::vector<Field>& fields);

// ---- depth buffers and colour layers (docs/scene.md, "Depth buffers") ----------------------
// The conversions a scene file's layer files go through, shared with the host API's render
// buffers (docs/host-api.md), so both paths give the same codes from the same values.

// Per-pixel depth D in [0, 1] (the viewport depth range; pixel i at (i % width, i / width))
// as 24-bit depth codes round(D·(2^24 − 1)), rounded half to even (std::nearbyint in the
// default rounding mode) from the double of the value. A NaN or a value outside [0, 1] is
// ValueOutOfRange "`what`: depth D at pixel (x, y) is outside [0, 1] ...".
std::vector<uint32_t> depth_codes_of(const std::vector<double>& depth, int width,
                                     const std::string& what);
// A colour layer's R, G, B, A per pixel, each in [0, 1] (ValueOutOfRange naming `what`, the
// channel and the pixel otherwise); returned as given.
const std::vector<double>& checked_colour_layer(const std::vector<double>& rgba, int width,
                                                const std::string& what);
// What a scene's depth settings need of the rest of it: colour layers and 'termination'
// writes need blend mode front_to_back (DepthNeedsFrontToBack naming `where`).
void check_depth_needs(const Scene& s, const std::string& where);

// The text of the embedded default scene (a procedural phantom; no files needed).
const std::string& default_scene_text();
// Bytes a scene's volume (16-bit words) and its two output images (40 B per pixel each) take;
// the tiers' own buffers come on top (vpsim render adds them). docs/scene.md, Ranges.
double scene_memory_estimate(double voxels, double pixels);
// Bytes a render may take: half the host's physical memory, or what set_scene_memory_limit()
// (the CLI's --max-memory) set. docs/scene.md, Ranges.
double scene_memory_limit();
// Sets the limit (bytes > 0); 0 restores the default. Throws BadValue otherwise.
void set_scene_memory_limit(double bytes);
// "512M", "4G", "1.5T", "1000000" (bytes; K, M, G, T are powers of 1024) as bytes; BadValue
// naming `what` when it is not a positive size.
double parse_memory_size(const std::string& text, const std::string& what);
Scene default_scene(const std::vector<std::string>& overrides = {});

// Human-readable one-paragraph summary of a scene.
std::string describe_scene(const Scene& s);

std::string to_string(BlendMode m);
// LastBlend names as the scene file spells them (docs/scene.md, "Last blend"), in enum order.
std::string to_string(LastBlend m);
const std::vector<std::string>& last_blend_names();
// A light direction normalised as the reader does: a vector already of unit length to
// rounding (|d.d - 1| <= 4 epsilon) is kept as it is, so a normalised direction written out
// reads back unchanged; any other is glm::normalize(d).
dvec3 unit_direction(const dvec3& d);
// The scene-file name of a combining opcode ("a_plus_b", "mul2_a_1b"; docs/scene.md).
std::string combine_op_name(CombineOp op);

}  // namespace vpsim
