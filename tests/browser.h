#pragma once
// Headless Chromium (Debian's package) for the view tests, driven over the DevTools protocol on
// loopback: open a page, evaluate JavaScript in it, send mouse events, take a screenshot. The
// browser is a real child process; every exchange with it is bounded in time.
#include <openssl/evp.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>

#include "process.h"
#include "test_support.h"

namespace ariadne::test {

// The browser the tests use: ARIADNE_CHROMIUM, else Debian's chromium.
inline std::string chromiumPath() {
  if (const char* p = std::getenv("ARIADNE_CHROMIUM")) return p;
  return "/usr/bin/chromium";
}

class Browser {
 public:
  // Starts the browser with the headless flags the view tests need (plus a DevTools port of its own choosing and a
  // window size). Throws std::runtime_error when it does not come up within 30 s.
  Browser(const std::string& tag, int width = 1200, int height = 800)
      : profile_(tempDir() / ("chromium-" + tag)), ws_(io_) {
    std::filesystem::remove_all(profile_);
    std::filesystem::create_directories(profile_);
    if (!std::filesystem::exists(chromiumPath()))
      throw std::runtime_error(chromiumPath() + " is missing: scripts/setup.sh installs Debian's chromium");
    proc_ = std::make_unique<Process>(
        std::vector<std::string>{chromiumPath(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                                 "--disable-background-networking", "--remote-debugging-address=127.0.0.1",
                                 "--remote-debugging-port=0", "--user-data-dir=" + profile_.string(),
                                 "--window-size=" + std::to_string(width) + "," + std::to_string(height),
                                 "about:blank"},
        (tempDir() / ("chromium-" + tag + ".log")).string());
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    int port = 0;
    while (port == 0 && std::chrono::steady_clock::now() < until) {
      std::ifstream in(profile_ / "DevToolsActivePort");
      if (!(in >> port)) port = 0;
      if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (port == 0) throw std::runtime_error("chromium did not open its DevTools port within 30 s: " + proc_->output());
    port_ = port;
    // The first tab, about:blank.
    std::string page;
    for (int k = 0; k < 100 && page.empty(); ++k) {
      const auto list = nlohmann::json::parse(httpGet("/json/list"));
      for (const auto& t : list)
        if (t.value("type", "") == "page") page = t.value("webSocketDebuggerUrl", "");
      if (page.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (page.empty()) throw std::runtime_error("chromium shows no page target");
    const std::string path = page.substr(page.find('/', std::string("ws://").size()));
    bounded(
        [&](auto done) {
          boost::beast::get_lowest_layer(ws_).async_connect(endpoint(),
                                                            [done](boost::beast::error_code ec) { done(ec); });
        },
        10, "connect to chromium's page");
    bounded([&](auto done) { ws_.async_handshake("127.0.0.1:" + std::to_string(port_), path, done); }, 10,
            "DevTools handshake");
  }
  ~Browser() {
    try {
      call("Browser.close", nlohmann::json::object(), 5);
    } catch (const std::exception&) {
    }
    if (proc_) proc_->wait(5);
  }
  Browser(const Browser&) = delete;
  Browser& operator=(const Browser&) = delete;

  // Navigates and waits (at most `seconds`) for the page's load event.
  void open(const std::string& url, double seconds = 20) {
    call("Page.navigate", {{"url", url}});
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (eval("document.readyState") == "complete" && eval("location.href") == url) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    throw std::runtime_error("the page " + url + " did not load within " + std::to_string(seconds) + " s");
  }
  // The value of a JavaScript expression (JSON-able); a thrown exception becomes std::runtime_error.
  nlohmann::json eval(const std::string& expression) {
    const auto r = call("Runtime.evaluate",
                        {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
    if (r.contains("exceptionDetails"))
      throw std::runtime_error("the page threw on `" + expression + "`: " + r["exceptionDetails"].dump());
    return r["result"].value("value", nlohmann::json());
  }
  // A left-button drag in CSS pixels of the viewport, in `steps` moves.
  void drag(double x0, double y0, double x1, double y1, int steps = 10) {
    mouse("mousePressed", x0, y0, 1);
    for (int k = 1; k <= steps; ++k) {
      const double s = double(k) / steps;
      mouse("mouseMoved", x0 + s * (x1 - x0), y0 + s * (y1 - y0), 1);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    mouse("mouseReleased", x1, y1, 0);
  }
  // The viewport as PNG bytes.
  std::string screenshot() {
    const std::string b64 = call("Page.captureScreenshot", {{"format", "png"}})["data"];
    std::string out(3 * (b64.size() / 4), '\0');
    const int n = EVP_DecodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                  reinterpret_cast<const unsigned char*>(b64.data()), int(b64.size()));
    if (n < 0) throw std::runtime_error("the screenshot is not base64");
    std::size_t pad = 0;
    for (auto it = b64.rbegin(); it != b64.rend() && *it == '='; ++it) ++pad;
    out.resize(std::size_t(n) - pad);
    return out;
  }
  std::string log() const { return proc_ ? proc_->output() : ""; }

 private:
  using tcp = boost::asio::ip::tcp;
  template <class Start>
  void bounded(Start&& start, double seconds, const std::string& what) {
    bool done = false;
    boost::beast::error_code err;
    io_.restart();
    start([&](boost::beast::error_code ec, auto&&...) {
      err = ec;
      done = true;
    });
    io_.run_for(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds)));
    if (!done) {
      boost::beast::get_lowest_layer(ws_).cancel();
      io_.restart();
      io_.run_for(std::chrono::seconds(1));
      throw std::runtime_error(what + ": no answer within " + std::to_string(seconds) + " s");
    }
    if (err) throw std::runtime_error(what + ": " + err.message());
  }
  tcp::endpoint endpoint() const { return {boost::asio::ip::make_address("127.0.0.1"), std::uint16_t(port_)}; }

  std::string httpGet(const std::string& target) {
    namespace http = boost::beast::http;
    boost::beast::tcp_stream s(io_);
    s.expires_after(std::chrono::seconds(10));
    s.connect(endpoint());
    http::request<http::string_body> req{http::verb::get, target, 11};
    req.set(http::field::host, "127.0.0.1");
    http::write(s, req);
    boost::beast::flat_buffer b;
    http::response<http::string_body> res;
    http::read(s, b, res);
    return res.body();
  }

  nlohmann::json call(const std::string& method, const nlohmann::json& params, double seconds = 20) {
    const int id = ++id_;
    const std::string msg = nlohmann::json{{"id", id}, {"method", method}, {"params", params}}.dump();
    ws_.text(true);
    bounded([&](auto done) { ws_.async_write(boost::asio::buffer(msg), done); }, seconds, method);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (true) {
      const double left = std::chrono::duration<double>(until - std::chrono::steady_clock::now()).count();
      if (left <= 0) throw std::runtime_error(method + ": no answer within " + std::to_string(seconds) + " s");
      boost::beast::flat_buffer in;
      bounded([&](auto done) { ws_.async_read(in, done); }, left, method);
      const auto j = nlohmann::json::parse(boost::beast::buffers_to_string(in.data()), nullptr, false);
      if (j.is_discarded() || !j.contains("id") || j["id"] != id) continue;  // events, other answers
      if (j.contains("error")) throw std::runtime_error(method + ": " + j["error"].dump());
      return j.value("result", nlohmann::json::object());
    }
  }
  void mouse(const char* type, double x, double y, int buttons) {
    call("Input.dispatchMouseEvent",
         {{"type", type}, {"x", x}, {"y", y}, {"button", "left"}, {"buttons", buttons}, {"clickCount", 1}});
  }

  std::filesystem::path profile_;
  std::unique_ptr<Process> proc_;
  int port_ = 0;
  int id_ = 0;
  boost::asio::io_context io_;
  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
};

}  // namespace ariadne::test
