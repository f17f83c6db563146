// STL (ASCII and binary) and OBJ readers. Hand-written rather than Assimp: two small formats,
// errors that name the line, and no large dependency (docs/operations.md).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"
#include "ariadne/common/scene.h"

namespace ariadne {
namespace {

void checkMesh(const Mesh& m, const std::string& path) {
  if (m.triangles.empty()) throw InputError(path, 0, "mesh has no triangles");
  for (const auto& v : m.vertices)
    if (!v.allFinite()) throw InputError(path, 0, "mesh has a non-finite vertex");
}

Mesh readBinaryStl(const std::string& bytes, const std::string& path, double scale) {
  uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  if (bytes.size() != 84 + 50ull * count)
    throw InputError(path, 0,
                     "binary STL: header says " + std::to_string(count) + " triangles but the file has " +
                         std::to_string(bytes.size()) + " bytes (expected " + std::to_string(84 + 50ull * count) + ")");
  Mesh m;
  m.vertices.reserve(3ull * count);
  m.triangles.reserve(count);
  for (uint32_t t = 0; t < count; ++t) {
    const char* rec = bytes.data() + 84 + 50ull * t + 12;  // skip the normal
    for (int k = 0; k < 3; ++k) {
      float xyz[3];
      std::memcpy(xyz, rec + 12 * k, 12);
      m.vertices.emplace_back(xyz[0] * scale, xyz[1] * scale, xyz[2] * scale);
    }
    int b = static_cast<int>(3 * t);
    m.triangles.push_back({b, b + 1, b + 2});
  }
  return m;
}

Mesh readAsciiStl(const std::string& text, const std::string& path, double scale) {
  Mesh m;
  std::istringstream in(text);
  std::string line;
  int lineNo = 0, inFacet = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    if (word == "vertex") {
      double x, y, z;
      if (!(ls >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        throw InputError(path, lineNo, "ASCII STL: 'vertex' needs three finite numbers");
      m.vertices.emplace_back(x * scale, y * scale, z * scale);
      ++inFacet;
    } else if (word == "endloop") {
      if (inFacet != 3) throw InputError(path, lineNo, "ASCII STL: a facet loop must have exactly 3 vertices");
      int b = static_cast<int>(m.vertices.size()) - 3;
      m.triangles.push_back({b, b + 1, b + 2});
      inFacet = 0;
    } else if (word != "solid" && word != "facet" && word != "outer" && word != "endfacet" && word != "endsolid") {
      throw InputError(path, lineNo, "ASCII STL: unexpected '" + word + "'");
    }
  }
  return m;
}

Mesh readObj(const std::string& text, const std::string& path, double scale) {
  Mesh m;
  std::istringstream in(text);
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word) || word[0] == '#') continue;
    if (word == "v") {
      double x, y, z;
      if (!(ls >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        throw InputError(path, lineNo, "OBJ: 'v' needs three finite numbers");
      m.vertices.emplace_back(x * scale, y * scale, z * scale);
    } else if (word == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ls >> tok) {
        // "i", "i/t", "i//n", "i/t/n"; negative indices count from the end.
        long v = 0;
        try {
          size_t used = 0;
          v = std::stol(tok, &used);
          if (used < tok.size() && tok[used] != '/') throw std::invalid_argument(tok);
        } catch (const std::exception&) {
          throw InputError(path, lineNo, "OBJ: bad face index '" + tok + "'");
        }
        long n = static_cast<long>(m.vertices.size());
        long i = v > 0 ? v - 1 : n + v;
        if (v == 0 || i < 0 || i >= n)
          throw InputError(path, lineNo, "OBJ: face index " + tok + " refers to no vertex defined so far");
        idx.push_back(static_cast<int>(i));
      }
      if (idx.size() < 3) throw InputError(path, lineNo, "OBJ: a face needs at least 3 vertices");
      for (size_t k = 1; k + 1 < idx.size(); ++k) m.triangles.push_back({idx[0], idx[k], idx[k + 1]});
    }
    // vt, vn, g, o, s, usemtl, mtllib carry nothing collision needs.
  }
  return m;
}

}  // namespace

Mesh loadMesh(const std::string& path, double scale) {
  const std::string bytes = readInputFile(path, kMaxMeshBytes, "mesh");
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  Mesh m;
  if (ext == ".obj") {
    m = readObj(bytes, path, scale);
  } else if (ext == ".stl") {
    // Binary STL may also start with "solid"; the size rule decides.
    bool binary = bytes.size() >= 84;
    if (binary) {
      uint32_t count = 0;
      std::memcpy(&count, bytes.data() + 80, 4);
      binary = bytes.size() == 84 + 50ull * count;
    }
    const bool solid = bytes.compare(0, 5, "solid") == 0;
    // Not ASCII but the wrong size for binary: the binary reader reports the size mismatch.
    if (binary || (!solid && bytes.size() >= 84)) m = readBinaryStl(bytes, path, scale);
    else if (solid) m = readAsciiStl(bytes, path, scale);
    else throw InputError(path, 0, "STL: file too short to be binary and does not start with 'solid'");
  } else {
    throw InputError(path, 0, "unknown mesh format (expected .stl or .obj)");
  }
  checkMesh(m, path);
  return m;
}

}  // namespace ariadne
