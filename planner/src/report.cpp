#include "ariadne/planner/report.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ariadne::planner {
namespace {

nlohmann::json vec(const Eigen::Vector3d& v, int dim) {
  auto a = nlohmann::json::array();
  for (int i = 0; i < dim; ++i) a.push_back(v[i]);
  return a;
}

// Viridis ramp: dark purple near the goal, yellow far from it.
std::string ramp(double t) {
  static const double stops[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(3, static_cast<int>(t));
  const double f = t - k;
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(stops[k][0] + f * (stops[k + 1][0] - stops[k][0])),
                static_cast<int>(stops[k][1] + f * (stops[k + 1][1] - stops[k][1])),
                static_cast<int>(stops[k][2] + f * (stops[k + 1][2] - stops[k][2])));
  return buf;
}

struct View {
  int ax, ay;         // scene axes drawn as x and y
  double ox, oy;      // pixel origin of the panel
  double scale;       // pixels per metre
  double lx, ly, hy;  // scene lo on ax, lo and hi on ay
  double yscale = 0;  // pixels per unit on ay when it differs (SE2's heading), else 0
  double sy() const { return yscale > 0 ? yscale : scale; }
  double px(double x) const { return ox + (x - lx) * scale; }
  double py(double y) const { return oy + (hy - y) * sy(); }
};

void drawPanel(std::ostringstream& o, const KauthamPlanner& P, const View& v, const SvgPanel& panel) {
  const auto& paths = panel.paths;
  const auto& dec = P.decomposition();
  const auto& s = P.scene();
  const bool flat = s.dim == 2;
  double maxU = 0;
  for (double u : P.potentials())
    if (std::isfinite(u)) maxU = std::max(maxU, u);
  o << "<rect x='" << v.px(s.lo[v.ax]) << "' y='" << v.py(s.hi[v.ay]) << "' width='"
    << (s.hi[v.ax] - s.lo[v.ax]) * v.scale << "' height='" << (s.hi[v.ay] - s.lo[v.ay]) * v.sy()
    << "' fill='#ffffff' stroke='#000'/>\n";
  auto rect = [&](const Cell& c, const std::string& fill, const char* extra) {
    o << "<rect x='" << v.px(c.centre[v.ax] - 0.5 * c.size[v.ax]) << "' y='"
      << v.py(c.centre[v.ay] + 0.5 * c.size[v.ay]) << "' width='" << c.size[v.ax] * v.scale << "' height='"
      << c.size[v.ay] * v.sy() << "' fill='" << fill << "' " << extra << "/>\n";
  };
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(dec.leafCount()); ++i) {
    const Cell c = P.cell(i);
    if (c.cls == CellClass::Obstacle) {
      rect(c, "#404040", flat ? "stroke='none'" : "fill-opacity='0.06' stroke='none'");
    } else if (flat) {
      const std::string fill = std::isfinite(c.potential) ? ramp(maxU > 0 ? std::sqrt(c.potential / maxU) : 0)
                                                          : "#f0c0c0";
      rect(c, fill, "stroke='#ffffff' stroke-width='0.3'");
    }
  }
  // Channel cells and their centres.
  std::ostringstream line;
  for (std::int32_t i : P.channel()) {
    const Cell c = P.cell(i);
    rect(c, "none", "stroke='#00c8ff' stroke-width='1'");
    line << v.px(c.centre[v.ax]) << "," << v.py(c.centre[v.ay]) << " ";
  }
  if (!P.channel().empty())
    o << "<polyline points='" << line.str() << "' fill='none' stroke='#00a0ff' stroke-width='2'/>\n";
  for (const auto& p : paths) {
    o << "<polyline points='";
    for (const auto& q : p.points) o << v.px(q[v.ax]) << "," << v.py(q[v.ay]) << " ";
    o << "' fill='none' stroke='" << p.colour << "' stroke-width='" << p.width_px << "' stroke-opacity='0.8'/>\n";
  }
  auto dot = [&](const Eigen::Vector3d& q, const char* fill, const char* label) {
    o << "<circle cx='" << v.px(q[v.ax]) << "' cy='" << v.py(q[v.ay]) << "' r='6' fill='" << fill
      << "' stroke='#000'/><text x='" << v.px(q[v.ax]) + 8 << "' y='" << v.py(q[v.ay]) - 8
      << "' font-size='14' font-family='sans-serif'>" << label << "</text>\n";
  };
  for (const auto& m : panel.marks)
    o << "<circle cx='" << v.px(m[v.ax]) << "' cy='" << v.py(m[v.ay]) << "' r='7' fill='none' stroke='#ffd700' "
      << "stroke-width='3'/>\n";
  dot(P.init(), "#2ca02c", "init");
  dot(P.goal(), "#d62728", "goal");
}

}  // namespace

