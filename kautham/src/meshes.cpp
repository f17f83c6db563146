// Model files by extension: Open Inventor through Coin3D, STL and OBJ through Ariadne's reader
// (its errors name the line), the rest through assimp. Setup only; each file is read once and
// bounded (input_file.h) before a library parses it from memory.
#include <Inventor/SbLinear.h>
#include <Inventor/SoDB.h>
#include <Inventor/SoInput.h>
#include <Inventor/SoPrimitiveVertex.h>
#include <Inventor/actions/SoCallbackAction.h>
#include <Inventor/errors/SoReadError.h>
#include <Inventor/nodes/SoSeparator.h>
#include <Inventor/nodes/SoShape.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <cctype>
#include <filesystem>
#include <mutex>
#include <regex>

#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"
#include "ariadne/kautham/problem.h"

namespace ariadne::kautham {
namespace {

// Coin3D keeps global state (its database, the read-error handler): one file at a time.
std::mutex& coinMutex() {
  static std::mutex m;
  return m;
}

struct Triangles {
  Mesh mesh;
  Eigen::Vector3d scale;
};

void addVertex(Triangles& t, SoCallbackAction* action, const SoPrimitiveVertex* v) {
  SbVec3f world;
  action->getModelMatrix().multVecMatrix(v->getPoint(), world);
  t.mesh.vertices.emplace_back(world[0] * t.scale.x(), world[1] * t.scale.y(), world[2] * t.scale.z());
}

void onTriangle(void* data, SoCallbackAction* action, const SoPrimitiveVertex* a, const SoPrimitiveVertex* b,
                const SoPrimitiveVertex* c) {
  auto& t = *static_cast<Triangles*>(data);
  const int first = static_cast<int>(t.mesh.vertices.size());
  for (const auto* v : {a, b, c}) addVertex(t, action, v);
  t.mesh.triangles.push_back({first, first + 1, first + 2});
}

void onReadError(const SoError* error, void* data) {
  *static_cast<std::string*>(data) = error->getDebugString().getString();
}

// Whether an ASCII Inventor or VRML 1.0 text names another file to read: Coin3D would open a
// File node's file (or a texture's) itself, unbounded and wherever it points.
bool namesAnotherFile(const std::string& bytes) {
  static const std::regex include(R"((^|[^A-Za-z0-9_])(File|Texture2|WWWInline)\s*\{)");
  return std::regex_search(bytes, include);
}

Mesh readInventor(const std::string& bytes, const std::string& path, const Eigen::Vector3d& scale) {
  if (bytes.rfind("#Inventor V2.1 binary", 0) == 0)
    throw InputError(path, 0, "binary Open Inventor is not read; save the model as ASCII (#Inventor V2.1 ascii)");
  if (namesAnotherFile(bytes))
    throw InputError(path, 0,
                     "the model includes another file (a File, Texture2 or WWWInline node): give the "
                     "geometry itself, so that only the files the problem names are read");
  std::lock_guard<std::mutex> lock(coinMutex());
  static const bool initialised = (SoDB::init(), true);
  (void)initialised;
  std::string readError;
  SoReadError::setHandlerCallback(onReadError, &readError);
  SoInput in;
  in.setBuffer(bytes.data(), bytes.size());
  SoSeparator* root = in.isValidBuffer() ? SoDB::readAll(&in) : nullptr;
  SoReadError::setHandlerCallback(nullptr, nullptr);
  if (!root)
    throw InputError(path, 0,
                     readError.empty() ? std::string("not an Open Inventor (or VRML 1.0) file")
                                       : "Open Inventor: " + readError);
  root->ref();
  Triangles t{{}, scale};
  SoCallbackAction action;
  action.addTriangleCallback(SoShape::getClassTypeId(), onTriangle, &t);
  action.apply(root);
  root->unref();
  return std::move(t.mesh);
}

Mesh readWithAssimp(const std::string& bytes, const std::string& path, const std::string& ext,
                    const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(),
                                                     aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                         aiProcess_PreTransformVertices | aiProcess_SortByPType,
                                                     ext.c_str());
  if (!scene) throw InputError(path, 0, std::string("cannot read the model: ") + importer.GetErrorString());
  Mesh m;
  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[k];
    const int first = static_cast<int>(m.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      m.vertices.emplace_back(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines (sorted out above) bound nothing
      m.triangles.push_back({first + static_cast<int>(face.mIndices[0]), first + static_cast<int>(face.mIndices[1]),
                             first + static_cast<int>(face.mIndices[2])});
    }
  }
  return m;
}

}  // namespace

Mesh loadModelMesh(const std::string& path, const Eigen::Vector3d& scale) {
  if (!scale.allFinite() || (scale.array() <= 0).any())
    throw InputError(path, 0, "the model's scale must be > 0 on every axis");
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  Mesh m;
  if (ext == ".stl" || ext == ".obj") {
    m = loadMesh(path, 1.0);
    for (auto& v : m.vertices) v = v.cwiseProduct(scale);
  } else {
    const std::string bytes = readInputFile(path, kMaxMeshBytes, "model");
    if (ext == ".iv" || ext == ".wrl") m = readInventor(bytes, path, scale);
    else m = readWithAssimp(bytes, path, ext.empty() ? std::string() : ext.substr(1), scale);
  }
  if (m.triangles.empty()) throw InputError(path, 0, "the model has no triangles (no solid shape in it)");
  for (const auto& v : m.vertices)
    if (!v.allFinite()) throw InputError(path, 0, "the model has a vertex that is not finite");
  return m;
}

}  // namespace ariadne::kautham
