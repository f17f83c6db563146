#include "overview.h"

#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include "ariadne/wire/convert.h"

namespace ariadne::server {

Overview::Overview(const ServerConfig& cfg, const std::string& scene_name, const wire::ServerTransport& transport,
                   const Sessions& sessions, const PlanPool& plans)
    : cfg_(cfg), scene_name_(scene_name), transport_(transport), sessions_(sessions), plans_(plans) {
  view_ = std::make_unique<view::ViewServer>(cfg.view, cfg.view_token);
  view_->page("/server.html", "server.html");
  view_->page("/view.css", "view.css");
  view_->document("/sessions.json", [this] {
    asked_ns_ = Clock::now().time_since_epoch().count();
    std::lock_guard<std::mutex> l(mutex_);
    return json_;
  });
  summarize();
}

void Overview::start() {
  view_->start();
  spdlog::info("overview on {}", view_->url());
}

void Overview::stop() {
  if (view_) view_->stop();
}

void Overview::maybeSummarize() {
  const auto asked = Clock::time_point(Clock::duration(asked_ns_.load()));
  if (Clock::now() - asked > std::chrono::seconds(5)) return;
  try {
    summarize();
  } catch (const std::exception& e) {  // the overview is an aid: it never stops the server
    spdlog::warn("overview not updated: {}", e.what());
  }
}

void Overview::summarize() {
  nlohmann::json j;
  j["scene"] = scene_name_;
  j["transport"] = wire::toString(cfg_.transport.kind);
  j["where"] = transport_.describe();
  j["max_sessions"] = cfg_.max_sessions;
  const ServerTotals t = sessions_.totals().get();
  j["totals"] = {{"sessions", t.sessions}, {"poses", t.poses},       {"windows", t.windows},    {"refused", t.refused},
                 {"forged", t.forged},     {"replayed", t.replayed}, {"malformed", t.malformed}};
  const auto now = Clock::now();
  const auto optional = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [id, s] : sessions_.all()) {
    const Snapshot snap = plans_.snapshot(id);
    nlohmann::json slice = nullptr;  // SE3: the slice the session's plan is at, roll pitch yaw
    if (snap && snap->slice) {
      const Eigen::Vector3d r = rpyOf(snap->slice->toRotationMatrix());
      slice = {r.x(), r.y(), r.z()};
    }
    list.push_back({{"session", id},
                    {"client", s.client_name},
                    {"address", s.address},
                    {"scene", scene_name_},
                    {"method", wire::methodName(s.method)},
                    {"link_quality", optional(s.link_quality)},
                    {"rtt_ms", optional(s.rtt_ms)},
                    {"poses", s.poses},
                    {"windows", s.windows},
                    {"epoch", snap.epoch},
                    {"slice_rpy", std::move(slice)},
                    {"cell", s.cell},
                    {"last_heard_s", std::chrono::duration<double>(now - s.last_heard).count()},
                    {"open_s", std::chrono::duration<double>(now - s.opened_at).count()}});
  }
  j["sessions"] = std::move(list);
  // A client names itself: bytes that are not UTF-8 become U+FFFD rather than an exception.
  std::string out = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::lock_guard<std::mutex> l(mutex_);
  json_ = std::move(out);
}

}  // namespace ariadne::server
