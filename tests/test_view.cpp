// The live view end to end: a real server and a simulated client with --view, the page
// opened in headless Chromium, checked over the DevTools protocol while the session runs, and a
// screenshot saved (ARIADNE_SCREENSHOT_DIR). Label view.
#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <cmath>
#include <filesystem>
#include <set>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "ariadne/wire/convert.h"
#include "browser.h"
#include "split_support.h"

namespace ariadne::test {
namespace {

const std::string kShots = ARIADNE_SCREENSHOT_DIR;

// The URL a process prints on the line "<prefix> http://...".
std::string urlFrom(const Process& p, const std::string& prefix) {
  const std::string line = p.waitFor(prefix + " http://", 20);
  if (line.empty()) return "";
  return line.substr(line.find("http://"));
}

void saveShot(Browser& b, const std::string& name) {
  const std::string png = b.screenshot();
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_GT(png.size(), 10000u) << "a screenshot this small is a blank page";
  std::filesystem::create_directories(kShots);
  std::ofstream(std::filesystem::path(kShots) / name, std::ios::binary) << png;
}

double distance(const nlohmann::json& a, const nlohmann::json& b) {
  double s = 0;
  for (std::size_t k = 0; k < 3; ++k) s += std::pow(a[k].get<double>() - b[k].get<double>(), 2);
  return std::sqrt(s);
}

struct Watched {
  double travel = 0;
  std::set<int> cells;
  std::uint64_t frames_first = 0, frames_last = 0;
  std::set<std::string> links, renderers;
};

// Samples what the page drew every 200 ms until `enough` says so, or for at most `seconds` (a
// bound, not a speed limit: under a sanitizer the session starts slower).
template <class Enough>
Watched watch(Browser& b, double seconds, Enough enough) {
  Watched w;
  nlohmann::json first;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    const auto s = b.eval(
        "({frames: ariadneView.frames, q: ariadneView.drawn.q, cell: ariadneView.drawn.cell, "
        "renderer: ariadneView.renderer, link: document.getElementById('link').textContent})");
    if (s["q"].is_array()) {
      if (first.is_null()) {
        first = s["q"];
        w.frames_first = s["frames"];
      }
      w.travel = std::max(w.travel, distance(s["q"], first));
      if (s["cell"].get<int>() >= 0) w.cells.insert(s["cell"].get<int>());
      w.frames_last = s["frames"];
      w.links.insert(s["link"].get<std::string>());
      w.renderers.insert(s["renderer"].get<std::string>());
      if (enough(w)) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return w;
}

// The page draws the user moving through the channel, the current cell changing, at screen
// rate; the client's own report says the same of what the page told it it drew.
void liveViewOf(const std::string& scene, const std::string& shot, double minTravel) {
  Server s("udp", "view-" + shot, 0, scene);
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("client");
  auto c = client(s, shot, {"--view", "127.0.0.1:0", "--seconds", "9", "--json", report});
  const std::string url = urlFrom(c, "view on");
  ASSERT_FALSE(url.empty()) << c.output();
  Browser b(shot);
  b.open(url);
  const Watched w = watch(b, 7, [&](const Watched& x) {
    return x.travel >= minTravel && x.cells.size() >= 2 && x.frames_last - x.frames_first >= 40 &&
           x.links.count("link fresh");
  });
  saveShot(b, shot + ".png");
  EXPECT_GE(w.travel, minTravel) << "the user marker did not move";
  EXPECT_GE(w.cells.size(), 2u) << "the current cell never changed";
  EXPECT_GE(w.frames_last - w.frames_first, 40u) << "not drawing at screen rate";
  EXPECT_TRUE(w.links.count("link fresh")) << (w.links.empty() ? "the page drew nothing" : *w.links.begin());
  ASSERT_EQ(c.wait(30), 0) << c.output();
  const auto j = readJson(report);
  const auto& v = j["view"];
  EXPECT_GE(v["live_streams"].get<int>(), 1);
  EXPECT_GE(v["frames_sent"].get<int>(), 120);  // 60 Hz for the seconds the page was open
  EXPECT_GE(v["frames_rendered"].get<int>(), 40);
  EXPECT_GE(v["cells_shown"].get<int>(), 2);
  EXPECT_GE(v["marker_travel"].get<double>(), minTravel);
  EXPECT_EQ(v["bad_messages"], 0);
  EXPECT_EQ(j["loop"]["out_of_window_ticks"], 0) << "the view disturbed the loop's prefetch";
  s.proc->signal(SIGINT);
  EXPECT_EQ(s.proc->wait(10), 0);
}

TEST(View, TwoDimensionalSceneDrawsTheUserMovingAndTheCurrentCellChanging) {
  liveViewOf("maze2d.xml", "view-2d", 0.05);
}

// SE2 is drawn flat, the robot's heading on it and, on a device without torque, the heading to
// turn to; the page's frames carry both as the bar turns through the doorway.
TEST(View, AnSe2SceneIsDrawnFlatWithTheHeadingAndTheHeadingToTurnTo) {
  Server s("udp", "view-se2", 0, "doorway_se2.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  auto c = client(s, "view-se2", {"--device-options", "turning,no-torque", "--view", "127.0.0.1:0", "--seconds", "9"});
  const std::string url = urlFrom(c, "view on");
  ASSERT_FALSE(url.empty()) << c.output();
  Browser b("view-se2");
  b.open(url);
  double turned = 0;
  int targets = 0;
  std::string renderer;
  for (int k = 0; k < 40 && (turned < 0.5 || targets < 3); ++k) {
    const auto d = b.eval("({q: ariadneView.drawn.q, t: ariadneView.drawn.target_heading, r: ariadneView.renderer})");
    if (d["q"].is_array()) {
      turned = std::max(turned, std::fabs(d["q"][2].get<double>() - 1.570796));
      targets += d["t"].is_number();
      renderer = d["r"].get<std::string>();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  saveShot(b, "view-se2.png");
  EXPECT_EQ(renderer, "2d");
  EXPECT_GT(turned, 0.5) << "the drawn heading never turned";
  EXPECT_GE(targets, 3) << "no heading to turn to was drawn";
  ASSERT_EQ(c.wait(30), 0) << c.output();
}

TEST(View, ThreeDimensionalSceneDrawsTheUserMovingAndTheCameraOrbits) {
  Server s("udp", "view-3d", 0, "hole3d.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("client");
  // hole3d takes the simulated operator 1.5 s: new goals keep the user going through the hole.
  auto c = client(s, "view-3d",
                  {"--view", "127.0.0.1:0", "--seconds", "14", "--goal-at", "2.5:0.2,0.2,0.15", "--goal-at",
                   "5.5:0.8,0.8,0.85", "--goal-at", "8.5:0.2,0.2,0.15", "--json", report});
  const std::string url = urlFrom(c, "view on");
  ASSERT_FALSE(url.empty()) << c.output();
  Browser b("view-3d", 960, 640);
  b.open(url);
  const Watched w = watch(b, 7, [](const Watched& x) {
    return x.travel >= 0.1 && x.cells.size() >= 2 && x.frames_last - x.frames_first >= 10;
  });
  EXPECT_GE(w.travel, 0.1);
  EXPECT_GE(w.cells.size(), 2u);
  // Without a GPU, WebGL runs in software (or the page draws with SVG): slower than the screen.
  EXPECT_GE(w.frames_last - w.frames_first, 10u);
  ASSERT_EQ(w.renderers.size(), 1u);
  const std::string renderer = *w.renderers.begin();
  EXPECT_TRUE(renderer == "webgl" || renderer == "svg") << renderer;
  saveShot(b, "view-3d.png");
  // Orbit: a drag across the stage turns the camera about the scene's centre.
  const auto before = b.eval("ariadneView.draw.camera.position.toArray()");
  b.drag(300, 400, 500, 300);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto after = b.eval("ariadneView.draw.camera.position.toArray()");
  EXPECT_GT(distance(before, after), 0.05) << before << " " << after;
  const double r0 = b.eval("ariadneView.draw.camera.position.distanceTo(ariadneView.draw.controls.target)");
  EXPECT_GT(r0, 0.1);
  // The same scene without WebGL: the SVG renderer draws it.
  b.open(url + "?renderer=svg");
  const Watched svg = watch(b, 4, [](const Watched& x) { return x.frames_last - x.frames_first >= 3; });
  EXPECT_EQ(svg.renderers, std::set<std::string>{"svg"});
  EXPECT_GE(svg.frames_last - svg.frames_first, 3u);
  EXPECT_GE(b.eval("document.querySelectorAll('#stage svg path').length").get<int>(), 10) << "an empty drawing";
  ASSERT_EQ(c.wait(30), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_GE(j["view"]["cells_shown"].get<int>(), 2);
  EXPECT_GE(j["view"]["marker_travel"].get<double>(), 0.1);
  EXPECT_GE(j["model_epochs"].get<int>(), 2) << "the page saw one plan only";
  s.proc->signal(SIGINT);
  EXPECT_EQ(s.proc->wait(10), 0);
}

TEST(View, ServerOverviewListsEverySessionWithItsMethodAndLink) {
  Server s("udp", "overview", 0, "maze2d.xml", false, {"--view", "127.0.0.1:0"});
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string url = urlFrom(*s.proc, "overview on");
  ASSERT_FALSE(url.empty()) << s.proc->output();
  auto a = client(s, "overview-channels", {"--method", "channels", "--seconds", "8"});
  auto c = client(s, "overview-balls", {"--method", "balls", "--seconds", "8"});
  Browser b("overview");
  b.open(url);
  nlohmann::json sessions;
  for (int k = 0; k < 50; ++k) {
    sessions = b.eval("ariadneOverview.sessions");
    bool measured = sessions.is_array() && sessions.size() == 2;
    for (const auto& x : sessions) measured = measured && x["rtt_ms"].is_number() && x["link_quality"].is_number();
    if (measured) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(sessions.size(), 2u) << sessions;
  std::set<std::string> methods;
  for (const auto& x : sessions) {
    methods.insert(x["method"].get<std::string>());
    EXPECT_EQ(x["scene"], "maze2d");
    EXPECT_EQ(x["client"], "ariadne-client");
    EXPECT_TRUE(x["rtt_ms"].is_number()) << x;
    EXPECT_GT(x["rtt_ms"].get<double>(), 0.0);
    EXPECT_LE(x["link_quality"].get<double>(), 1.0);
    EXPECT_GT(x["poses"].get<int>(), 0);
  }
  EXPECT_EQ(methods, (std::set<std::string>{"channels", "balls"}));
  EXPECT_EQ(b.eval("document.querySelectorAll('#rows tr').length"), 2);
  saveShot(b, "overview.png");
  EXPECT_EQ(a.wait(30), 0) << a.output();
  EXPECT_EQ(c.wait(30), 0) << c.output();
  // Closed sessions leave the page.
  for (int k = 0; k < 30 && !b.eval("ariadneOverview.sessions").empty(); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(b.eval("ariadneOverview.sessions").empty());
  s.proc->signal(SIGINT);
  EXPECT_EQ(s.proc->wait(10), 0);
}

// "Try it without a device": the page's mouse moves the user; the force is computed and shown.
TEST(View, MouseDrivesTheUserWhereThePageDragsItAndTheForceIsShown) {
  Server s("udp", "mouse", 0, "maze2d.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("client");
  auto argv = clientArgs(s, {"--view", "127.0.0.1:0", "--seconds", "6", "--json", report});
  argv[2] = "mouse";  // --device
  Process c(argv, (tempDir() / "client-mouse.log").string());
  const std::string url = urlFrom(c, "view on");
  ASSERT_FALSE(url.empty()) << c.output();
  Browser b("mouse");
  b.open(url);
  bool ready = false;
  for (int k = 0; k < 50 && !(ready = b.eval("!!(ariadneView.last && ariadneView.channel)").get<bool>()); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(ready) << "the page got no frame or no window";
  // CSS pixels of scene points, from the page's own transform.
  const auto px = [&](double x, double y) {
    return b.eval(
        "(() => { const d = ariadneView.draw, r = d.canvas.getBoundingClientRect(), k = devicePixelRatio || 1;"
        " return [r.left + d.X(" +
        std::to_string(x) + ") / k, r.top + d.Y(" + std::to_string(y) + ") / k]; })()");
  };
  // From the start (0.5, 0.5) a little way along the corridor, and back.
  const auto p0 = px(0.5, 0.5), p1 = px(0.56, 0.5);
  b.drag(p0[0], p0[1], p1[0], p1[1], 12);
  nlohmann::json q;
  double force = 0;  // the largest the page was sent while the user sat off the local path
  for (int k = 0; k < 30; ++k) {
    q = b.eval("ariadneView.last.q");
    force = std::max(force, b.eval("Math.hypot(...ariadneView.last.f)").get<double>());
    if (std::abs(q[0].get<double>() - 0.56) < 0.005 && force > 0.05) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_NEAR(q[0].get<double>(), 0.56, 0.005) << q;
  EXPECT_NEAR(q[1].get<double>(), 0.5, 0.005) << q;
  EXPECT_GT(force, 0.05) << "no guiding force shown for a user pulled off the channel";
  EXPECT_EQ(b.eval("document.getElementById('device').textContent"), "mouse (no force felt)");
  saveShot(b, "view-mouse.png");
  ASSERT_EQ(c.wait(30), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_EQ(j["device"], "mouse");
  EXPECT_GE(j["view"]["mouse_moves"].get<int>(), 3);
  EXPECT_NEAR(j["end"][0].get<double>(), 0.56, 0.005) << j["end"];
  EXPECT_NEAR(j["end"][1].get<double>(), 0.5, 0.005) << j["end"];
  EXPECT_GT(j["peak_force_n"].get<double>(), 0.0) << "no force computed while the mouse moved off the local path";
  s.proc->signal(SIGINT);
  EXPECT_EQ(s.proc->wait(10), 0);
}

namespace {
// The server overview's /sessions.json, from the port its "overview on" line names.
nlohmann::json sessionsJson(std::uint16_t port) {
  namespace http = boost::beast::http;
  boost::asio::io_context io;
  boost::beast::tcp_stream st(io);
  st.connect(boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req{http::verb::get, "/sessions.json", 11};
  req.set(http::field::host, "127.0.0.1");
  http::write(st, req);
  boost::beast::flat_buffer buf;
  http::response<http::string_body> res;
  http::read(st, buf, res);
  return nlohmann::json::parse(res.body());
}

// The overview's port, from the server's "overview on" line (0: none said).
std::uint16_t overviewPort(const Server& s) {
  const std::string url = urlFrom(*s.proc, "overview on");
  return url.empty() ? 0 : std::uint16_t(std::stoi(url.substr(url.rfind(':') + 1)));
}
}  // namespace

// A client may name itself with anything: a long name cut inside a character once made the
// overview's JSON throw on the server's network thread and end the server.
TEST(View, OverviewSurvivesAClientNameCutInsideACharacter) {
  Server s("udp", "utf8", 0, "maze2d.xml", true, {"--view", "127.0.0.1:0"});
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::uint16_t port = overviewPort(s);
  ASSERT_NE(port, 0) << s.proc->output();
  auto get = [port] { return sessionsJson(port); };
  get();  // a page looks: the server keeps the overview current from now on
  auto peer = s.peer();
  wire::HelloParams p = scriptedHello();
  p.client_name = std::string(63, 'a') + "\xc3\xa9" + "tail";  // byte 64 is inside the é
  wire::HelloAttempt attempt(p, std::nullopt);                 // insecure: no key
  ASSERT_EQ(wire::runAttempt(*peer, attempt, 5).kind, wire::Answer::Kind::Welcome);
  nlohmann::json j;
  for (int k = 0; k < 50; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    j = get();
    if (!j["sessions"].empty()) break;
  }
  ASSERT_EQ(j["sessions"].size(), 1u) << j;
  EXPECT_EQ(j["sessions"][0]["client"], std::string(63, 'a'));
  EXPECT_TRUE(j["sessions"][0]["slice_rpy"].is_null()) << j;  // R2: no slice
  s.proc->signal(SIGINT);
  EXPECT_EQ(s.proc->wait(10), 0) << s.proc->output();
}

// An SE3 session's row names the slice its plan is at: init's, then where its object turned.
TEST(View, TheOverviewNamesAnSe3SessionsSlice) {
  Server s("udp", "slice", 0, "peg_se3.xml", true, {"--view", "127.0.0.1:0"});
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::uint16_t port = overviewPort(s);
  ASSERT_NE(port, 0) << s.proc->output();
  sessionsJson(port);  // a page looks: the server keeps the overview current from now on
  const Scene scene = loadScene(kScenes + "/peg_se3.xml");
  const Eigen::Matrix3d upright = rpyRotation(scene.init_rpy);
  const Eigen::Matrix3d yawed = Eigen::AngleAxisd(0.14, Eigen::Vector3d::UnitZ()).toRotationMatrix() * upright;
  auto peer = s.peer();
  wire::HelloAttempt attempt(scriptedHello(), std::nullopt);  // insecure: no key
  const wire::Answer a = wire::runAttempt(*peer, attempt, 5);
  ASSERT_EQ(a.kind, wire::Answer::Kind::Welcome);
  wire::SecureLink link;
  link.setSession(a.session);
  // The row's slice as a rotation, once it is `want` (to 1e-6), within `seconds`.
  const auto sliceBecomes = [&](const Eigen::Matrix3d& want, double seconds, std::int64_t& t) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    nlohmann::json j;
    while (std::chrono::steady_clock::now() < until) {
      wire::Envelope e;
      e.mutable_pose()->set_device_time_ns(++t);
      wire::toWire(e.mutable_pose()->mutable_position(), scene.init);
      e.mutable_pose()->set_cell(-1);
      wire::toWire(e.mutable_pose()->mutable_orientation(), Eigen::Quaterniond(want));
      peer->send(wire::Stream::Pose, link.pack(e));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      j = sessionsJson(port);
      if (j["sessions"].size() != 1 || !j["sessions"][0]["slice_rpy"].is_array()) continue;
      const auto& r = j["sessions"][0]["slice_rpy"];
      const Eigen::Matrix3d at = rpyRotation({r[0].get<double>(), r[1].get<double>(), r[2].get<double>()});
      if (at.isApprox(want, 1e-6)) return true;
    }
    ADD_FAILURE() << "the overview's slice never became the one asked for: " << j;
    return false;
  };
  std::int64_t t = 0;
  EXPECT_TRUE(sliceBecomes(upright, 10, t));
  EXPECT_TRUE(sliceBecomes(yawed, 10, t));
  s.proc->signal(SIGINT);
  EXPECT_EQ(s.proc->wait(10), 0) << s.proc->output();
}

TEST(View, BadViewOptionsAreRefusedWithTheReason) {
  auto r = run(kBin + "/ariadne-client --server 127.0.0.1:9 --insecure --view nonsense");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--view"), std::string::npos) << r.out;
  r = run(kBin + "/ariadne-client --server 127.0.0.1:9 --insecure --device mouse");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--device mouse needs --view"), std::string::npos) << r.out;
  r = run(kBin + "/ariadne-client --server 127.0.0.1:9 --insecure --device glove --view 127.0.0.1:0");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--device"), std::string::npos) << r.out;
  // A port already taken: a clear error, exit 1, for both tools.
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor taken(io, {boost::asio::ip::make_address("127.0.0.1"), 0});
  const std::string busy = "127.0.0.1:" + std::to_string(taken.local_endpoint().port());
  r = run(kBin + "/ariadne-client --server 127.0.0.1:9 --insecure --view " + busy);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("cannot listen"), std::string::npos) << r.out;
  r = run(kBin + "/ariadne-server --scene " + kScenes + "/maze2d.xml --listen 127.0.0.1:0 --insecure --view " + busy);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("cannot listen"), std::string::npos) << r.out;
  r = run(kBin + "/ariadne-server --scene " + kScenes + "/maze2d.xml --listen 127.0.0.1:0 --insecure --view 127.0.0.1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--view"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace ariadne::test
