// OBJ and PLY meshes through Assimp (Debian libassimp-dev), triangles only.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <system_error>

#include "sim/error.h"
#include "testbench/geometry/geometry.h"

namespace vpsim::geometry {
namespace fs = std::filesystem;

namespace {

// Assimp 5.2's PLY reader loops forever on some malformed headers and reads past the end of
// a truncated binary body, and fills a truncated ASCII body with zeros. So a PLY file's layout
// is checked first: the header's grammar, then that the body holds exactly the elements the
// header declares (every list walked by its count). Only then does Assimp read it.
struct PlyProperty {
  int bytes = 0;        // scalar size, or the list's item size
  int count_bytes = 0;  // > 0: a list with a count of this size
};
int ply_type_bytes(const std::string& t) {
  for (auto [name, n] : {std::pair{"char", 1},
                         {"uchar", 1},
                         {"int8", 1},
                         {"uint8", 1},
                         {"short", 2},
                         {"ushort", 2},
                         {"int16", 2},
                         {"uint16", 2},
                         {"int", 4},
                         {"uint", 4},
                         {"int32", 4},
                         {"uint32", 4},
                         {"float", 4},
                         {"float32", 4},
                         {"double", 8},
                         {"float64", 8}})
    if (t == name) return n;
  return 0;
}

void check_ply(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& why) {
    fail("MalformedFile", "mesh file '{}': {} (PLY)", file.string(), why);
  };
  const std::size_t end = text.find("end_header");
  if (text.compare(0, 4, "ply\n") != 0 && text.compare(0, 5, "ply\r\n") != 0)
    bad("the file does not start with 'ply'");
  if (end == std::string::npos || end > (1u << 20)) bad("no 'end_header' line");
  std::size_t body = text.find('\n', end);
  if (body == std::string::npos) bad("nothing after 'end_header'");
  ++body;
  std::istringstream header(text.substr(0, end));
  std::string line, format;
  std::vector<std::pair<uint64_t, std::vector<PlyProperty>>> elements;
  int line_no = 0;
  while (std::getline(header, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    const std::string where = fmt::format("header line {}", line_no);
    if (line_no == 1 || word == "comment" || word == "obj_info") continue;
    if (word == "format") {
      std::string version;
      ls >> format >> version;
      if ((format != "ascii" && format != "binary_little_endian" &&
           format != "binary_big_endian") ||
          version != "1.0")
        bad(where + ": format must be ascii, binary_little_endian or binary_big_endian 1.0");
    } else if (word == "element") {
      std::string name;
      long long n = -1;
      if (!(ls >> name >> n) || n < 0 || n > (1ll << 31)) bad(where + ": 'element NAME COUNT'");
      elements.push_back({uint64_t(n), {}});
    } else if (word == "property") {
      if (elements.empty()) bad(where + ": a property before any element");
      std::string t, a, b;
      ls >> t >> a;
      PlyProperty prop;
      if (t == "list") {
        ls >> b;
        prop.count_bytes = ply_type_bytes(a);
        prop.bytes = ply_type_bytes(b);
        if (prop.count_bytes == 0 || prop.bytes == 0 || (ls >> t, t.empty()))
          bad(where + ": 'property list COUNT_TYPE ITEM_TYPE NAME'");
      } else {
        prop.bytes = ply_type_bytes(t);
        if (prop.bytes == 0 || a.empty()) bad(where + ": 'property TYPE NAME'");
      }
      elements.back().second.push_back(prop);
    } else if (!word.empty()) {
      bad(where + ": unknown header keyword '" + word + "'");
    }
  }
  if (format.empty()) bad("no 'format' line");
  if (format == "ascii") {
    std::istringstream data(text.substr(body));
    std::string tok;
    auto number = [&](const char* what) {
      if (!(data >> tok)) bad(std::string("the body ends before ") + what);
      char* e = nullptr;
      const double v = std::strtod(tok.c_str(), &e);
      if (*e != '\0') bad("'" + tok + "' in the body is not a number");
      return v;
    };
    for (const auto& [count, props] : elements)
      for (uint64_t i = 0; i < count; ++i)
        for (const PlyProperty& p : props) {
          const double n = p.count_bytes ? number("the declared elements") : 1.0;
          if (p.count_bytes && (n < 0 || n != std::floor(n) || n > 1e6)) bad("a bad list count");
          for (long long k = 0; k < (long long)n; ++k) number("the declared elements");
        }
    return;
  }
  const bool little = format == "binary_little_endian";
  std::size_t at = body;
  for (const auto& [count, props] : elements)
    for (uint64_t i = 0; i < count; ++i)
      for (const PlyProperty& p : props) {
        uint64_t n = 1;
        if (p.count_bytes) {
          if (at + p.count_bytes > text.size()) bad("the body ends inside a list count");
          n = 0;
          for (int k = 0; k < p.count_bytes; ++k) {
            const int b = little ? p.count_bytes - 1 - k : k;
            n = (n << 8) | uint8_t(text[at + b]);
          }
          at += p.count_bytes;
        }
        if (n * p.bytes > text.size() - at) bad("the body is shorter than the header declares");
        at += n * p.bytes;
      }
}

}  // namespace

Mesh load_mesh(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    fail("FileNotFound", "mesh file '{}' does not exist or is not a file", file.string());
  const std::string ext = file.extension().string();
  if (ext != ".obj" && ext != ".OBJ" && ext != ".ply" && ext != ".PLY")
    fail("UnsupportedFormat", "mesh file '{}': the mesh formats are OBJ (.obj) and PLY (.ply)",
         file.string());
  if (ext == ".ply" || ext == ".PLY") check_ply(file);
  Assimp::Importer importer;
  // Points and lines are removed, every polygon is split into triangles; no other processing
  // (no vertex welding, no normals: the layers need positions only).
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* s =
      importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_SortByPType |
                                           aiProcess_PreTransformVertices);
  // A file that parses but holds no face at all: Assimp reports it as a failure
  // ("No output meshes"); it is an empty mesh, not a malformed file.
  const std::string why = importer.GetErrorString();
  if (!s && why.find("No output meshes") != std::string::npos)
    fail("EmptyMesh", "mesh file '{}' has no triangles (a mesh needs at least one face)",
         file.string());
  if (!s || (s->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !s->mRootNode)
    fail("MalformedFile", "mesh file '{}': {}", file.string(), why);
  Mesh m;
  m.source = file.string();
  for (unsigned mi = 0; mi < s->mNumMeshes; ++mi) {
    const aiMesh* am = s->mMeshes[mi];
    const uint32_t base = static_cast<uint32_t>(m.vertices.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        fail("NonFiniteValue", "mesh file '{}': vertex {} of mesh {} is ({}, {}, {}), not finite",
             file.string(), v, mi, p.x, p.y, p.z);
      m.vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines (SortByPType removed most)
      std::array<uint32_t, 3> t{};
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= am->mNumVertices)
          fail("MalformedFile", "mesh file '{}': face {} of mesh {} refers to vertex {} of {}",
               file.string(), f, mi, face.mIndices[k], am->mNumVertices);
        t[k] = base + face.mIndices[k];
      }
      m.triangles.push_back(t);
    }
  }
  if (m.triangles.empty())
    fail("EmptyMesh", "mesh file '{}' has no triangles (a mesh needs at least one face)",
         file.string());
  return m;
}

}  // namespace vpsim::geometry
