// Scene XML loader (tinyxml2). Strict: unknown elements and attributes are errors, so a typo
// never silently becomes a default.
#include "ariadne/common/scene.h"

#include <tinyxml2.h>

#include <charconv>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"

namespace ariadne {
namespace {

using tinyxml2::XMLElement;

class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const XMLElement* e, const std::string& what) const {
    throw InputError(origin_, e ? e->GetLineNum() : 0, what);
  }

  void allowOnly(const XMLElement* e, std::initializer_list<const char*> names) const {
    std::set<std::string> ok(names.begin(), names.end());
    for (const auto* a = e->FirstAttribute(); a; a = a->Next())
      if (!ok.count(a->Name())) fail(e, std::string("<") + e->Name() + ">: unknown attribute '" + a->Name() + "'");
  }

  const char* required(const XMLElement* e, const char* attr) const {
    const char* v = e->Attribute(attr);
    if (!v) fail(e, std::string("<") + e->Name() + ">: missing attribute '" + attr + "'");
    return v;
  }

  std::vector<double> numbers(const XMLElement* e, const char* attr, const char* text) const {
    std::vector<double> out;
    std::string_view s(text);
    size_t i = 0;
    while (i < s.size()) {
      while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
      if (i >= s.size()) break;
      size_t j = i;
      while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
      double v = 0;
      auto token = s.substr(i, j - i);
      const char* first = token.data();
      if (!token.empty() && token[0] == '+') ++first;  // from_chars rejects a leading '+'
      auto [p, ec] = std::from_chars(first, token.data() + token.size(), v);
      if (ec != std::errc() || p != token.data() + token.size() || !std::isfinite(v))
        fail(e, std::string("<") + e->Name() + "> attribute '" + attr + "': '" + std::string(token) +
                    "' is not a finite number");
      out.push_back(v);
      i = j;
    }
    return out;
  }

  std::vector<double> vec(const XMLElement* e, const char* attr, size_t n) const {
    auto v = numbers(e, attr, required(e, attr));
    if (v.size() != n)
      fail(e, std::string("<") + e->Name() + "> attribute '" + attr + "': expected " + std::to_string(n) +
                  " numbers, got " + std::to_string(v.size()));
    return v;
  }

  double number(const XMLElement* e, const char* attr) const { return vec(e, attr, 1)[0]; }

  double optNumber(const XMLElement* e, const char* attr, double def) const {
    return e->Attribute(attr) ? number(e, attr) : def;
  }

  int optInt(const XMLElement* e, const char* attr, int def, int lo, int hi) const {
    if (!e->Attribute(attr)) return def;
    double v = number(e, attr);
    if (v != std::floor(v) || v < lo || v > hi)
      fail(e, std::string("<") + e->Name() + "> attribute '" + attr + "': expected a whole number in [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "], got " + e->Attribute(attr));
    return static_cast<int>(v);
  }

