// A Kautham <Problem> as an Ariadne scene: the robot and obstacles from their URDF files, the
// C-space bounds from the robot's <Limits>, init and goal mapped through the controls file as
// Kautham's Robot::control2Pose does (parameter = offset + sum of control weights times
// (control - 0.5), position = min + parameter * (max - min)).
#include "ariadne/kautham/problem.h"

#include <tinyxml2.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"
#include "urdf_body.h"

namespace ariadne::kautham {
namespace {

using tinyxml2::XMLElement;
namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& file, const XMLElement* e, const std::string& what) {
  throw InputError(file, e ? e->GetLineNum() : 0, what);
}

void parse(tinyxml2::XMLDocument& doc, const std::string& xml, const std::string& file) {
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw InputError(file, doc.ErrorLineNum(), std::string("malformed XML: ") + doc.ErrorStr());
}

double number(const std::string& file, const XMLElement* e, const char* attr, double fallback) {
  const char* text = e->Attribute(attr);
  if (!text) return fallback;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(v))
    fail(file, e, std::string("<") + e->Name() + "> attribute '" + attr + "': '" + text + "' is not a number");
  return v;
}

// A body's scale: a number greater than 0 (0 or less would shrink or mirror it to nothing).
double scaleOf(const std::string& file, const XMLElement* e) {
  const double v = number(file, e, "scale", 1.0);
  if (!(v > 0))
    fail(file, e,
         std::string("<") + e->Name() + "> attribute 'scale': '" + e->Attribute("scale") + "' must be greater than 0");
  return v;
}

std::vector<double> numbers(const std::string& file, const XMLElement* e) {
  std::istringstream in(e->GetText() ? e->GetText() : "");
  std::vector<double> out;
  std::string word;
  while (in >> word) {
    char* end = nullptr;
    const double v = std::strtod(word.c_str(), &end);
    if (*end != '\0' || !std::isfinite(v))
      fail(file, e, std::string("<") + e->Name() + ">: '" + word + "' is not a number");
    out.push_back(v);
  }
  return out;
}

// <Home X Y Z WX WY WZ TH>: a translation and a rotation by TH about the axis (WX, WY, WZ).
Eigen::Isometry3d home(const std::string& file, const XMLElement* parent) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const XMLElement* h = parent->FirstChildElement("Home");
  if (!h) return t;
  t.translation() = Eigen::Vector3d(number(file, h, "X", 0), number(file, h, "Y", 0), number(file, h, "Z", 0));
  const Eigen::Vector3d axis(number(file, h, "WX", 0), number(file, h, "WY", 0), number(file, h, "WZ", 1));
  const double angle = number(file, h, "TH", 0);
  if (angle != 0 && axis.norm() > 0) t.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  return t;
}

void scaleBody(Body& b, double s) {
  for (auto& shape : b.shapes) {
    shape.size *= s;
    shape.radius *= s;
    shape.length *= s;
    for (auto& v : shape.mesh.vertices) v *= s;
    shape.pose.translation() *= s;
  }
}

// Kautham's lookup: the problem's folder, its ../../models/, then the user's folders.
std::string locate(const std::string& file, const XMLElement* e, const char* attr, const std::vector<fs::path>& dirs) {
  const char* rel = e->Attribute(attr);
  if (!rel || !*rel) fail(file, e, std::string("<") + e->Name() + "> has no '" + attr + "' attribute");
  std::string tried;
  for (const auto& d : dirs) {
    const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : d / rel;
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.string();
    tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
    if (fs::path(rel).is_absolute()) break;
  }
  fail(file, e,
       std::string("<") + e->Name() + " " + attr + "=\"" + rel + "\">: not found (looked at " + tried +
           "; --models DIR adds a folder)");
}

