#pragma once
// Private: a URDF file as one rigid body (urdf_body.cpp).
#include <string>

#include "ariadne/common/scene.h"

namespace ariadne::kautham {

// The body of `file`: every link's collision shapes (visual where a link has none), placed by the
// fixed joints from the root link. Throws InputError naming the file and the link or joint for a
// moving joint, a missing or unreadable model, or a URDF urdfdom refuses.
Body loadUrdfBody(const std::string& file, bool isRobot);

}  // namespace ariadne::kautham
