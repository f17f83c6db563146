#include "client_view.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>

#include "ariadne/common/cell.h"
#include "ariadne/client/watchdog.h"
#include "ariadne/guidance/method.h"

namespace ariadne::client {

namespace {

using nlohmann::json;

json vec(const ViewVec& v) { return json::array({v.x(), v.y(), v.z()}); }

json poseJson(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond r(T.rotation());
  return {{"p", vec(T.translation())}, {"r", json::array({r.x(), r.y(), r.z(), r.w()})}};
}

json shapeJson(const Shape& s) {
  json j;
  j["pose"] = poseJson(s.pose);
  switch (s.kind) {
    case Shape::Kind::Box:
      j["kind"] = "box";
      j["size"] = vec(s.size);
      break;
    case Shape::Kind::Sphere:
      j["kind"] = "sphere";
      j["radius"] = s.radius;
      break;
    case Shape::Kind::Cylinder:
      j["kind"] = "cylinder";
      j["radius"] = s.radius;
      j["length"] = s.length;
      break;
    case Shape::Kind::Mesh: {
      j["kind"] = "mesh";
      json v = json::array(), t = json::array();
      for (const auto& p : s.mesh.vertices) {
        v.push_back(p.x());
        v.push_back(p.y());
        v.push_back(p.z());
      }
      for (const auto& tri : s.mesh.triangles)
        for (int k : tri) t.push_back(k);
      j["vertices"] = std::move(v);
      j["triangles"] = std::move(t);
      break;
    }
  }
  return j;
}

// The user's sphere: the robot's shapes seen from its reference point; a point robot gets 1 % of
// the scene.
double robotRadius(const Scene& s) {
  double r = 0;
  for (const auto& sh : s.robot.shapes) {
    double e = 0;
    switch (sh.kind) {
      case Shape::Kind::Box: e = 0.5 * sh.size.norm(); break;
      case Shape::Kind::Sphere: e = sh.radius; break;
      case Shape::Kind::Cylinder: e = std::hypot(sh.radius, 0.5 * sh.length); break;
      case Shape::Kind::Mesh:
        for (const auto& p : sh.mesh.vertices) e = std::max(e, p.norm());
        break;
    }
    r = std::max(r, sh.pose.translation().norm() + e);
  }
  if (r > 0) return r;
  return 0.01 * (s.hi - s.lo).head(s.dim).maxCoeff();
}

const char* linkState(const ViewSample& s, double quality, double rtt_ms, double timeout_s) {
  if (!s.link_up && s.gain <= 0) return "lost";
  if (s.gain < 1) return "fading";
  if (quality < 0.9 || rtt_ms > 0.5e3 * timeout_s) return "degraded";
  return "fresh";
}

// A point from a page: dim or 3 finite numbers.
bool finitePoint(const json& a, int dim) {
  if (!a.is_array() || a.size() < std::size_t(dim) || a.size() > 3) return false;
  for (const auto& x : a)
    if (!x.is_number() || !std::isfinite(x.get<double>())) return false;
  return true;
}

}  // namespace

ClientView::ClientView(const std::string& address, const std::string& token) : server_(address, token) {}

void ClientView::start(const Scene& scene, const guidance::WorkspaceMapping& mapping, const std::string& method,
                       const std::string& device, double max_force, double link_timeout_s) {
  scene_ = scene;
  mapping_ = mapping;
  method_ = method;
  device_ = device;
  max_force_ = max_force;
  link_timeout_s_ = link_timeout_s;
  last_.q = scene.init;
  server_.page("/client.html", "client.html");
  server_.page("/client.js", "client.js");
  server_.page("/view.css", "view.css");
  server_.page("/three.min.js", "three.min.js");
  server_.page("/OrbitControls.js", "OrbitControls.js");
  server_.page("/Projector.js", "Projector.js");
  server_.page("/SVGRenderer.js", "SVGRenderer.js");
  const std::string sj = sceneJson();
  server_.document("/scene.json", [sj] { return sj; });
  server_.live(
      "/live", 60, [this](std::uint64_t& cursor) { return frame(cursor); },
      [this](std::string_view m) { onMessage(m); });
  server_.start();
  spdlog::info("view on {}", server_.url());
}

void ClientView::stop() { server_.stop(); }

bool ClientView::takeMouse(ViewVec& q) noexcept {
  if (!mouse_.update()) return false;
  q = mouse_.front();
  return true;
}

void ClientView::channel(ViewChannel c) {
  auto fresh = std::make_shared<const ViewChannel>(std::move(c));
  {
    std::lock_guard<std::mutex> l(channel_mutex_);
    channel_.swap(fresh);
    ++channel_version_;
  }
}  // the old window is freed here, outside the lock

std::string ClientView::sceneJson() const {
  json j;
  j["name"] = scene_.name;
  j["dim"] = scene_.dim;
  j["space"] = toString(scene_.topology());
  if (scene_.topology() == Space::SE2) j["swing"] = robotSwing(scene_);  // the bar's reach from its origin
  j["lo"] = vec(scene_.lo);
  j["hi"] = vec(scene_.hi);
  j["init"] = vec(scene_.init);
  j["goal"] = vec(scene_.goal);
  j["robot_radius"] = robotRadius(scene_);
  j["method"] = method_;
  j["device"] = device_;
  j["max_force_n"] = max_force_;
  json obs = json::array();
  for (const auto& b : scene_.obstacles) {
    json o;
    o["name"] = b.name;
    o["pose"] = poseJson(b.pose);
    o["shapes"] = json::array();
    for (const auto& s : b.shapes) o["shapes"].push_back(shapeJson(s));
    obs.push_back(std::move(o));
  }
  j["obstacles"] = std::move(obs);
  return j.dump();
}

// View thread: the newest sample, and the channel when this connection has not seen it yet.
std::string ClientView::frame(std::uint64_t& cursor) {
  if (samples_.update()) last_ = samples_.front();
  const ViewSample& s = last_;
  std::uint64_t version = 0;
  std::shared_ptr<const ViewChannel> ch;
  {
    std::lock_guard<std::mutex> l(channel_mutex_);  // a pointer copy: the network thread never waits long
    version = channel_version_;
    ch = channel_;
  }
  if (ch && channel_json_version_ != version) {
    const ViewChannel& channel = *ch;
    json c;
    c["epoch"] = channel.epoch;
    c["window"] = channel.window;
    c["goal"] = vec(channel.goal);
    json cs = json::array();
    for (const auto& cell : channel.cells)
      cs.push_back({{"id", cell.id},
                    {"next", cell.next},
                    {"c", vec(cell.centre)},
                    {"s", vec(cell.size)},
                    {"u", std::isfinite(cell.potential) ? json(cell.potential) : json(nullptr)},
                    {"cls", toString(CellClass(cell.cls))}});
    c["cells"] = std::move(cs);
    c["path"] = json::array();
    for (const auto& p : channel.path) c["path"].push_back(vec(p));
    c["balls"] = json::array();
    for (const auto& [b, w] : channel.balls) c["balls"].push_back({{"c", vec(b)}, {"w", w}});
    c["moved"] = json::array();
    for (const auto& [i, T] : channel.moved) c["moved"].push_back({{"index", i}, {"pose", poseJson(T)}});
    channel_json_ = c.dump(-1, ' ', false, json::error_handler_t::replace);
    channel_json_version_ = version;
    cells_ = channel.cells;
  }
  const std::vector<ViewCell>& cells = cells_;
  // The cell the user is in, for every method (channels also has the state machine's own).
  std::int32_t located = -1;
  const ViewCell* nextCell = nullptr;
  for (const auto& c : cells) {
    bool in = true;
    for (int a = 0; a < scene_.dim; ++a) in = in && std::abs(s.q[a] - c.centre[a]) <= 0.5 * c.size[a];
    if (in && (located < 0 || c.cls != std::uint8_t(CellClass::Obstacle))) located = c.id;
  }
  const std::int32_t current = method_ == "channels" ? s.cell : located;
  std::int32_t next = -1;
  if (method_ == "channels") {
    next = s.next;
  } else {
    for (const auto& c : cells)
      if (c.id == located) next = c.next;
  }
  for (const auto& c : cells)
    if (c.id == next) nextCell = &c;
  const double rtt = rtt_ms_.load(std::memory_order_relaxed), quality = quality_.load(std::memory_order_relaxed);
  json j;
  j["tick"] = s.tick;
  j["t"] = s.t_s;
  j["valid"] = s.valid;
  j["q"] = vec(s.q);
  // SE2 without torque: the heading shown to the user (radians), else null.
  j["target_heading"] = std::isfinite(s.target_heading) ? json(s.target_heading) : json(nullptr);
  if (s.contact) j["d"] = vec(s.device);
  j["f"] = vec(s.force);
  j["gain"] = s.gain;
  j["link"] = linkState(s, quality, rtt, link_timeout_s_);
  j["fade"] = toString(FadeReason(s.fade));
  j["rtt_ms"] = rtt;
  j["quality"] = quality;
  j["state"] = guidance::toString(guidance::GuidanceState(s.state));
  j["cell"] = current;
  j["located"] = located;
  j["next"] = next;
  j["index"] = method_ == "channels" ? -1 : s.cell;  // the ball or path segment
  j["next_centre"] = nextCell ? vec(nextCell->centre) : json(nullptr);
  json lp = json::array();
  for (int k = 0; k < s.local_path_count && k < int(s.local_path.size()); ++k) lp.push_back(vec(s.local_path[k]));
  j["local_path"] = std::move(lp);
  j["epoch"] = s.epoch;
  j["window"] = s.window;
  j["collisions"] = s.collisions;
  j["completed"] = s.completed;
  std::string out = j.dump(-1, ' ', false, json::error_handler_t::replace);
  if (cursor != version && !channel_json_.empty()) {
    cursor = version;
    out.pop_back();  // the closing brace
    out += ",\"channel\":" + channel_json_ + "}";
  }
  return out;
}

// View thread: what a page says it drew, and the mouse.
void ClientView::onMessage(std::string_view text) {
  const json m = json::parse(text, nullptr, false);
  if (m.is_discarded() || !m.is_object()) {
    ++bad_messages_;
    return;
  }
  if (m.contains("mouse")) {
    if (device_ != "mouse" || !finitePoint(m["mouse"], scene_.dim)) {
      ++bad_messages_;
    } else {
      takeMousePoint(m["mouse"]);
    }
  }
  if (m.contains("rendered")) {
    if (!m["rendered"].is_number_unsigned() || !m.contains("q") || !finitePoint(m["q"], 3)) {
      ++bad_messages_;
    } else {
      takeRendered(m);
    }
  }
}

void ClientView::takeMousePoint(const json& point) {
  {
    ViewVec q = scene_.init;
    for (std::size_t a = 0; a < point.size(); ++a) q[long(a)] = point[a].get<double>();
    if (scene_.dim == 2) q.z() = mapping_.height;
    for (int a = 0; a < scene_.dim; ++a) q[a] = std::clamp(q[a], scene_.lo[a], scene_.hi[a]);
    mouse_.back() = q;
    mouse_.publish();
    ++mouse_moves_;
  }
}

void ClientView::takeRendered(const json& m) {
  {
    pages_rendered_ = std::max(pages_rendered_.load(), m["rendered"].get<std::uint64_t>());
    ViewVec q = ViewVec::Zero();
    for (std::size_t a = 0; a < m["q"].size(); ++a) q[long(a)] = m["q"][a].get<double>();
    if (!have_first_) {
      first_q_ = q;
      have_first_ = true;
    }
    marker_travel_ = std::max(marker_travel_.load(), (q - first_q_).norm());
    if (m.contains("cell") && m["cell"].is_number_integer() && m["cell"].get<std::int64_t>() >= 0 &&
        m["cell"].get<std::int64_t>() <= std::numeric_limits<std::int32_t>::max() && cells_shown_.size() < 100000)
      cells_shown_.insert(std::int32_t(m["cell"].get<std::int64_t>()));
    cells_shown_count_ = cells_shown_.size();
  }
}

nlohmann::json ClientView::report() const {
  const auto c = server_.counters();
  return {{"url", server_.address()},  // never the token: reports are kept and shared
          {"token", server_.needsToken()},
          {"device", device_},
          {"requests", c.requests},
          {"live_streams", c.live_opened},
          {"frames_sent", c.frames_sent},
          {"frames_skipped", c.frames_skipped},
          {"frames_rendered", pages_rendered_.load()},
          {"marker_travel", marker_travel_.load()},
          {"cells_shown", cells_shown_count_.load()},
          {"mouse_moves", mouse_moves_.load()},
          {"bad_messages", bad_messages_.load()}};
}

}  // namespace ariadne::client
