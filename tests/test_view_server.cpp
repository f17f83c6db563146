// The view's parts on real loopback sockets: the web server (pages, documents, live WebSocket
// streams, errors, stop) and the client view's frames and page messages.
#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <atomic>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "ariadne/view/view_server.h"
#include "client_view.h"

namespace ariadne {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;
using view::ViewServer;

struct Reply {
  unsigned status = 0;
  std::string type, body;
};

Reply get(std::uint16_t port, const std::string& target, http::verb verb = http::verb::get,
          const std::string& host = "127.0.0.1") {
  boost::asio::io_context io;
  beast::tcp_stream s(io);
  s.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, host);
  req.prepare_payload();
  http::write(s, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(s, b, res);
  return {res.result_int(), std::string(res[http::field::content_type]), res.body()};
}

struct Live {
  boost::asio::io_context io;
  websocket::stream<tcp::socket> ws{io};
  Live(std::uint16_t port, const std::string& path, const std::string& origin = "") {
    ws.next_layer().connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
    if (!origin.empty())
      ws.set_option(websocket::stream_base::decorator(
          [origin](websocket::request_type& r) { r.set(http::field::origin, origin); }));
    ws.handshake("127.0.0.1:" + std::to_string(port), path);
  }
  std::string read() {
    beast::flat_buffer b;
    ws.read(b);
    return beast::buffers_to_string(b.data());
  }
  void send(const std::string& text) {
    ws.text(true);
    ws.write(boost::asio::buffer(text));
  }
};

std::string fileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(ViewServer, ServesBuiltInPagesDocumentsAndRefusesTheRest) {
  ViewServer v("127.0.0.1:0");
  v.page("/client.html", "client.html");
  v.page("/three.min.js", "three.min.js");
  int made = 0;
  v.document("/doc.json", [&made] { return "{\"made\":" + std::to_string(++made) + "}"; });
  v.start();
  ASSERT_GT(v.port(), 0);
  EXPECT_EQ(v.url(), "http://127.0.0.1:" + std::to_string(v.port()) + "/");

  const Reply root = get(v.port(), "/");
  EXPECT_EQ(root.status, 200u);
  EXPECT_EQ(root.type, "text/html; charset=utf-8");
  EXPECT_EQ(root.body, std::string(view::findAsset("client.html")->body));
  EXPECT_NE(root.body.find("/client.js"), std::string::npos);
  // three.js goes in byte for byte as Debian ships it.
  const Reply three = get(v.port(), "/three.min.js?v=1");
  EXPECT_EQ(three.status, 200u);
  EXPECT_EQ(three.type, "text/javascript; charset=utf-8");
  EXPECT_EQ(three.body, fileText(std::string(ARIADNE_THREE_DIR) + "/three.min.js"));
  // Documents are made per request.
  EXPECT_EQ(get(v.port(), "/doc.json").body, "{\"made\":1}");
  const Reply d = get(v.port(), "/doc.json");
  EXPECT_EQ(d.body, "{\"made\":2}");
  EXPECT_EQ(d.type, "application/json");
  const Reply missing = get(v.port(), "/etc/passwd");
  EXPECT_EQ(missing.status, 404u);
  EXPECT_NE(missing.body.find("/etc/passwd"), std::string::npos);
  EXPECT_EQ(get(v.port(), "/", http::verb::post).status, 405u);
  const auto c = v.counters();
  EXPECT_EQ(c.requests, 6u);
  EXPECT_EQ(c.not_found, 1u);
}

TEST(ViewServer, LiveStreamKeepsACursorPerConnectionAndHandsOnThePagesMessages) {
  ViewServer v("127.0.0.1:0");
  std::mutex m;
  std::vector<std::string> got;
  int frames = 0;
  v.live(
      "/live", 200,
      [&frames](std::uint64_t& cursor) {
        const bool first = cursor == 0;
        cursor = 7;
        return nlohmann::json{{"n", ++frames}, {"first", first}}.dump();
      },
      [&](std::string_view s) {
        std::lock_guard<std::mutex> l(m);
        got.emplace_back(s);
      });
  v.start();
  Live a(v.port(), "/live");
  const auto f1 = nlohmann::json::parse(a.read()), f2 = nlohmann::json::parse(a.read());
  EXPECT_TRUE(f1["first"].get<bool>());  // the cursor is the connection's own
  EXPECT_FALSE(f2["first"].get<bool>());
  EXPECT_GT(f2["n"].get<int>(), f1["n"].get<int>());
  Live b(v.port(), "/live");
  EXPECT_TRUE(nlohmann::json::parse(b.read())["first"].get<bool>());
  a.send("{\"hello\":1}");
  for (int k = 0; k < 200; ++k) {
    {
      std::lock_guard<std::mutex> l(m);
      if (!got.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  {
    std::lock_guard<std::mutex> l(m);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0], "{\"hello\":1}");
  }
  // A live path is not a page, and an upgrade elsewhere is refused.
  EXPECT_EQ(get(v.port(), "/live").status, 404u);
  EXPECT_THROW(Live(v.port(), "/elsewhere"), boost::system::system_error);
  const auto c = v.counters();
  EXPECT_EQ(c.live_opened, 2u);
  EXPECT_GE(c.frames_sent, 3u);
  EXPECT_EQ(c.messages, 1u);
  // stop() ends the streams: the page's read fails instead of hanging.
  v.stop();
  beast::error_code ec;
  beast::flat_buffer buf;
  for (int k = 0; k < 1000 && !ec; ++k) a.ws.read(buf, ec);
  EXPECT_TRUE(ec);
}

TEST(ViewServer, AddressesThatAreNotHostPortOrAreTakenAreRefused) {
  EXPECT_THROW(ViewServer("localhost"), std::invalid_argument);
  EXPECT_THROW(ViewServer("127.0.0.1:99999"), std::invalid_argument);
  ViewServer first("127.0.0.1:0");
  try {
    ViewServer second("127.0.0.1:" + std::to_string(first.port()));
    FAIL() << "bound a taken port";
  } catch (const view::ViewError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen"), std::string::npos) << e.what();
  }
  try {
    ViewServer v6("[::1]:0");
    EXPECT_EQ(v6.url(), "http://[::1]:" + std::to_string(v6.port()) + "/");
  } catch (const view::ViewError& e) {  // a host without IPv6: nothing to check
    std::cerr << "no IPv6 loopback here: " << e.what() << "\n";
  }
}

// DNS rebinding and other sites in the same browser: requests naming a foreign host, and live
// streams opened from a foreign origin, are refused on a loopback view.
TEST(ViewServer, ForeignHostsAndOriginsAreRefused) {
  ViewServer v("127.0.0.1:0");
  v.page("/client.html", "client.html");
  v.live(
      "/live", 50, [](std::uint64_t&) { return std::string("{}"); }, nullptr);
  v.start();
  const std::string port = std::to_string(v.port());
  EXPECT_EQ(get(v.port(), "/", http::verb::get, "127.0.0.1:" + port).status, 200u);
  EXPECT_EQ(get(v.port(), "/", http::verb::get, "localhost:" + port).status, 200u);
  EXPECT_EQ(get(v.port(), "/", http::verb::get, "evil.example:" + port).status, 403u);
  EXPECT_EQ(get(v.port(), "/", http::verb::get, "").status, 403u);
  Live own(v.port(), "/live", "http://127.0.0.1:" + port);
  EXPECT_EQ(own.read(), "{}");
  EXPECT_THROW(Live(v.port(), "/live", "http://evil.example"), boost::system::system_error);
  EXPECT_EQ(v.counters().refused, 3u);
}

// A page that sends more than a page ever would is cut off; the view goes on for the others.
TEST(ViewServer, OversizedMessagesCloseOnlyTheirOwnStream) {
  ViewServer v("127.0.0.1:0");
  std::atomic<int> got{0};
  v.live(
      "/live", 50, [](std::uint64_t&) { return std::string("{}"); }, [&got](std::string_view) { ++got; });
  v.start();
  Live big(v.port(), "/live"), fine(v.port(), "/live");
  beast::error_code ec;
  const std::string huge(64 * 1024, 'x');
  big.ws.text(true);
  big.ws.write(boost::asio::buffer(huge), ec);  // the view may cut it off while it is still being sent
  ec = {};
  beast::flat_buffer buf;
  for (int k = 0; k < 1000 && !ec; ++k) big.ws.read(buf, ec);
  EXPECT_TRUE(ec) << "an oversized message did not close its stream";
  fine.send("{}");
  EXPECT_EQ(fine.read(), "{}");
  for (int k = 0; k < 200 && got == 0; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(got, 1);
}

// --- the client's view: frames from the loop's samples and the network thread's windows ---

Scene squareScene() {
  Scene s;
  s.name = "square";
  s.dim = 2;
  s.lo = {0, 0, 0};
  s.hi = {1, 1, 0};
  s.init = {0.1, 0.1, 0};
  s.goal = {0.9, 0.9, 0};
  return s;
}

client::ViewChannel twoCells() {
  client::ViewChannel c;
  c.epoch = 3;
  c.window = 1;
  c.goal = {0.9, 0.9, 0};
  client::ViewCell a, b;
  a.id = 10;
  a.next = 11;
  a.centre = {0.25, 0.25, 0};
  a.size = {0.5, 0.5, 0};
  a.potential = 2;
  b.id = 11;
  b.next = -1;
  b.centre = {0.75, 0.25, 0};
  b.size = {0.5, 0.5, 0};
  b.potential = 1;
  c.cells = {a, b};
  c.balls = {{a.centre, 0.5}, {b.centre, 0.5}};
  return c;
}

TEST(ClientView, FramesCarryTheSampleAndTheWindowOnlyWhenItChanged) {
  client::ClientView v("127.0.0.1:0");
  guidance::WorkspaceMapping m;
  m.dim = 2;
  v.start(squareScene(), m, "balls", "sim", 3.3, 0.1);
  Live page(std::uint16_t(std::stoi(v.url().substr(v.url().rfind(':') + 1))), "/live");
  auto& s = v.sample();
  s.q = {0.7, 0.2, 0};
  s.cell = 0;  // ball 0
  s.gain = 0.5;
  s.link_up = false;
  s.valid = true;
  v.publish();
  v.channel(twoCells());
  nlohmann::json f, channel;
  for (int k = 0; k < 100; ++k) {  // the first frames may predate the sample or the window
    f = nlohmann::json::parse(page.read());
    if (f.contains("channel")) channel = f["channel"];
    if (f["valid"].get<bool>() && !channel.is_null() && f["located"] != -1) break;
  }
  ASSERT_FALSE(channel.is_null()) << f;
  EXPECT_EQ(channel["cells"].size(), 2u);
  EXPECT_EQ(channel["balls"].size(), 2u);
  EXPECT_EQ(f["located"], 11);  // (0.7, 0.2) lies in the second cell
  EXPECT_EQ(f["cell"], 11);     // balls: the highlighted cell is the located one
  EXPECT_EQ(f["index"], 0);
  EXPECT_EQ(f["next"], -1);  // the goal cell descends nowhere
  EXPECT_EQ(f["link"], "fading");
  EXPECT_DOUBLE_EQ(f["q"][0].get<double>(), 0.7);
  // The same window is not sent again; a new one is.
  const auto g = nlohmann::json::parse(page.read());
  EXPECT_FALSE(g.contains("channel"));
  v.channel(twoCells());
  bool again = false;
  for (int k = 0; k < 100 && !again; ++k) again = nlohmann::json::parse(page.read()).contains("channel");
  EXPECT_TRUE(again);
  // What the page says it drew; a mouse from a page is refused without --device mouse.
  page.send(R"({"rendered": 10, "q": [0.1, 0.1, 0], "cell": 10})");
  page.send(R"({"rendered": 20, "q": [0.4, 0.1, 0], "cell": 11})");
  page.send(R"({"mouse": [0.5, 0.5]})");
  page.send("not json");
  page.send(R"({"rendered": 30, "q": [0.1]})");  // too few coordinates
  for (int k = 0; k < 200 && v.report()["bad_messages"].get<int>() < 3; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  v.stop();
  const auto r = v.report();
  EXPECT_EQ(r["frames_rendered"], 20);
  EXPECT_NEAR(r["marker_travel"].get<double>(), 0.3, 1e-12);
  EXPECT_EQ(r["cells_shown"], 2);
  EXPECT_EQ(r["mouse_moves"], 0);
  EXPECT_EQ(r["bad_messages"], 3);
}

// Every script and style the page loads is served by the client's view (the SVG fallback's too).
TEST(ClientView, EveryFileThePageLoadsIsServed) {
  client::ClientView v("127.0.0.1:0");
  guidance::WorkspaceMapping m;
  v.start(squareScene(), m, "channels", "sim", 3.3, 0.1);
  const auto port = std::uint16_t(std::stoi(v.url().substr(v.url().rfind(':') + 1)));
  const std::string page = get(port, "/").body;
  int refs = 0;
  for (const std::string attr : {"src=\"", "href=\""}) {
    for (std::size_t at = page.find(attr); at != std::string::npos; at = page.find(attr, at + 1)) {
      const std::size_t from = at + attr.size(), to = page.find('"', from);
      const std::string ref = page.substr(from, to - from);
      const Reply r = get(port, ref);
      EXPECT_EQ(r.status, 200u) << ref;
      EXPECT_FALSE(r.body.empty()) << ref;
      ++refs;
    }
  }
  EXPECT_EQ(refs, 6);  // view.css, three.min.js, OrbitControls.js, Projector.js, SVGRenderer.js, client.js
  const auto scene = nlohmann::json::parse(get(port, "/scene.json").body);
  EXPECT_EQ(scene["name"], "square");
  EXPECT_EQ(scene["dim"], 2);
}

TEST(ClientView, MouseFromThePageReachesTheLoopClampedToTheScene) {
  client::ClientView v("127.0.0.1:0");
  guidance::WorkspaceMapping m;
  m.dim = 2;
  m.height = 0;
  v.start(squareScene(), m, "channels", "mouse", 3.3, 0.1);
  Live page(std::uint16_t(std::stoi(v.url().substr(v.url().rfind(':') + 1))), "/live");
  Eigen::Vector3d q;
  EXPECT_FALSE(v.takeMouse(q));  // nothing yet
  page.send(R"({"mouse": [0.3, 0.4]})");
  page.send(R"({"mouse": [2.0, -1.0]})");
  bool took = false;
  for (int k = 0; k < 400; ++k) {
    if (v.takeMouse(q) && q.x() == 1.0) {
      took = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(took);
  EXPECT_EQ(q.y(), 0.0);  // clamped into [lo, hi]
  page.send(R"({"mouse": [0.5, "x"]})");
  page.send(R"({"mouse": [0.5, 0.5, 0.5, 0.5]})");
  for (int k = 0; k < 200 && v.report()["bad_messages"].get<int>() < 2; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  v.stop();
  EXPECT_EQ(v.report()["mouse_moves"], 2);
  EXPECT_EQ(v.report()["bad_messages"], 2);
}

}  // namespace
}  // namespace ariadne