  Eigen::Isometry3d pose(const XMLElement* e) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (e->Attribute("xyz")) {
      auto p = vec(e, "xyz", 3);
      T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    }
    if (e->Attribute("rpy")) {
      auto r = vec(e, "rpy", 3);
      T.linear() = rpyRotation(Eigen::Vector3d(r[0], r[1], r[2]));
    }
    return T;
  }

  double positive(const XMLElement* e, const char* attr) const {
    double v = number(e, attr);
    if (!(v > 0)) fail(e, std::string("<") + e->Name() + "> attribute '" + attr + "' must be > 0");
    return v;
  }

  Shape shape(const XMLElement* e, const std::filesystem::path& dir) const {
    Shape s;
    std::string tag = e->Name();
    if (tag == "box") {
      allowOnly(e, {"size", "xyz", "rpy"});
      auto v = vec(e, "size", 3);
      s.kind = Shape::Kind::Box;
      s.size = Eigen::Vector3d(v[0], v[1], v[2]);
      if ((s.size.array() <= 0).any()) fail(e, "<box> attribute 'size': every edge must be > 0");
    } else if (tag == "sphere") {
      allowOnly(e, {"radius", "xyz", "rpy"});
      s.kind = Shape::Kind::Sphere;
      s.radius = positive(e, "radius");
    } else if (tag == "cylinder") {
      allowOnly(e, {"radius", "length", "xyz", "rpy"});
      s.kind = Shape::Kind::Cylinder;
      s.radius = positive(e, "radius");
      s.length = positive(e, "length");
    } else if (tag == "mesh") {
      allowOnly(e, {"file", "scale", "xyz", "rpy"});
      s.kind = Shape::Kind::Mesh;
      double scale = e->Attribute("scale") ? positive(e, "scale") : 1.0;
      std::filesystem::path file = required(e, "file");
      if (file.is_relative()) file = dir / file;
      s.source = file.string();
      try {
        s.mesh = loadMesh(s.source, scale);
        if (!meshIsClosed(s.mesh))
          warnings_.push_back(origin_ + ":" + std::to_string(e->GetLineNum()) + ": <mesh file=\"" +
                              std::string(e->Attribute("file")) + "\">: the mesh is open (an edge bounds one side " +
                              "only), so the planner cannot certify its inside: cells there split to max-depth");
      } catch (const InputError& err) {
        // Say which scene line asked for the mesh, then what is wrong with it.
        fail(e, "<mesh file=\"" + std::string(e->Attribute("file")) + "\">: " + err.what());
      }
    } else {
      fail(e, "unknown shape <" + tag + "> (expected box, sphere, cylinder or mesh)");
    }
    s.pose = pose(e);
    return s;
  }

  Body body(const XMLElement* e, const std::filesystem::path& dir, bool isRobot) const {
    if (isRobot) allowOnly(e, {"name"});
    else allowOnly(e, {"name", "xyz", "rpy"});
    Body b;
    b.name = e->Attribute("name") ? e->Attribute("name") : "";
    if (!isRobot) b.pose = pose(e);
    for (const auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) b.shapes.push_back(shape(c, dir));
    if (b.shapes.empty()) fail(e, std::string("<") + e->Name() + ">: needs at least one shape");
    return b;
  }

  // <scene dim> or <scene space>, or both when they agree.
  Space space(const XMLElement* root) const {
    const char* dimAttr = root->Attribute("dim");
    const char* spaceAttr = root->Attribute("space");
    if (!dimAttr && !spaceAttr) fail(root, "<scene>: missing attribute 'dim' (2 or 3) or 'space' (R2, R3, SE2 or SE3)");
    const std::string dim = dimAttr ? dimAttr : "";
    if (dimAttr && dim != "2" && dim != "3")
      fail(root, "<scene> attribute 'dim': unknown dim '" + dim + "' (expected 2 or 3)");
    Space out = dim == "3" ? Space::R3 : Space::R2;
    if (spaceAttr) {
      const std::string space = spaceAttr;
      if (space == "R2") out = Space::R2;
      else if (space == "R3") out = Space::R3;
      else if (space == "SE2") out = Space::SE2;
      else if (space == "SE3") out = Space::SE3;
      else fail(root, "<scene> attribute 'space': unknown space '" + space + "' (expected R2, R3, SE2 or SE3)");
      // dim names the workspace: the plane for R2 and SE2.
      if (dimAttr && (dim == "3") != (out == Space::R3 || out == Space::SE3))
        fail(root, "<scene>: dim=\"" + dim + "\" does not fit space=\"" + space +
                       "\" (R2 and SE2 are planar: dim 2; R3 and SE3: dim 3)");
    }
    return out;
  }

  // <query>: init and goal in the scene's space (after its bounds), wrapped, inside the bounds.
  void query(const XMLElement* query, Scene& s) const {
    allowOnly(query, {"init", "goal"});
    s.query_line = query->GetLineNum();
    const bool se3 = s.space == Space::SE3;
    const size_t nq = se3 ? 6 : static_cast<size_t>(s.dim);  // SE2: x y θ; SE3: x y z roll pitch yaw
    auto qi = vec(query, "init", nq), qg = vec(query, "goal", nq);
    for (size_t a = 0; a < static_cast<size_t>(s.dim); ++a) {
      s.init[a] = qi[a];
      s.goal[a] = qg[a];
    }
    if (se3) {
      s.init_rpy = Eigen::Vector3d(qi[3], qi[4], qi[5]);
      s.goal_rpy = Eigen::Vector3d(qg[3], qg[4], qg[5]);
    }
    if (s.space == Space::R2) s.init.z() = s.goal.z() = s.height;
    s.init = wrapped(s, s.init);
    s.goal = wrapped(s, s.goal);
    if (!s.inBounds(s.init)) fail(query, "<query> attribute 'init' lies outside <bounds>");
    if (!s.inBounds(s.goal)) fail(query, "<query> attribute 'goal' lies outside <bounds>");
  }

  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  std::string origin_;
  mutable std::vector<std::string> warnings_;  // shape() is const: what it noticed but accepted
};

}  // namespace

bool refinesAlongChannel(const Scene& scene) noexcept {
  // Auto: along the channel in R3 and SE3 slices. In SE2 the channel's cells came one heading cell
  // thick, their neighbours undecided: the guidance met C_O a degree off the channel.
  return scene.planner.refine == Refinement::Channel || (scene.planner.refine == Refinement::Auto && !scene.planar());
}

const char* toString(Space s) noexcept {
  switch (s) {
    case Space::R2: return "R2";
    case Space::R3: return "R3";
    case Space::SE2: return "SE2";
    case Space::SE3: return "SE3";
  }
  return "?";
}

