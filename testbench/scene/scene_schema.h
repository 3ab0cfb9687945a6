// The keys of a scene file (docs/scene.md) as a table for `vpsim describe`: name, unit,
// default, range and description. The reader (scene_file.cpp) checks each value; this table
// documents it. describe_test checks that every key of docs/scene.md's complete example and
// range table is listed here, so the two cannot drift apart.
#pragma once

#include <string>
#include <vector>

namespace vpsim {

struct SceneKey {
  const char* name;          // dotted path; "[]" marks a list element (fields[].bits)
  const char* unit;          // "" for dimensionless
  const char* default_text;  // "" when required or absent by default
  const char* range;         // as in docs/scene.md "Ranges", or the choices "a | b"
  const char* description;
};

const std::vector<SceneKey>& scene_keys();

}  // namespace vpsim