// The controls file: offsets and, per control, its weights on the robot's degrees of freedom
// (indices 0-2: X, Y, Z; 3-5: Kautham's X1-X3, the orientation's parameters).
struct Controls {
  std::array<double, 6> offset{0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  std::vector<std::array<double, 6>> weights;
};

int dofIndex(const std::string& file, const XMLElement* e, const std::string& robot, bool inOffset) {
  const std::string name = e->Attribute("name") ? e->Attribute("name") : "";
  const auto slash = name.find('/');
  if (slash == std::string::npos) fail(file, e, "<DOF name=\"" + name + "\">: expected ROBOT/DOF");
  if (name.substr(0, slash) != robot)
    fail(file, e, "<DOF name=\"" + name + "\">: the problem's robot is '" + robot + "'");
  static const std::map<std::string, int> index{{"X", 0}, {"Y", 1}, {"Z", 2}, {"X1", 3}, {"X2", 4}, {"X3", 5}};
  const auto it = index.find(name.substr(slash + 1));
  if (it == index.end()) fail(file, e, "<DOF name=\"" + name + "\">: a joint; robots with joints are not supported");
  if (!inOffset && it->second >= 3)
    fail(file, e, "<DOF name=\"" + name + "\">: a control of the orientation; rotations are not supported yet");
  return it->second;
}

Controls loadControls(const std::string& file, const std::string& robot) {
  tinyxml2::XMLDocument doc;
  parse(doc, readInputFile(file, kMaxConfigBytes, "controls"), file);
  const XMLElement* set = doc.RootElement();
  if (!set || std::string(set->Name()) != "ControlSet") fail(file, set, "the root element must be <ControlSet>");
  Controls c;
  if (const XMLElement* off = set->FirstChildElement("Offset"))
    for (const XMLElement* d = off->FirstChildElement("DOF"); d; d = d->NextSiblingElement("DOF"))
      c.offset[std::size_t(dofIndex(file, d, robot, true))] = number(file, d, "value", 0.5);
  for (const XMLElement* k = set->FirstChildElement("Control"); k; k = k->NextSiblingElement("Control")) {
    std::array<double, 6> w{};
    const double eig = number(file, k, "eigValue", 1.0);
    for (const XMLElement* d = k->FirstChildElement("DOF"); d; d = d->NextSiblingElement("DOF"))
      w[std::size_t(dofIndex(file, d, robot, false))] = eig * number(file, d, "value", 0.0);
    c.weights.push_back(w);
  }
  if (c.weights.empty()) fail(file, set, "<ControlSet> has no <Control>");
  return c;
}

// Kautham's parameters (0..1) of a control vector.
std::array<double, 6> parameters(const Controls& c, const std::vector<double>& controls) {
  std::array<double, 6> p = c.offset;
  for (std::size_t j = 0; j < controls.size(); ++j)
    for (std::size_t a = 0; a < 6; ++a) p[a] += c.weights[j][a] * (controls[j] - 0.5);
  return p;
}

// The orientation Kautham gives parameters X1-X3 (Kuffner's uniform quaternions, SE3Conf).
Eigen::Quaterniond orientation(const std::array<double, 6>& p) {
  const double t1 = 2 * M_PI * p[4], t2 = M_PI * p[5], r1 = std::sqrt(p[3]), r2 = std::sqrt(1 - p[3]);
  return Eigen::Quaterniond(std::cos(t2) * r2, std::sin(t1) * r1, std::cos(t1) * r1, std::sin(t2) * r2).normalized();
}

Scene fromDocument(const tinyxml2::XMLDocument& doc, const std::string& file, const std::vector<std::string>& extra) {
  const XMLElement* root = doc.RootElement();
  const fs::path dir = fs::path(file).parent_path();
  std::vector<fs::path> dirs{dir, dir / ".." / ".." / "models"};
  for (const auto& d : extra) dirs.emplace_back(d);

  const XMLElement* robotEl = root->FirstChildElement("Robot");
  if (!robotEl) fail(file, root, "<Problem> has no <Robot>");
  if (robotEl->NextSiblingElement("Robot"))
    fail(file, robotEl->NextSiblingElement("Robot"), "<Robot>: a problem with several robots is not supported");
  Scene s;
  s.file = file;
  s.name = root->Attribute("name") ? root->Attribute("name") : fs::path(file).stem().string();
  const std::string robotFile = locate(file, robotEl, "robot", dirs);
  s.robot = loadUrdfBody(robotFile, true);
  scaleBody(s.robot, scaleOf(file, robotEl));
  const Eigen::Isometry3d robotHome = home(file, robotEl);
  if (!robotHome.linear().isIdentity(1e-12))
    fail(file, robotEl->FirstChildElement("Home"), "<Home>: a home that rotates the robot is not supported yet");

  // Limits: the axes the robot may move along; the others stay at its home.
  std::array<bool, 3> limited{};
  for (const XMLElement* l = robotEl->FirstChildElement("Limits"); l; l = l->NextSiblingElement("Limits")) {
    const std::string name = l->Attribute("name") ? l->Attribute("name") : "";
    const int a = name == "X" ? 0 : name == "Y" ? 1 : name == "Z" ? 2 : -1;
    if (a < 0) fail(file, l, "<Limits name=\"" + name + "\">: expected X, Y or Z (joint limits need joints)");
    s.lo[a] = number(file, l, "min", 0);
    s.hi[a] = number(file, l, "max", 0);
    if (!(s.hi[a] > s.lo[a])) fail(file, l, "<Limits name=\"" + name + "\">: max must exceed min");
    limited[std::size_t(a)] = true;
  }
  const XMLElement* controlsEl = root->FirstChildElement("Controls");
  if (!controlsEl) fail(file, root, "<Problem> has no <Controls> (init and goal are control values)");
  const Controls controls = loadControls(locate(file, controlsEl, "robot", dirs), s.robot.name);
  std::array<bool, 3> moved{};
  for (const auto& w : controls.weights)
    for (int a = 0; a < 3; ++a) moved[std::size_t(a)] = moved[std::size_t(a)] || w[std::size_t(a)] != 0;
  for (int a = 0; a < 3; ++a)
    if (moved[std::size_t(a)] && !limited[std::size_t(a)])
      fail(file, robotEl, std::string("<Robot>: the controls move it along ") + "XYZ"[a] + ", which has no <Limits>");
  if (moved[0] && moved[1] && moved[2]) s.dim = 3;
  else if (moved[0] && moved[1] && !moved[2]) s.dim = 2;
  else fail(file, controlsEl, "<Controls>: the robot must move in X and Y (R^2) or X, Y and Z (R^3)");
  if (s.dim == 2) s.lo.z() = s.hi.z() = robotHome.translation().z();

  // The orientation the controls leave the robot in (its X1-X3 offsets), fixed for the problem.
  const Eigen::Quaterniond turn = orientation(parameters(controls, std::vector<double>(controls.weights.size(), 0.5)));
  for (auto& shape : s.robot.shapes) shape.pose = Eigen::Isometry3d(turn) * shape.pose;

  for (const XMLElement* o = root->FirstChildElement("Obstacle"); o; o = o->NextSiblingElement("Obstacle")) {
    Body b = loadUrdfBody(locate(file, o, "obstacle", dirs), false);
    scaleBody(b, scaleOf(file, o));
    b.pose = home(file, o);
    s.obstacles.push_back(std::move(b));
  }
  auto warnOpen = [&](const Body& b, const char* what) {
    for (const auto& shape : b.shapes)
      if (shape.kind == Shape::Kind::Mesh && !meshIsClosed(shape.mesh))
        s.warnings.push_back(shape.source + ": the " + what + "'s mesh is open (an edge bounds one side only), so " +
                             "the planner cannot certify its inside: cells there split to max-depth");
  };
  warnOpen(s.robot, "robot");
  for (const auto& b : s.obstacles) warnOpen(b, "obstacle");

  // The query: the first <Query> of the <Planner>.
  const XMLElement* planner = root->FirstChildElement("Planner");
  const XMLElement* query = planner && planner->FirstChildElement("Queries")
                                ? planner->FirstChildElement("Queries")->FirstChildElement("Query")
                                : nullptr;
  if (!query) fail(file, planner ? planner : root, "<Problem> has no <Planner><Queries><Query>");
  if (const XMLElement* params = planner->FirstChildElement("Parameters")) {
    const XMLElement* name = params->FirstChildElement("Name");
    s.warnings.push_back(file + ":" + std::to_string(params->GetLineNum()) + ": <Parameters> of " +
                         (name && name->GetText() ? name->GetText() : "Kautham's planner") +
                         " are Kautham's and not used: Ariadne plans with its own settings (docs/planner.md)");
  }
  s.query_line = query->GetLineNum();
  for (const char* tag : {"Init", "Goal"}) {
    const XMLElement* e = query->FirstChildElement(tag);
    if (!e) fail(file, query, std::string("<Query> has no <") + tag + ">");
    const std::vector<double> c = numbers(file, e);
    if (c.size() != controls.weights.size())
      fail(file, e,
           std::string("<") + tag + ">: " + std::to_string(c.size()) + " values for " +
               std::to_string(controls.weights.size()) + " controls");
    const auto p = parameters(controls, c);
    Eigen::Vector3d q = robotHome.translation();
    for (int a = 0; a < 3; ++a)
      if (limited[std::size_t(a)] && (a < s.dim)) q[a] = s.lo[a] + p[std::size_t(a)] * (s.hi[a] - s.lo[a]);
    if (!s.inBounds(q)) fail(file, e, std::string("<") + tag + ">: the controls place the robot outside its <Limits>");
    (std::string(tag) == "Init" ? s.init : s.goal) = q;
  }
  return s;
}

bool isProblem(const tinyxml2::XMLDocument& doc) {
  return doc.RootElement() && std::string(doc.RootElement()->Name()) == "Problem";
}

}  // namespace

bool isProblemFile(const std::string& path) {
  tinyxml2::XMLDocument doc;
  parse(doc, readInputFile(path, kMaxSceneBytes, "scene"), path);
  return isProblem(doc);
}

Scene parseProblem(const std::string& xml, const std::string& origin, const std::vector<std::string>& model_dirs) {
  tinyxml2::XMLDocument doc;
  parse(doc, xml, origin);
  if (!isProblem(doc)) fail(origin, doc.RootElement(), "the root element must be <Problem> (a Kautham problem)");
  return fromDocument(doc, origin, model_dirs);
}

Scene loadProblem(const std::string& path, const std::vector<std::string>& model_dirs) {
  return parseProblem(readInputFile(path, kMaxSceneBytes, "problem"), path, model_dirs);
}

Scene loadAnyScene(const std::string& path, const std::vector<std::string>& model_dirs) {
  const std::string xml = readInputFile(path, kMaxSceneBytes, "scene");
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) == tinyxml2::XML_SUCCESS && isProblem(doc))
    return fromDocument(doc, path, model_dirs);
  return parseScene(xml, path);  // Ariadne's own format, and its messages for malformed XML
}

}  // namespace ariadne::kautham
