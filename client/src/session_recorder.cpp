#include "session_recorder.h"

#include <chrono>
#include <stdexcept>

namespace ariadne::client {

SessionRecorder::SessionRecorder(const std::string& path, const nlohmann::json& header)
    : path_(path), ring_(std::make_unique<session::TickRecord[]>(kRing)) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw std::invalid_argument("--record: cannot write " + path);
  std::fwrite(session::kMagic.data(), 1, session::kMagic.size(), file_);
  put(session::Type::Header, header.dump());
  if (std::fflush(file_) != 0) failed_ = true;
}

SessionRecorder::~SessionRecorder() {
  stop();
  if (file_) std::fclose(file_);
}

void SessionRecorder::start() {
  thread_ = std::thread([this] { run(); });
}

void SessionRecorder::stop() {
  if (thread_.joinable()) {
    stop_ = true;
    thread_.join();
  }
  if (!file_) return;
  drain();
  std::string end;
  session::Writer w(end);
  w.u64(written_.load());
  w.u64(dropped_.load());
  put(session::Type::End, end);
  if (std::fclose(file_) != 0) failed_ = true;
  file_ = nullptr;
}

// Real-time safe: wait-free, no allocation, no throw.
void SessionRecorder::tick(const session::TickRecord& r) noexcept {
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= kRing) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  ring_[head & (kRing - 1)] = r;
  head_.store(head + 1, std::memory_order_release);
}

void SessionRecorder::window(std::uint64_t serial, std::vector<std::string> chunks) {
  std::string payload;
  session::Writer w(payload);
  w.u64(serial);
  w.u32(std::uint32_t(chunks.size()));
  for (const auto& c : chunks) {
    w.u32(std::uint32_t(c.size()));
    w.bytes(c);
  }
  std::lock_guard<std::mutex> l(side_mutex_);
  side_.emplace_back(session::Type::Window, std::move(payload));
}

void SessionRecorder::world(std::uint64_t serial, const Eigen::Vector3d& goal,
                            const std::vector<wire::MovedObstacle>& moved,
                            const std::optional<Eigen::Quaterniond>& slice, const std::optional<double>& cut) {
  std::string payload;
  session::Writer w(payload);
  w.u64(serial);
  w.vec(goal);
  w.u32(std::uint32_t(moved.size()));
  for (const auto& m : moved) {
    w.u32(m.index);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) w.f64(m.pose.linear()(r, c));
    w.vec(m.pose.translation());
  }
  w.u8(std::uint8_t((slice ? 1 : 0) | (cut ? 2 : 0)));
  if (slice)
    for (const double x : {slice->x(), slice->y(), slice->z(), slice->w()}) w.f64(x);
  if (cut) w.f64(*cut);
  std::lock_guard<std::mutex> l(side_mutex_);
  side_.emplace_back(session::Type::World, std::move(payload));
}

void SessionRecorder::request(const nlohmann::json& what) {
  std::lock_guard<std::mutex> l(side_mutex_);
  side_.emplace_back(session::Type::Request, what.dump());
}

void SessionRecorder::put(session::Type type, const std::string& payload) {
  const auto t = std::uint8_t(type);
  const auto n = std::uint32_t(payload.size());
  if (std::fwrite(&t, 1, 1, file_) != 1 || std::fwrite(&n, 4, 1, file_) != 1 ||
      std::fwrite(payload.data(), 1, payload.size(), file_) != payload.size())
    failed_ = true;
}

// The ticks the ring holds are read first: every window and world they render from was handed
// over before the loop could take it, so it is among the side records written ahead of them.
void SessionRecorder::drain() {
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  std::vector<std::pair<session::Type, std::string>> side;
  {
    std::lock_guard<std::mutex> l(side_mutex_);
    side.swap(side_);
  }
  for (const auto& [type, payload] : side) put(type, payload);
  std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  while (tail < head) {
    const auto n = std::uint32_t(std::min<std::uint64_t>(head - tail, 4096));
    buffer_.clear();
    session::Writer w(buffer_);
    w.u32(n);
    for (std::uint32_t k = 0; k < n; ++k) w.tick(ring_[(tail + k) & (kRing - 1)]);
    tail += n;
    tail_.store(tail, std::memory_order_release);
    put(session::Type::Ticks, buffer_);
    written_.fetch_add(n, std::memory_order_relaxed);
  }
  if (std::fflush(file_) != 0) failed_ = true;
}

void SessionRecorder::run() {
  while (!stop_.load(std::memory_order_relaxed)) {
    drain();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace ariadne::client