bool Scene::inBounds(const Eigen::Vector3d& q) const {
  for (int a = 0; a < dim; ++a) {
    if (a == periodicAxis()) {
      if (!std::isfinite(q[a])) return false;
      continue;
    }
    if (!(q[a] >= lo[a] && q[a] <= hi[a])) return false;
  }
  return true;
}

double Scene::finestCell() const {
  return (hi - lo).head(translations()).minCoeff() / std::ldexp(1.0, std::clamp(planner.max_depth, 0, 30));
}

double wrapAngle(double theta) noexcept {
  if (!std::isfinite(theta)) return theta;
  double t = std::remainder(theta, 2 * kPi);  // [-π, π]
  if (t >= kPi) t -= 2 * kPi;
  return t;
}

Eigen::Matrix3d rpyRotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rpyOf(const Eigen::Matrix3d& R) noexcept {
  // atan2, not asin: asin near ±1 loses half the digits (1e-8 at the upright peg's pitch). Yaw
  // from the rows turned back by the roll found: exact at any pitch, gimbal lock included (there
  // atan2(0, 0) makes the roll 0 and the yaw carries the whole turn about the vertical).
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2)));
  const double s = std::sin(roll), c = std::cos(roll);
  return {roll, pitch, std::atan2(s * R(0, 2) - c * R(0, 1), c * R(1, 1) - s * R(1, 2))};
}

double robotSwing(const Scene& scene) {
  const Space space = scene.topology();
  if (space != Space::SE2 && space != Space::SE3) return 0.0;
  double swing = 0;
  auto reach = [&](const Eigen::Vector3d& p, double grow) {
    swing = std::max(swing, (space == Space::SE2 ? p.head<2>().norm() : p.norm()) + grow);
  };
  for (const Shape& sh : scene.robot.shapes) {
    switch (sh.kind) {
      case Shape::Kind::Sphere: reach(sh.pose.translation(), sh.radius); break;
      case Shape::Kind::Mesh:
        for (const auto& v : sh.mesh.vertices) reach(sh.pose * v, 0.0);
        break;
      case Shape::Kind::Box:
      case Shape::Kind::Cylinder: {
        // A cylinder within its box: the box's corners bound it.
        const Eigen::Vector3d half = sh.kind == Shape::Kind::Box
                                         ? Eigen::Vector3d(0.5 * sh.size)
                                         : Eigen::Vector3d(sh.radius, sh.radius, 0.5 * sh.length);
        for (int k = 0; k < 8; ++k)
          reach(sh.pose * Eigen::Vector3d(k & 1 ? half.x() : -half.x(), k & 2 ? half.y() : -half.y(),
                                          k & 4 ? half.z() : -half.z()),
                0.0);
        break;
      }
    }
  }
  return swing;
}

void requireTranslation(const Scene& scene, const std::string& tool, bool slices) {
  const Space space = scene.topology();
  if (space != Space::SE2 && (space != Space::SE3 || slices)) return;
  const std::string name = toString(space);
  throw InputError(scene.file, 0,
                   "space " + name + ": " + tool +
                       " guides translations only so far; ariadne-plan and bench_planner plan " + name +
                       " scenes (docs/scenes.md)");
}

int maxSupportedDepth(int dim) { return dim == 2 ? 12 : 8; }  // 2^(d*depth) <= 2^24 leaves (SE2: d = 3)

