#include "ariadne/server/server.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "ariadne/planner/planner.h"
#include "overview.h"
#include "plan_pool.h"
#include "sessions.h"

namespace ariadne::server {

namespace {
// Refuses a space the wire cannot carry yet before anything is bound or planned (SE3 is served by
// slices, SE2 with the heading cut its windows carry).
wire::TransportConfig transportFor(const Scene& scene, wire::TransportConfig t) {
  if (scene.topology() != Space::SE2) requireTranslation(scene, "ariadne-server", true);
  t.scene_name = scene.name;  // DDS: the scene's topics
  return t;
}
}  // namespace

PlanningServer::PlanningServer(const Scene& scene, const std::string& file, const ServerConfig& cfg)
    : transport_(netsim::makeServerTransport(transportFor(scene, cfg.transport), cfg.impairment)),
      plans_(std::make_unique<PlanPool>(scene, cfg.slice_step_deg)),
      sessions_(std::make_unique<Sessions>(scene, file, cfg, *transport_, *plans_)) {
  if (!cfg.view.empty()) overview_ = std::make_unique<Overview>(cfg, scene.name, *transport_, *sessions_, *plans_);
  planner::KauthamPlanner check(scene);
  if (check.solve() != planner::PlanStatus::Solved)
    spdlog::warn("{}: {} (sessions will get no channel until the goal moves)", scene.name, check.message());
}

PlanningServer::~PlanningServer() = default;

std::uint16_t PlanningServer::port() const noexcept { return transport_->port(); }
std::string PlanningServer::describe() const { return transport_->describe(); }
std::string PlanningServer::viewUrl() const { return overview_ ? overview_->url() : std::string(); }

ServerTotals PlanningServer::totals() const {
  ServerTotals t = sessions_->totals().get();
  t.oversized += transport_->oversized();
  return t;
}

void PlanningServer::run(const std::atomic<bool>& stop) {
  plans_->start();
  if (overview_) overview_->start();
  // 20 ms at most between looks at the stop flag and the housekeeping.
  auto last = Clock::now();
  const auto on = [this](std::span<const std::uint8_t> d, wire::PeerId peer) { sessions_->handle(d, peer); };
  while (!stop.load()) {
    transport_->receive(20, on);
    if (Clock::now() - last > std::chrono::milliseconds(200)) {
      sessions_->housekeeping();
      if (overview_) overview_->maybeSummarize();
      transport_->flush();
      last = Clock::now();
    }
  }
  plans_->stop();
  if (overview_) overview_->stop();
}

}  // namespace ariadne::server
