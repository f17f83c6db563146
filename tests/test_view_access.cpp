// Who may open the view (docs/view.md), on real loopback sockets: the Host header matched exactly,
// live streams only from the view's own origin, the token off loopback (a view bound to 0.0.0.0
// only listens there; the tests connect through 127.0.0.1), and the tools' --view-token.
#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <regex>

#include "ariadne/view/view_server.h"
#include "process.h"

namespace ariadne {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
using tcp = boost::asio::ip::tcp;
using view::ViewServer;

const std::string kBin = ARIADNE_BIN_DIR;
const std::string kScenes = ARIADNE_SCENE_DIR;

tcp::endpoint loopback(std::uint16_t port) { return {boost::asio::ip::make_address("127.0.0.1"), port}; }

struct Answer {
  unsigned status = 0;
  std::string body, set_cookie;
};

// A GET written byte for byte: `headers` are whole "Name: value\r\n" lines (none, two Hosts, ...).
Answer raw(std::uint16_t port, const std::string& target, const std::string& headers) {
  boost::asio::io_context io;
  tcp::socket s(io);
  s.connect(loopback(port));
  boost::asio::write(s, boost::asio::buffer("GET " + target + " HTTP/1.1\r\n" + headers + "Connection: close\r\n\r\n"));
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(s, b, res);
  return {res.result_int(), res.body(), std::string(res[http::field::set_cookie])};
}

Answer withHost(std::uint16_t port, const std::string& host, const std::string& target = "/") {
  return raw(port, target, "Host: " + host + "\r\n");
}

// A WebSocket upgrade, written out so that a refusal's status can be read: 101 when the stream
// opened and its first frame (a text frame) came, else the refusal's status.
unsigned upgrade(std::uint16_t port, const std::string& host, const std::string& target = "/live",
                 const std::string& origin = "", const std::string& cookie = "") {
  boost::asio::io_context io;
  tcp::socket s(io);
  s.connect(loopback(port));
  std::string req = "GET " + target + " HTTP/1.1\r\nHost: " + host +
                    "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
                    "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
  if (!origin.empty()) req += "Origin: " + origin + "\r\n";
  if (!cookie.empty()) req += "Cookie: " + cookie + "\r\n";
  boost::asio::write(s, boost::asio::buffer(req + "\r\n"));
  beast::flat_buffer b;
  http::response_parser<http::string_body> res;
  http::read(s, b, res);
  if (res.get().result() != http::status::switching_protocols) return res.get().result_int();
  while (b.size() < 1) b.commit(s.read_some(b.prepare(64)));
  return static_cast<const unsigned char*>(b.data().data())[0] == 0x81 ? 101 : 1;
}

void routes(ViewServer& v) {
  v.page("/client.html", "client.html");
  v.document("/doc.json", [] { return std::string("{}"); });
  v.live(
      "/live", 50, [](std::uint64_t&) { return std::string("{}"); }, nullptr);
  v.start();
}

TEST(ViewAccess, OnLoopbackTheHostMustBeExactlyTheViewsOwn) {
  ViewServer v("127.0.0.1:0");
  routes(v);
  const std::string p = std::to_string(v.port());
  for (const std::string& ok : std::vector<std::string>{"localhost", "localhost:" + p, "LocalHost:" + p, "127.0.0.1",
                                                        "127.0.0.1:" + p, "[::1]", "[::1]:" + p})
    EXPECT_EQ(withHost(v.port(), ok).status, 200u) << ok;
  for (const std::string& bad : std::vector<std::string>{
           "[::1].evil.example", "localhost:80@evil.example", "127.0.0.1.evil.example", "localhost:" + p + "junk",
           "localhost:" + p + "@evil.example", "user@localhost:" + p, "localhost:80", "localhost:", "localhost.",
           "[::1]:" + p + "x", "[::1", "[]:" + p, "evil.example:" + p, "127.0.0.1:" + p + "/", "local host",
           "localhost:0" + p + "0", "localhost:99999999"})
    EXPECT_EQ(withHost(v.port(), bad).status, 403u) << bad;
  EXPECT_EQ(withHost(v.port(), "").status, 403u);
  EXPECT_EQ(raw(v.port(), "/", "").status, 403u);  // no Host at all
  EXPECT_EQ(raw(v.port(), "/", "Host: localhost\r\nHost: evil.example\r\n").status, 403u);
  const Answer refused = withHost(v.port(), "[::1].evil.example", "/doc.json");
  EXPECT_EQ(refused.status, 403u);
  EXPECT_NE(refused.body.find("loopback"), std::string::npos) << refused.body;
  // The upgrade is held to the same rule.
  EXPECT_EQ(upgrade(v.port(), "127.0.0.1:" + p), 101u);
  EXPECT_EQ(upgrade(v.port(), "localhost"), 101u);
  EXPECT_EQ(upgrade(v.port(), "[::1].evil.example"), 403u);
  EXPECT_EQ(upgrade(v.port(), "localhost:80@evil.example"), 403u);
  EXPECT_EQ(upgrade(v.port(), "127.0.0.1.evil.example:" + p), 403u);
}

TEST(ViewAccess, LiveStreamsOpenOnlyFromTheViewsOwnOrigin) {
  ViewServer v("127.0.0.1:0");
  routes(v);
  const std::string p = std::to_string(v.port()), host = "127.0.0.1:" + p;
  EXPECT_EQ(upgrade(v.port(), host, "/live", "http://" + host), 101u);
  EXPECT_EQ(upgrade(v.port(), host, "/live", "HTTP://127.0.0.1:" + p), 101u);
  EXPECT_EQ(upgrade(v.port(), host), 101u);  // no Origin: not a browser's page
  for (const std::string& bad :
       std::vector<std::string>{"http://evil.example", "null", "http://127.0.0.1:" + p + ".evil.example",
                                "http://localhost:" + p, "https://" + host, "http://" + host + "/", "http://127.0.0.1",
                                "http://" + host + "@evil.example", "ws://" + host})
    EXPECT_EQ(upgrade(v.port(), host, "/live", bad), 403u) << bad;
  EXPECT_EQ(upgrade(v.port(), "localhost:" + p, "/live", "http://localhost:" + p), 101u);
}

TEST(ViewAccess, OffLoopbackThePageAndTheStreamNeedTheToken) {
  ViewServer v("0.0.0.0:0");
  routes(v);
  ASSERT_TRUE(v.needsToken());
  const std::string p = std::to_string(v.port()), host = "127.0.0.1:" + p;
  std::smatch m;
  const std::string url = v.url();
  ASSERT_TRUE(std::regex_match(url, m, std::regex("http://0\\.0\\.0\\.0:" + p + "/\\?token=([0-9a-f]{32})"))) << url;
  const std::string token = m[1];
  EXPECT_EQ(v.address(), "http://0.0.0.0:" + p + "/");
  const std::string cookie = "ariadne_view_" + p + "=" + token;

  const Answer none = withHost(v.port(), host);
  EXPECT_EQ(none.status, 401u);
  EXPECT_NE(none.body.find("token"), std::string::npos) << none.body;
  EXPECT_EQ(withHost(v.port(), host, "/doc.json").status, 401u);
  for (const std::string& wrong :
       std::vector<std::string>{token.substr(0, 31), token + "0", std::string(32, '0'), std::string()})
    EXPECT_EQ(withHost(v.port(), host, "/?token=" + wrong).status, 401u) << wrong;
  EXPECT_EQ(raw(v.port(), "/", "Host: " + host + "\r\nCookie: ariadne_view_1=" + token + "\r\n").status, 401u);
  // The first page load with the token gives the browser its cookie; later requests carry that.
  const Answer first = withHost(v.port(), host, "/?renderer=svg&token=" + token);
  EXPECT_EQ(first.status, 200u);
  EXPECT_EQ(first.set_cookie, cookie + "; Path=/; HttpOnly; SameSite=Strict");
  const Answer later = raw(v.port(), "/doc.json", "Host: " + host + "\r\nCookie: a=b; " + cookie + "; c=d\r\n");
  EXPECT_EQ(later.status, 200u);
  EXPECT_TRUE(later.set_cookie.empty());
  // Off loopback any well-formed Host goes with the token (users reach the view by name), none without.
  EXPECT_EQ(withHost(v.port(), "Device-Host.example:" + p, "/?token=" + token).status, 200u);
  EXPECT_EQ(withHost(v.port(), "device-host.example:8443", "/?token=" + token).status, 200u);
  EXPECT_EQ(withHost(v.port(), "device-host.example:" + p).status, 401u);
  EXPECT_EQ(withHost(v.port(), "localhost:80@evil.example", "/?token=" + token).status, 403u);
  EXPECT_EQ(withHost(v.port(), "", "/?token=" + token).status, 403u);
  // The stream: refused without the token, opened with the cookie or the query.
  EXPECT_EQ(upgrade(v.port(), host), 401u);
  EXPECT_EQ(upgrade(v.port(), host, "/live", "http://" + host), 401u);
  EXPECT_EQ(upgrade(v.port(), host, "/live?token=" + token.substr(1)), 401u);
  EXPECT_EQ(upgrade(v.port(), host, "/live", "http://" + host, cookie), 101u);
  EXPECT_EQ(upgrade(v.port(), host, "/live?token=" + token), 101u);
  EXPECT_EQ(upgrade(v.port(), host, "/live", "http://evil.example", cookie), 403u);
  EXPECT_GE(v.counters().refused, 12u);
}

TEST(ViewAccess, AGivenTokenIsNeededOnLoopbackToo) {
  const std::string token = "my-own_token.0123~";
  ViewServer v("127.0.0.1:0", token);
  routes(v);
  const std::string host = "127.0.0.1:" + std::to_string(v.port());
  EXPECT_EQ(v.url(), "http://" + host + "/?token=" + token);
  EXPECT_EQ(withHost(v.port(), host).status, 401u);
  EXPECT_EQ(withHost(v.port(), host, "/?token=" + token).status, 200u);
  EXPECT_EQ(withHost(v.port(), "evil.example", "/?token=" + token).status, 403u);  // loopback's Host rule stands
  EXPECT_EQ(upgrade(v.port(), host), 401u);
  EXPECT_EQ(upgrade(v.port(), host, "/live?token=" + token), 101u);
  // Without a token on loopback nothing changes.
  ViewServer plain("127.0.0.1:0");
  EXPECT_FALSE(plain.needsToken());
  EXPECT_EQ(plain.url(), plain.address());
}

TEST(ViewAccess, UnfitTokensAreRefusedBeforeAnythingIsBound) {
  for (const std::string& bad :
       std::vector<std::string>{std::string("short"), std::string(15, 'a'), std::string(257, 'a'),
                                std::string("has space 0123456789"), std::string("amp&token=0123456789"),
                                std::string("semi;colon0123456789"), std::string("percent%200123456789")}) {
    try {
      ViewServer v("127.0.0.1:0", bad);
      ADD_FAILURE() << "took the token " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--view-token"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(ViewServer("127.0.0.1:0", std::string(256, 'Z')));
}

// --- the tools ---

struct ToolRun {
  int exit_code = -1;
  std::string out;
};

ToolRun runTool(const std::string& name, std::vector<std::string> args) {
  static int n = 0;
  args.insert(args.begin(), kBin + "/" + name);
  const std::string out = testing::TempDir() + "view_access_" + std::to_string(getpid()) + "_" + std::to_string(++n);
  test::Process p(args, out);
  ToolRun r;
  r.exit_code = p.wait(30);
  r.out = p.output();
  return r;
}

TEST(ViewAccess, ToolsRefuseUnfitViewTokensWithTheReason) {
  const std::vector<std::string> client = {"--server", "127.0.0.1:9", "--insecure"};
  const std::vector<std::string> server = {"--scene", kScenes + "/maze2d.xml", "--listen", "127.0.0.1:0", "--insecure"};
  for (const auto& [tool, base] : {std::pair{std::string("ariadne-client"), client}, {"ariadne-server", server}}) {
    const auto with = [&base = base](std::vector<std::string> more) {
      more.insert(more.begin(), base.begin(), base.end());
      return more;
    };
    ToolRun r = runTool(tool, with({"--view", "127.0.0.1:0", "--view-token", "short"}));
    EXPECT_EQ(r.exit_code, 2) << tool << r.out;
    EXPECT_NE(r.out.find("--view-token: 16 to 256 characters"), std::string::npos) << tool << r.out;
    r = runTool(tool, with({"--view", "0.0.0.0:0", "--view-token", "not a token at all!"}));
    EXPECT_EQ(r.exit_code, 2) << tool << r.out;
    EXPECT_NE(r.out.find("--view-token: only letters"), std::string::npos) << tool << r.out;
    r = runTool(tool, with({"--view", "127.0.0.1:0", "--view-token", ""}));
    EXPECT_EQ(r.exit_code, 2) << tool << r.out;
    EXPECT_NE(r.out.find("--view-token: empty"), std::string::npos) << tool << r.out;
    r = runTool(tool, with({"--view-token", "0123456789abcdef0123"}));
    EXPECT_EQ(r.exit_code, 2) << tool << r.out;
    EXPECT_NE(r.out.find("--view-token needs --view"), std::string::npos) << tool << r.out;
  }
}

// The server's overview on 0.0.0.0: the address it prints carries the token, and only that opens it.
TEST(ViewAccess, TheOverviewOffLoopbackPrintsItsTokenAndNeedsIt) {
  for (const std::string& given : std::vector<std::string>{std::string(), std::string("operator-chosen-token-42")}) {
    std::vector<std::string> args = {kBin + "/ariadne-server",
                                     "--scene",
                                     kScenes + "/maze2d.xml",
                                     "--listen",
                                     "127.0.0.1:0",
                                     "--insecure",
                                     "--view",
                                     "0.0.0.0:0"};
    if (!given.empty()) args.insert(args.end(), {"--view-token", given});
    test::Process s(args, testing::TempDir() + "view_access_server_" + std::to_string(getpid()));
    const std::string line = s.waitFor("overview on http://", 30);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, std::regex("http://0\\.0\\.0\\.0:([0-9]+)/\\?token=([-._~A-Za-z0-9]+)")))
        << s.output();
    const auto port = std::uint16_t(std::stoi(m[1]));
    const std::string token = m[2];
    if (given.empty()) EXPECT_TRUE(std::regex_match(token, std::regex("[0-9a-f]{32}"))) << token;
    else EXPECT_EQ(token, given);
    const std::string host = "127.0.0.1:" + m[1].str();
    EXPECT_EQ(withHost(port, host, "/sessions.json").status, 401u);
    EXPECT_EQ(withHost(port, host, "/?token=" + token).status, 200u);
    EXPECT_EQ(withHost(port, host, "/sessions.json?token=" + token).status, 200u);
    s.signal(SIGINT);
    EXPECT_EQ(s.wait(10), 0) << s.output();
  }
}

// The client prints its view's address with the token before it looks for the server.
TEST(ViewAccess, TheClientsViewOffLoopbackPrintsItsToken) {
  test::Process c({kBin + "/ariadne-client", "--server", "127.0.0.1:9", "--insecure", "--view", "0.0.0.0:0"},
                  testing::TempDir() + "view_access_client_" + std::to_string(getpid()));
  const std::string line = c.waitFor("view on http://", 30);
  EXPECT_TRUE(std::regex_search(line, std::regex("http://0\\.0\\.0\\.0:[0-9]+/\\?token=[0-9a-f]{32}$"))) << c.output();
}

}  // namespace
}  // namespace ariadne