nlohmann::json planJson(const KauthamPlanner& P) {
  const auto& s = P.scene();
  const auto& st = P.stats();
  nlohmann::json j;
  j["scene"] = s.name;
  j["dim"] = s.dim;
  j["space"] = toString(s.topology());
  if (s.topology() == Space::SE3) j["orientation"] = vec(P.orientation(), 3);  // the slice's roll pitch yaw
  j["status"] = toString(P.status());
  if (!P.message().empty()) j["message"] = P.message();
  j["cells"] = st.cells;
  j["cells_free"] = st.cells_free;
  j["cells_mixed"] = st.cells_mixed;
  j["cells_obstacle"] = st.cells_obstacle;
  j["samples"] = st.samples;
  j["collision_checks"] = st.collision_checks;
  j["hf_method"] = s.planner.hf_method;
  j["hf_iterations"] = st.hf_iterations;
  j["hf_precision"] = P.harmonicStats().precision;
  j["hf_unknowns"] = st.hf_unknowns;
  j["stalled_cells"] = st.stalled_cells;
  j["decompose_ms"] = st.decompose_ms;
  j["hf_ms"] = st.hf_ms;
  j["plan_ms"] = st.plan_ms;
  j["memory_bytes"] = st.memory_bytes;
  j["max_depth"] = s.planner.max_depth;
  j["refine"] = refinesAlongChannel(s) ? "channel" : "full";
  j["refine_rounds"] = st.refine_rounds;
  j["cells_capped"] = st.cells_capped;
  j["init"] = vec(P.init(), s.dim);
  j["goal"] = vec(P.goal(), s.dim);
  j["channel_found"] = P.status() == PlanStatus::Solved;
  auto ch = nlohmann::json::array();
  for (std::int32_t i : P.channel()) {
    const Cell c = P.cell(i);
    ch.push_back({{"center", vec(c.centre, s.dim)},
                  {"size", c.width(s.translations())},
                  {"extent", vec(c.size, s.dim)},
                  {"potential", c.potential},
                  {"transparency", c.transparency},
                  {"class", toString(c.cls)}});
  }
  j["channel"] = ch;
  return j;
}

std::string planSvg(const KauthamPlanner& P, const std::vector<SvgPath>& paths) {
  return planSvg(P, std::vector<SvgPanel>{SvgPanel{"", paths, {}}});
}

std::string planSvg(const KauthamPlanner& P, const std::vector<SvgPanel>& panels) {
  const auto& s = P.scene();
  const double panel = panels.size() > 1 ? 600 : 800;
  const int n = std::max<int>(1, int(panels.size()));
  std::ostringstream o;
  auto title = [&](double x, double y, const std::string& t) {
    if (t.empty()) return;
    o << "<text x='" << x << "' y='" << y << "' font-size='15' font-family='sans-serif'>";
    for (char ch : t) {  // XML text: escape the three that matter
      if (ch == '&') o << "&amp;";
      else if (ch == '<') o << "&lt;";
      else if (ch == '>') o << "&gt;";
      else o << ch;
    }
    o << "</text>\n";
  };
  if (s.dim == 2) {
    const double ext = std::max(s.hi.x() - s.lo.x(), s.hi.y() - s.lo.y());
    const double scale = panel / ext;
    const double pw = (s.hi.x() - s.lo.x()) * scale + 20, h = (s.hi.y() - s.lo.y()) * scale + 70;
    o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << pw * n << "' height='" << h << "'>\n";
    o << "<text x='10' y='24' font-size='16' font-family='sans-serif'>" << s.name
      << ": cells by potential (dark = near goal), C_O grey, channel blue</text>\n";
    for (int k = 0; k < n; ++k) {
      title(10 + k * pw, 50, panels.empty() ? "" : panels[k].title);
      drawPanel(o, P, View{0, 1, 10 + k * pw, 60, scale, s.lo.x(), s.lo.y(), s.hi.y()},
                panels.empty() ? SvgPanel{} : panels[k]);
    }
  } else {
    // SE2: the side view is the heading, drawn as tall as the top view.
    const bool se2 = s.topology() == Space::SE2;
    const double ext = se2 ? (s.hi - s.lo).head<2>().maxCoeff() : (s.hi - s.lo).maxCoeff();
    const double scale = (panel / 2) / ext;
    const double yscale = se2 ? (s.hi.y() - s.lo.y()) * scale / (s.hi.z() - s.lo.z()) : 0.0;
    const double rowH = panel / 2 + 40;
    o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << 2 * panel / 2 + 40 << "' height='" << rowH * n + 40
      << "'>\n";
    o << "<text x='10' y='24' font-size='16' font-family='sans-serif'>" << s.name
      << (se2 ? ": top view (x,y) and heading (x,θ)" : ": top view (x,y) and side view (x,z)")
      << "; C_O cells shaded by depth, channel blue</text>\n";
    for (int k = 0; k < n; ++k) {
      const SvgPanel& pk = panels.empty() ? SvgPanel{} : panels[k];
      const double y0 = 60 + k * rowH;
      title(10, y0 - 6, pk.title);
      drawPanel(o, P, View{0, 1, 10, y0, scale, s.lo.x(), s.lo.y(), s.hi.y()}, pk);
      drawPanel(o, P, View{0, 2, 30 + panel / 2, y0, scale, s.lo.x(), s.lo.z(), s.hi.z(), yscale}, pk);
    }
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace ariadne::planner
