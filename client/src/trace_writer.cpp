#include "trace_writer.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "ariadne/guidance/method.h"

namespace ariadne::client {

TraceWriter::TraceWriter(const std::string& path, double rate_hz, haptic::TripleBuffer<TraceSample>& samples)
    : path_(path), period_s_(0), samples_(samples) {
  if (!(rate_hz > 0 && rate_hz <= 1000))
    throw std::invalid_argument("--trace-rate must be in (0, 1000] Hz (got " + std::to_string(rate_hz) + ")");
  period_s_ = 1.0 / rate_hz;
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::invalid_argument("--trace: cannot write " + path + ": " + std::strerror(errno));
  std::fputs(
      "t_s,device_x,device_y,device_z,proxy_x,proxy_y,proxy_z,force_x,force_y,force_z,method_x,method_y,method_z,"
      "contact_x,contact_y,contact_z,gain,cell,state,link_up,goal_x,goal_y,goal_z,channel_x,channel_y,channel_z,"
      "repulsion_x,repulsion_y,repulsion_z,damping_x,damping_y,damping_z,wall_x,wall_y,wall_z\n",
      file_);
}

TraceWriter::~TraceWriter() {
  stop();
  if (file_) std::fclose(file_);
}

void TraceWriter::start() {
  thread_ = std::thread([this] { run(); });
}

void TraceWriter::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

// Every period, the newest tick the loop published since the last row (a slower trace skips
// ticks, never stalls the loop); a last one at the end.
void TraceWriter::run() {
  auto next = std::chrono::steady_clock::now();
  for (;;) {
    const bool ending = stop_.load();
    if (samples_.update()) write(samples_.front());
    if (ending) break;
    next += std::chrono::nanoseconds(std::int64_t(period_s_ * 1e9));
    std::this_thread::sleep_until(next);
  }
  if (std::fflush(file_) != 0) failed_ = true;
}

void TraceWriter::write(const TraceSample& s) {
  const auto v = [](const Vec3& x) { return std::isfinite(x.x()) && std::isfinite(x.y()) && std::isfinite(x.z()); };
  if (!v(s.device) || !v(s.q) || !v(s.force)) return;  // nothing non-finite reaches the file
  const int n = std::fprintf(
      file_, "%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%d,%s,%d", s.t_s,
      s.device.x(), s.device.y(), s.device.z(), s.q.x(), s.q.y(), s.q.z(), s.force.x(), s.force.y(), s.force.z(),
      s.method.x(), s.method.y(), s.method.z(), s.contact.x(), s.contact.y(), s.contact.z(), s.gain, s.cell,
      guidance::toString(guidance::GuidanceState(s.state)), s.link_up ? 1 : 0);
  int m = 0;
  for (const Vec3* x : {&s.parts.goal, &s.parts.channel, &s.parts.repulsion, &s.parts.damping, &s.parts.wall})
    if (m >= 0) m = std::fprintf(file_, ",%.4f,%.4f,%.4f", x->x(), x->y(), x->z());
  if (m >= 0) m = std::fprintf(file_, "\n");
  if (n < 0 || m < 0) failed_ = true;
  else rows_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace ariadne::client
