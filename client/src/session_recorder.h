#pragma once
// --record FILE: the whole session, written on a thread of its own (docs/record.md). The loop
// hands each tick over through a fixed ring (wait-free, no allocation); the network thread hands
// over each window as received before the loop can take it, the world thread each world it
// built, so every tick's window and world are in the file ahead of it.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "ariadne/wire/channel_codec.h"
#include "session_record.h"

namespace ariadne::client {

class SessionRecorder {
 public:
  // Setup: opens (truncates) the file, writes the magic and the header. Throws
  // std::invalid_argument naming the file when it cannot be written.
  SessionRecorder(const std::string& path, const nlohmann::json& header);
  ~SessionRecorder();  // stops: writes what is left and the end record, closes
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  void start();  // throws std::system_error when no thread can be made
  void stop();   // idempotent

  // Loop thread. Real-time safe: wait-free, no allocation, no throw; a full ring (the disk
  // stalled for seconds) drops the tick and counts it, and a replay then refuses the file.
  void tick(const session::TickRecord& r) noexcept;
  // Network thread: a window as received (its chunks' wire bytes), before the loop can take it.
  void window(std::uint64_t serial, std::vector<std::string> chunks);
  // World thread: a world as built, before the loop can take it (SE3: at its slice; SE2: its cut).
  void world(std::uint64_t serial, const Eigen::Vector3d& goal, const std::vector<wire::MovedObstacle>& moved,
             const std::optional<Eigen::Quaterniond>& slice = std::nullopt,
             const std::optional<double>& cut = std::nullopt);
  // Network thread: what the client asked the server (a goal change, an obstacle move).
  void request(const nlohmann::json& what);

  std::uint64_t ticks() const noexcept { return written_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  bool failed() const noexcept { return failed_.load(std::memory_order_relaxed); }
  const std::string& path() const noexcept { return path_; }

 private:
  static constexpr std::size_t kRing = std::size_t(1) << 15;  // 32 s of ticks at 1 kHz
  void run();
  void drain();  // writes the side records, then the ticks the ring held when it began
  void put(session::Type type, const std::string& payload);

  std::string path_;
  std::FILE* file_ = nullptr;
  std::unique_ptr<session::TickRecord[]> ring_;
  std::atomic<std::uint64_t> head_{0}, tail_{0};  // loop writes head_, the writer tail_
  std::mutex side_mutex_;
  std::vector<std::pair<session::Type, std::string>> side_;  // windows, worlds, requests not yet written
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0}, dropped_{0};
  std::atomic<bool> failed_{false};
  std::string buffer_;  // the writer's: one record's payload
};

}  // namespace ariadne::client
