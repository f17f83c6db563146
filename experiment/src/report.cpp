// The experiment's reports: the JSON of docs/experiment.md, Table 1 as text, the SVG of the
// trials and the CSV trace.
#include <iomanip>
#include <sstream>

#include "ariadne/experiment/experiment.h"
#include "ariadne/planner/report.h"

namespace ariadne::experiment {

namespace {
// Scene points over the scene's axes, scene metres.
nlohmann::json pointJson(const Vec3& q, int dim) {
  return dim == 2 ? nlohmann::json{q.x(), q.y()} : nlohmann::json{q.x(), q.y(), q.z()};
}
// Where each contact episode began.
nlohmann::json marksJson(const std::vector<Vec3>& marks, int dim) {
  auto a = nlohmann::json::array();
  for (const Vec3& q : marks) a.push_back(pointJson(q, dim));
  return a;
}
}  // namespace

nlohmann::json resultsJson(const Experiment& e, const std::vector<MethodSummary>& rows,
                           const std::vector<std::vector<TrialResult>>& trials) {
  nlohmann::json j;
  j["scene"] = e.scene().name;
  j["dim"] = e.scene().dim;
  j["space"] = toString(e.scene().topology());
  if (e.scene().topology() == Space::SE3) {  // the slice guided: init's orientation, held
    const Eigen::Vector3d& o = e.scene().init_rpy;
    j["orientation"] = {o.x(), o.y(), o.z()};
  }
  j["goal_tolerance_m"] = e.goalTolerance();
  j["workspace_scale"] = e.mapping().scale;
  j["operator_route_found"] = e.op().routeFound();
  j["contact"] = e.config().contact;
  if (e.scene().topology() == Space::SE2) {  // the turning axis: a torque, or a heading shown
    j["torque"] = e.config().torque;
    j["heading_cut"] = e.headingCut();
  }
  auto arr = nlohmann::json::array();
  for (std::size_t m = 0; m < rows.size(); ++m) {
    const MethodSummary& s = rows[m];
    auto each = nlohmann::json::array();
    if (m < trials.size())
      for (const TrialResult& t : trials[m])
        each.push_back(
            {{"trial", t.trial},
             {"completed", t.completed},
             {"collisions", t.collisions},
             {"time_s", t.time_s},
             {"samples", t.samples},
             {"path_length_m", t.path_length_m},
             {"max_penetration_m", t.max_penetration_m},
             {"peak_force_n", t.peak_force_n},
             {"end", t.trajectory.empty() ? nlohmann::json() : pointJson(t.trajectory.back(), e.scene().dim)},
             {"collision_marks", marksJson(t.collision_marks, e.scene().dim)}});
    arr.push_back({{"method", toString(s.method)},
                   {"trials", s.trials},
                   {"success_rate", s.success_rate},
                   {"collisions_mean", s.collisions.mean},
                   {"collisions_sd", s.collisions.sd},
                   {"time_mean_s", s.time_s.mean},
                   {"time_sd_s", s.time_s.sd},
                   {"samples_mean", s.samples.mean},
                   {"samples_sd", s.samples.sd},
                   {"path_length_mean_m", s.path_length_m.mean},
                   {"path_length_sd_m", s.path_length_m.sd},
                   {"max_penetration_m", s.max_penetration_m},
                   {"peak_force_n", s.peak_force_n},
                   {"per_trial", each}});
  }
  j["results"] = arr;
  return j;
}

std::string resultsTable(const std::vector<MethodSummary>& rows) {
  std::ostringstream o;
  auto pm = [](const Stat& s, int prec) {
    std::ostringstream x;
    x << std::fixed << std::setprecision(prec) << s.mean << " ± " << s.sd;
    return x.str();
  };
  o << std::left << std::setw(30) << "Guidance Method" << std::setw(8) << "Trials" << std::setw(9) << "Success"
    << std::setw(16) << "Num. Collisions" << std::setw(16) << "Num. Samples" << std::setw(18) << "Time [s]"
    << std::setw(16) << "Path [m]" << std::setw(15) << "Max pen. [mm]"
    << "Peak F [N]\n";
  for (const auto& s : rows) {
    std::ostringstream rate, pen, force;
    rate << std::fixed << std::setprecision(0) << 100 * s.success_rate << " %";
    pen << std::fixed << std::setprecision(2) << 1e3 * s.max_penetration_m;
    force << std::fixed << std::setprecision(2) << s.peak_force_n;
    o << std::left << std::setw(30) << paperName(s.method) << std::setw(8) << s.trials << std::setw(9) << rate.str()
      << std::setw(17) << pm(s.collisions, 2) << std::setw(17) << pm(s.samples, 0) << std::setw(19) << pm(s.time_s, 2)
      << std::setw(17) << pm(s.path_length_m, 2) << std::setw(15) << pen.str() << force.str() << "\n";
  }
  return o.str();
}

std::string resultsSvg(const Experiment& e, const std::vector<Method>& methods,
                       const std::vector<std::vector<TrialResult>>& trials) {
  std::vector<planner::SvgPanel> panels;
  for (std::size_t k = 0; k < methods.size(); ++k) {
    planner::SvgPanel p;
    p.title = std::string(paperName(methods[k])) + " (user paths red, collisions yellow)";
    if (methods[k] == Method::Path) p.paths.push_back({e.prmPath(), "#1f3fff", 2.5, "solution path"});
    p.paths.push_back({e.op().routeScene(), "#909090", 1.0, "operator's route"});
    for (const auto& t : trials[k]) {
      p.paths.push_back({t.trajectory, "#d62728", 1.0, "user path"});
      p.marks.insert(p.marks.end(), t.collision_marks.begin(), t.collision_marks.end());
    }
    panels.push_back(std::move(p));
  }
  return planner::planSvg(e.planner(), panels);
}

std::string traceCsv(const std::vector<std::vector<TrialResult>>& trials, double log_rate_hz) {
  std::ostringstream o;
  o << "method,trial,t_s,x,y,z,fx,fy,fz,state,device_x,device_y,device_z,goal_x,goal_y,goal_z,channel_x,channel_y,"
       "channel_z,repulsion_x,repulsion_y,repulsion_z,damping_x,damping_y,damping_z,wall_x,wall_y,wall_z\n"
    << std::setprecision(9);
  const auto triple = [&o](const Vec3& x) { o << ',' << x.x() << ',' << x.y() << ',' << x.z(); };
  for (const auto& method : trials)
    for (const TrialResult& t : method)
      for (std::size_t k = 0; k < t.trajectory.size() && k < t.forces.size() && k < t.states.size() &&
                              k < t.devices.size() && k < t.parts.size();
           ++k) {
        o << toString(t.method) << ',' << t.trial << ',' << double(k) / log_rate_hz;
        triple(t.trajectory[k]);
        triple(t.forces[k]);
        o << ',' << guidance::toString(t.states[k]);
        triple(t.devices[k]);
        const guidance::ForceParts& p = t.parts[k];
        for (const Vec3* x : {&p.goal, &p.channel, &p.repulsion, &p.damping, &p.wall}) triple(*x);
        o << '\n';
      }
  return o.str();
}

}  // namespace ariadne::experiment
