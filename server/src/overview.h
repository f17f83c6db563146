#pragma once
// The server's overview page: every session, its client, method, link quality and round trip.
// The network thread writes the summary while a page has asked for it in the last few seconds;
// the view thread serves it. Nothing here may stop the server.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "ariadne/view/view_server.h"
#include "plan_pool.h"
#include "sessions.h"

namespace ariadne::server {

class Overview {
 public:
  // Setup: binds the view's address (throws view::ViewError) and makes the first summary.
  Overview(const ServerConfig& cfg, const std::string& scene_name, const wire::ServerTransport& transport,
           const Sessions& sessions, const PlanPool& plans);
  ~Overview() { stop(); }
  void start();
  void stop();
  std::string url() const { return view_->url(); }
  // Network thread, every housekeeping round: the summary, while somebody looks at it.
  void maybeSummarize();

 private:
  void summarize();

  ServerConfig cfg_;
  std::string scene_name_;
  const wire::ServerTransport& transport_;
  const Sessions& sessions_;
  const PlanPool& plans_;
  std::mutex mutex_;
  std::string json_;
  std::atomic<std::int64_t> asked_ns_{0};
  std::unique_ptr<view::ViewServer> view_;  // last: it stops before what its document reads
};

}  // namespace ariadne::server
