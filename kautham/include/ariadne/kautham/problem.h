#pragma once
// Kautham's own problem files (iocroblab/kautham: `<Problem>` with URDF robots and obstacles,
// Open Inventor, STL, OBJ, DAE or PLY models, a controls file for init and goal) read as an
// Ariadne scene, for translation-only problems in R^2 and R^3. docs/scenes.md.
#include <string>
#include <vector>

#include "ariadne/common/scene.h"

namespace ariadne::kautham {

// Whether the file's root element is <Problem>. Throws InputError when it cannot be read.
bool isProblemFile(const std::string& path);

// A Kautham problem as a scene. Models (the robot's and obstacles' URDF files) are looked up as
// Kautham does: in the problem's folder, then its ../../models/, then each of `model_dirs`.
// Throws InputError naming the file, line and element for what cannot be read or is not
// supported (a robot with joints, a control of a rotation, a home that rotates the robot); other
// planners' parameters are not an error but a warning in Scene::warnings.
Scene loadProblem(const std::string& path, const std::vector<std::string>& model_dirs = {});

// The tools' --models option (repeatable).
inline constexpr const char* kModelsHelp =
    "a folder to look for a Kautham problem's models in, after the problem's own and its ../../models/";

// The same for problem XML held in memory; `origin` names it in messages and is where its
// folder-relative lookups start.
Scene parseProblem(const std::string& xml, const std::string& origin, const std::vector<std::string>& model_dirs = {});

// An Ariadne scene (docs/scenes.md) or a Kautham problem, by the file's root element.
Scene loadAnyScene(const std::string& path, const std::vector<std::string>& model_dirs = {});

// A triangle mesh by its file's extension: .iv and .wrl through Coin3D (Open Inventor, VRML 1),
// .stl and .obj through Ariadne's own reader, anything else through assimp. Scaled per axis.
// Throws InputError naming the file.
Mesh loadModelMesh(const std::string& path, const Eigen::Vector3d& scale);

}  // namespace ariadne::kautham