Scene parseScene(const std::string& xml, const std::string& origin) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw InputError(origin, doc.ErrorLineNum(), std::string("malformed XML: ") + doc.ErrorStr());
  Reader r(origin);
  const XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "scene") r.fail(root, "the root element must be <scene>");
  r.allowOnly(root, {"name", "dim", "space"});
  std::filesystem::path dir = std::filesystem::path(origin).parent_path();

  Scene s;
  s.file = origin;
  s.name = r.required(root, "name");
  if (s.name.empty()) r.fail(root, "<scene> attribute 'name' must not be empty");
  s.space = r.space(root);
  s.dim = s.space == Space::R2 ? 2 : 3;

  const XMLElement *bounds = nullptr, *robot = nullptr, *query = nullptr, *planner = nullptr;
  for (const auto* c = root->FirstChildElement(); c; c = c->NextSiblingElement()) {
    std::string tag = c->Name();
    auto once = [&](const XMLElement*& slot) {
      if (slot) r.fail(c, "<" + tag + "> given twice (first at line " + std::to_string(slot->GetLineNum()) + ")");
      slot = c;
    };
    if (tag == "bounds") once(bounds);
    else if (tag == "robot") once(robot);
    else if (tag == "query") once(query);
    else if (tag == "planner") once(planner);
    else if (tag == "obstacle") s.obstacles.push_back(r.body(c, dir, false));
    else r.fail(c, "unknown element <" + tag + "> in <scene>");
  }
  if (!bounds) r.fail(root, "<scene> has no <bounds>");
  if (!robot) r.fail(root, "<scene> has no <robot>");
  if (!query) r.fail(root, "<scene> has no <query>");

  const bool planar = s.planar();   // s.dim is set
  const size_t n = planar ? 2 : 3;  // bounds: the workspace axes the robot moves along
  r.allowOnly(bounds, planar ? std::initializer_list<const char*>{"min", "max", "z"}
                             : std::initializer_list<const char*>{"min", "max"});
  auto lo = r.vec(bounds, "min", n), hi = r.vec(bounds, "max", n);
  const double z = planar ? r.optNumber(bounds, "z", 0.0) : 0.0;
  for (size_t a = 0; a < n; ++a) {
    s.lo[a] = lo[a];
    s.hi[a] = hi[a];
    if (!(hi[a] > lo[a])) r.fail(bounds, "<bounds>: max must exceed min on every axis");
  }
  s.height = z;
  if (s.space == Space::R2) s.lo.z() = s.hi.z() = z;
  if (s.space == Space::SE2) {
    s.lo.z() = -kPi;
    s.hi.z() = kPi;
  }

  s.robot = r.body(robot, dir, true);

  r.query(query, s);

  if (planner) {
    r.allowOnly(planner, {"max-depth", "min-depth", "obstacle-depth", "samples-per-cell", "delta-obstacle",
                          "delta-acceptance", "hf-method", "max-cells", "refine", "coarse-depth", "refine-levels"});
    auto& p = s.planner;
    const int deepest = maxSupportedDepth(s.dim);
    if (planner->Attribute("max-depth")) {
      double v = r.number(planner, "max-depth");
      if (v != std::floor(v) || v < 1) r.fail(planner, "<planner> attribute 'max-depth': expected a whole number >= 1");
      if (v > deepest)
        r.fail(planner, "<planner> attribute 'max-depth' = " + std::string(planner->Attribute("max-depth")) + ": a " +
                            std::to_string(s.dim) + "-D tree that deep would not fit in memory (at most " +
                            std::to_string(deepest) + ")");
      p.max_depth = static_cast<int>(v);
    }
    p.min_depth = r.optInt(planner, "min-depth", std::min(p.min_depth, p.max_depth), 0, p.max_depth);
    p.obstacle_depth = r.optInt(planner, "obstacle-depth", -1, 1, p.max_depth);
    p.samples_per_cell = r.optInt(planner, "samples-per-cell", 0, 0, 4096);
    p.delta_obstacle = r.optNumber(planner, "delta-obstacle", p.delta_obstacle);
    p.delta_acceptance = r.optNumber(planner, "delta-acceptance", p.delta_acceptance);
    if (p.delta_obstacle < 0 || p.delta_obstacle > 1)
      r.fail(planner, "<planner> attribute 'delta-obstacle' must lie in [0, 1]");
    if (p.delta_acceptance < p.delta_obstacle || p.delta_acceptance > 1)
      r.fail(planner, "<planner> attribute 'delta-acceptance' must lie in [delta-obstacle, 1]");
    if (const char* m = planner->Attribute("hf-method")) {
      static const std::set<std::string> methods{"ldlt",         "ldlt-xfloat", "ldlt-longdouble", "ldlt-double",
                                                 "gauss-seidel", "sor",         "log-gauss-seidel"};
      if (!methods.count(m))
        r.fail(planner, std::string("<planner> attribute 'hf-method': unknown method '") + m +
                            "' (expected ldlt, ldlt-xfloat, ldlt-longdouble, ldlt-double, gauss-seidel, sor or "
                            "log-gauss-seidel)");
      p.hf_method = m;
    }
    if (const char* m = planner->Attribute("refine")) {
      if (std::string(m) == "full") p.refine = Refinement::Full;
      else if (std::string(m) == "channel") p.refine = Refinement::Channel;
      else if (std::string(m) == "auto") p.refine = Refinement::Auto;
      else
        r.fail(planner,
               std::string("<planner> attribute 'refine': unknown '") + m + "' (expected full, channel or auto)");
    }
    p.coarse_depth = r.optInt(planner, "coarse-depth", -1, 1, p.max_depth);
    p.refine_levels = r.optInt(planner, "refine-levels", 2, 1, 30);
    if (planner->Attribute("max-cells")) {
      double v = r.number(planner, "max-cells");
      if (v != std::floor(v) || v < 1 || v > 1e9)
        r.fail(planner, "<planner> attribute 'max-cells': expected a whole number in [1, 1e9]");
      p.max_cells = static_cast<long>(v);
    }
  }
  s.warnings = r.warnings();
  return s;
}

Scene loadScene(const std::string& path) { return parseScene(readInputFile(path, kMaxSceneBytes, "scene"), path); }

}  // namespace ariadne
