#include "ariadne/linktest/linktest.h"

#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "ariadne/haptic/loop.h"
#include "ariadne/proto/channel_codec.h"
#include "ariadne/proto/convert.h"
#include "ariadne/proto/dds_transport.h"
#include "ariadne/proto/link.h"
#include "ariadne/proto/udp_transport.h"
#include "ariadne/proto/version.h"
#include "ariadne/guidance/safety.h"
#include "proc_stat.h"

namespace ariadne::linktest {

using haptic::LatenessHistogram;

// --- requirements ---

const std::vector<std::string>& Requirement::keys() {
  static const std::vector<std::string> k{"loss",        "rtt_p50_us", "rtt_p90_us",  "rtt_p99_us",
                                          "rtt_max_us",  "sent",       "received",    "sessions",
                                          "reordered",   "duplicates", "server_cpu_percent",
                                          "server_cpu_us_per_pose", "generator_late_sends",
                                          "server_rss_growth_kb", "linktest_rss_growth_kb", "worst_second_loss"};
  return k;
}

Requirement Requirement::parse(const std::string& text) {
  Requirement r;
  r.text = text;
  const auto at = text.find_first_of("<>=!");
  if (at == std::string::npos || at == 0)
    throw std::invalid_argument("--require '" + text + "': expected KEY OP NUMBER, e.g. 'rtt_p99_us<2000'");
  std::size_t end = at + 1;
  if (end < text.size() && text[end] == '=') ++end;
  r.key = text.substr(0, at);
  r.key.erase(r.key.find_last_not_of(' ') + 1);
  r.op = text.substr(at, end - at);
  if (r.op != "<" && r.op != "<=" && r.op != ">" && r.op != ">=" && r.op != "==" && r.op != "!=")
    throw std::invalid_argument("--require '" + text + "': '" + r.op + "' is not one of < <= > >= == !=");
  const auto& k = keys();
  if (std::find(k.begin(), k.end(), r.key) == k.end()) {
    std::string all;
    for (const auto& s : k) all += (all.empty() ? "" : ", ") + s;
    throw std::invalid_argument("--require '" + text + "': unknown key '" + r.key + "' (one of " + all + ")");
  }
  std::size_t used = 0;
  const std::string num = text.substr(end);
  try {
    r.value = std::stod(num, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  while (used < num.size() && num[used] == ' ') ++used;
  if (num.empty() || used != num.size() || !std::isfinite(r.value))
    throw std::invalid_argument("--require '" + text + "': '" + num + "' is not a number");
  return r;
}

bool Requirement::holds(double v) const noexcept {
  if (!std::isfinite(v)) return false;  // not measured
  if (op == "<") return v < value;
  if (op == "<=") return v <= value;
  if (op == ">") return v > value;
  if (op == ">=") return v >= value;
  if (op == "==") return v == value;
  return v != value;
}

double reportValue(const nlohmann::json& r, const std::string& key) {
  auto num = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : std::nan(""); };
  if (key.rfind("rtt_", 0) == 0 && key.size() > 7) return num(r["rtt_us"][key.substr(4, key.size() - 7)]);
  if (r.contains(key)) return num(r[key]);
  throw std::invalid_argument("no key '" + key + "' in the report");
}

namespace {

std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// One second of the test, by the send time of the poses.
struct Second {
  std::uint64_t sent = 0, answered = 0;
  LatenessHistogram rtt;
};

// One session of the load.
struct Member {
  enum class State : std::uint8_t { Waiting, Hello, Open, Failed } state = State::Waiting;
  wire::SecureLink link;
  std::array<std::uint8_t, wire::kNonceBytes> nonce{};
  std::int64_t hello_at = 0, retry_at = 0;
  std::uint64_t session = 0;
  std::string refused;
  std::int64_t next_pose = 0;
  // Send times of the last ring.size() poses, by sequence; a pose's answer echoes its send time.
  std::vector<std::int64_t> ring;
  std::vector<char> acked;
  std::uint64_t seq = 0, highest_answered = 0;
  std::optional<wire::WindowAssembler> assembler;
  bool has_window = false;
  std::uint64_t epoch = 0, window = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  bool stats_answered = false;
  std::uint64_t server_received = 0;
};

// What one sender thread measured.
struct ThreadResult {
  std::mutex m;  // guards `live` for the progress line
  std::uint64_t live_sent = 0, live_answered = 0;
  LatenessHistogram live_rtt;  // answers that arrived since the last progress line
  std::vector<Second> seconds;
  std::uint64_t reordered = 0, duplicates = 0, late = 0, generator_late = 0, windows = 0;
  std::uint64_t dropped_forged = 0, dropped_replayed = 0, dropped_malformed = 0;
  std::uint64_t server_received = 0, stats_answers = 0;
  std::map<std::string, std::uint64_t> refused;
  std::size_t opened = 0, failed = 0;
  std::string error;
  wire::ImpairCounters impairment;
};

class Sender {
 public:
  Sender(const LinkTestConfig& cfg, std::size_t first, std::size_t count, int index, ThreadResult& out)
      : cfg_(cfg), first_(first), out_(out), members_(count) {
    if (cfg.transport == "dds") {
      wire::DdsSettings d;
      d.domain = cfg.dds_domain;
      group_ = wire::makeDdsClientGroup(cfg.scene_name, d, count);
    } else {
      group_ = wire::makeUdpClientGroup(cfg.host, cfg.port, count);
    }
    if (cfg.impairment.any()) {
      wire::Impairment imp = cfg.impairment;
      imp.seed += std::uint64_t(index) * 7919;  // each thread its own stream
      group_ = wire::impair(std::move(group_), imp);
    }
    handshake_.setKey(cfg.key);
    period_ns_ = std::int64_t(1e9 / cfg.rate_hz);
    const std::size_t ring = std::size_t(std::clamp(cfg.rate_hz * 4, 64.0, 16384.0));
    for (auto& m : members_) {
      m.ring.assign(ring, 0);
      m.acked.assign(ring, 0);
    }
    out_.seconds.resize(std::size_t(std::ceil(cfg.duration_s)) + 1);
  }

  // Opens every session; returns when each is open or has failed.
  void open() {
    // DDS: wait for discovery first, or the first Hellos are lost; if no server matched, the
    // Hellos below still try until the handshake timeout.
    (void)group_->ready(cfg_.handshake_timeout_s * 1000);
    const std::int64_t deadline = nowNs() + std::int64_t(cfg_.handshake_timeout_s * 1e9);
    const int maxPending = std::max(1, cfg_.max_pending_hellos);
    for (;;) {
      const std::int64_t now = nowNs();
      int pending = 0;
      std::size_t done = 0;
      for (auto& m : members_) {
        if (m.state == Member::State::Hello && now - m.hello_at > 1'000'000'000) m.state = Member::State::Waiting;
        pending += m.state == Member::State::Hello;
        done += m.state == Member::State::Open || m.state == Member::State::Failed;
      }
      if (done == members_.size() || now >= deadline) break;
      for (std::size_t i = 0; i < members_.size() && pending < maxPending; ++i) {
        Member& m = members_[i];
        if (m.state != Member::State::Waiting || now < m.retry_at) continue;
        sendHello(i);
        ++pending;
      }
      group_->receive(5, [this](std::size_t i, std::span<const std::uint8_t> d) { onDatagram(i, d); });
    }
    for (auto& m : members_) {
      if (m.state == Member::State::Open) ++out_.opened;
      else {
        ++out_.failed;
        ++out_.refused[m.refused.empty() ? "no answer" : m.refused];
        m.state = Member::State::Failed;
      }
    }
  }

  // The pose streams, from t0 for the configured duration, then a drain for late answers.
  void stream(std::int64_t t0, std::int64_t drain_ns, const std::atomic<bool>& stop) {
    t0_ = t0;
    const std::int64_t end = t0 + std::int64_t(cfg_.duration_s * 1e9);
    // Sessions are spread over the period, as independent devices would be.
    std::vector<std::size_t> open;
    for (std::size_t i = 0; i < members_.size(); ++i)
      if (members_[i].state == Member::State::Open) open.push_back(i);
    const std::size_t total = std::max<std::size_t>(1, cfg_.clients);
    for (std::size_t k = 0; k < open.size(); ++k)
      members_[open[k]].next_pose = t0 + std::int64_t(double(period_ns_) * double((first_ + open[k]) % total) / double(total));
    std::sort(open.begin(), open.end(), [&](std::size_t a, std::size_t b) { return members_[a].next_pose < members_[b].next_pose; });
    const auto on = [this](std::size_t i, std::span<const std::uint8_t> d) { onDatagram(i, d); };
    std::size_t cursor = 0;
    while (!open.empty()) {
      std::int64_t now = nowNs();
      if (now >= end || stop.load(std::memory_order_relaxed)) break;
      // Every pose due now, in phase order.
      for (std::size_t sent = 0; sent < open.size(); ++sent) {
        Member& m = members_[open[cursor]];
        if (m.next_pose > now) break;
        sendPose(open[cursor], now);
        m.next_pose += period_ns_;
        if (m.next_pose <= now) {  // the generator fell behind: keep the phase, count the skips
          const std::int64_t behind = (now - m.next_pose) / period_ns_ + 1;
          out_.generator_late += std::uint64_t(behind);
          m.next_pose += behind * period_ns_;
        }
        cursor = (cursor + 1) % open.size();
        now = nowNs();
      }
      const std::int64_t next = std::min(members_[open[cursor]].next_pose, end);
      group_->receive(double(std::max<std::int64_t>(0, next - nowNs())) * 1e-6, on);
    }
    for (std::int64_t now = nowNs(); now < end + drain_ns; now = nowNs())
      group_->receive(double(end + drain_ns - now) * 1e-6, on);
  }

  // Asks each session for the server's counts, then says Bye.
  void finish(std::int64_t wait_ns) {
    for (int round = 0; round < 3; ++round) {
      bool missing = false;
      for (std::size_t i = 0; i < members_.size(); ++i) {
        Member& m = members_[i];
        if (m.state != Member::State::Open || m.stats_answered) continue;
        wire::Envelope e;
        e.mutable_stats();
        sendEnvelope(i, m.link, e, wire::Stream::Control);
        missing = true;
      }
      if (!missing) break;
      const std::int64_t until = nowNs() + wait_ns;
      for (std::int64_t now = nowNs(); now < until; now = nowNs())
        group_->receive(double(until - now) * 1e-6,
                        [this](std::size_t i, std::span<const std::uint8_t> d) { onDatagram(i, d); });
    }
    for (std::size_t i = 0; i < members_.size(); ++i) {
      Member& m = members_[i];
      if (m.state != Member::State::Open) continue;
      if (m.stats_answered) {
        out_.server_received += m.server_received;
        ++out_.stats_answers;
      }
      wire::Envelope bye;
      bye.mutable_bye();
      sendEnvelope(i, m.link, bye, wire::Stream::Control);
    }
    out_.impairment = wire::impairCounters(*group_);
  }

 private:
  void sendEnvelope(std::size_t i, wire::SecureLink& l, wire::Envelope& e, wire::Stream s) {
    const auto d = l.pack(e);
    group_->send(i, s, d);
  }

  void sendHello(std::size_t i) {
    Member& m = members_[i];
    m.nonce = wire::randomNonce();
    wire::Envelope e;
    auto* h = e.mutable_hello();
    h->set_protocol_version(wire::kProtocolVersion);
    h->set_method(cfg_.method);
    h->set_client_name("ariadne-linktest");
    h->set_client_nonce(std::string(m.nonce.begin(), m.nonce.end()));
    const guidance::DeviceCapabilities caps;
    wire::toWire(h->mutable_caps()->mutable_workspace_lo(), caps.workspace_lo);
    wire::toWire(h->mutable_caps()->mutable_workspace_hi(), caps.workspace_hi);
    h->mutable_caps()->set_max_force(caps.max_force);
    h->mutable_caps()->set_max_stiffness(caps.max_stiffness);
    h->mutable_caps()->set_max_damping(caps.max_damping);
    h->mutable_caps()->set_max_force_rate(caps.max_force_rate);
    sendEnvelope(i, handshake_, e, wire::Stream::Control);
    m.state = Member::State::Hello;
    m.hello_at = nowNs();
  }

  void sendPose(std::size_t i, std::int64_t now) {
    Member& m = members_[i];
    wire::Envelope e;
    auto* p = e.mutable_pose();
    p->set_device_time_ns(now);
    wire::toWire(p->mutable_position(), m.position);
    wire::toWire(p->mutable_velocity(), Eigen::Vector3d::Zero());
    p->set_cell(-1);
    p->set_epoch(m.epoch);
    p->set_window(m.window);
    p->set_has_window(m.has_window);
    sendEnvelope(i, m.link, e, wire::Stream::Pose);
    const std::size_t slot = std::size_t(m.seq % m.ring.size());
    m.ring[slot] = now;
    m.acked[slot] = 0;
    ++m.seq;
    ++out_.seconds[secondOf(now)].sent;
    std::lock_guard<std::mutex> l(out_.m);
    ++out_.live_sent;
  }

  std::size_t secondOf(std::int64_t t) const {
    const std::int64_t s = (t - t0_) / 1'000'000'000;
    return std::size_t(std::clamp<std::int64_t>(s, 0, std::int64_t(out_.seconds.size()) - 1));
  }

  void onAnswer(Member& m, std::int64_t echo, std::int64_t now) {
    // The pose it answers: send times in the ring increase with the sequence number.
    const std::uint64_t n = m.ring.size();
    std::uint64_t lo = m.seq > n ? m.seq - n : 0, hi = m.seq;
    while (lo < hi) {
      const std::uint64_t mid = lo + (hi - lo) / 2;
      if (m.ring[mid % n] < echo) lo = mid + 1;
      else hi = mid;
    }
    if (lo >= m.seq || m.ring[lo % n] != echo) {
      ++out_.late;  // older than the ring, or not a pose of ours
      return;
    }
    if (m.acked[lo % n]) {
      ++out_.duplicates;
      return;
    }
    m.acked[lo % n] = 1;
    if (lo + 1 < m.highest_answered) ++out_.reordered;
    m.highest_answered = std::max(m.highest_answered, lo + 1);
    Second& s = out_.seconds[secondOf(echo)];
    ++s.answered;
    s.rtt.record(now - echo);
    std::lock_guard<std::mutex> l(out_.m);
    ++out_.live_answered;
    out_.live_rtt.record(now - echo);
  }

  void onDatagram(std::size_t i, std::span<const std::uint8_t> d) {
    Member& m = members_[i];
    const std::int64_t now = nowNs();
    wire::Envelope e;
    if (m.state == Member::State::Hello) {
      if (handshake_.unpack(d, e, false) != wire::FrameStatus::Ok) return;
      if (e.has_refused()) {
        m.refused = e.refused().reason();
        if (m.refused.find("busy") != std::string::npos) {  // planning is behind: ask again soon
          m.state = Member::State::Waiting;
          m.retry_at = now + 200'000'000;
        } else {
          m.state = Member::State::Failed;
        }
        return;
      }
      if (!e.has_welcome() || e.welcome().client_nonce() != std::string(m.nonce.begin(), m.nonce.end())) return;
      const auto& w = e.welcome();
      m.session = w.session_id();
      if (cfg_.key) {
        const std::string& sn = w.server_nonce();
        m.link.setKey(wire::sessionKey(*cfg_.key, m.nonce, std::vector<std::uint8_t>(sn.begin(), sn.end())));
      }
      m.link.setSession(m.session);
      const auto& sum = w.scene();
      m.assembler.emplace(int(sum.dim()), wire::fromWire(sum.lo()), wire::fromWire(sum.hi()));
      m.position = wire::fromWire(sum.init());
      m.state = Member::State::Open;
      return;
    }
    if (m.state != Member::State::Open) return;
    const auto st = m.link.unpack(d, e);
    if (st != wire::FrameStatus::Ok) {
      if (st == wire::FrameStatus::Replayed) ++out_.dropped_replayed;
      else if (st == wire::FrameStatus::Forged || st == wire::FrameStatus::TooShort) ++out_.dropped_forged;
      else ++out_.dropped_malformed;
      return;
    }
    if (e.has_heartbeat() && e.heartbeat().device_time_ns() > 0) {
      onAnswer(m, e.heartbeat().device_time_ns(), now);
    } else if (e.has_channel() && m.assembler) {
      if (m.assembler->add(e.channel()) == wire::WindowAssembler::Result::Complete) {
        m.has_window = true;
        m.epoch = m.assembler->epoch();
        m.window = m.assembler->window();
        ++out_.windows;
      }
    } else if (e.has_stats()) {
      m.stats_answered = true;
      m.server_received = e.stats().poses_received();
    }
  }

  const LinkTestConfig& cfg_;
  std::size_t first_;
  ThreadResult& out_;
  std::vector<Member> members_;
  std::unique_ptr<wire::ClientGroup> group_;
  wire::SecureLink handshake_;
  std::int64_t period_ns_ = 1'000'000, t0_ = 0;
};

nlohmann::json histogramJson(const LatenessHistogram& h) {
  return {{"p50", h.percentileUs(0.5)}, {"p90", h.percentileUs(0.9)}, {"p99", h.percentileUs(0.99)},
          {"max", h.maxUs()},           {"mean", h.meanUs()}};
}

}  // namespace

nlohmann::json runLinkTest(const LinkTestConfig& cfg, const std::function<void(const std::string&)>& progress,
                           const std::atomic<bool>& stop) {
  if (cfg.clients == 0) throw std::invalid_argument("--clients: at least 1");
  if (!(cfg.rate_hz > 0 && cfg.rate_hz <= 100000)) throw std::invalid_argument("--rate: outside (0, 100000] Hz");
  if (!(cfg.duration_s > 0 && cfg.duration_s <= 86400)) throw std::invalid_argument("--duration: outside (0, 86400] s");
  const int threads = int(std::clamp<std::size_t>(std::size_t(std::max(1, cfg.threads)), 1, cfg.clients));
  std::vector<std::unique_ptr<ThreadResult>> results;
  std::vector<std::unique_ptr<Sender>> senders;
  for (int t = 0; t < threads; ++t) {
    const std::size_t first = cfg.clients * std::size_t(t) / std::size_t(threads);
    const std::size_t last = cfg.clients * std::size_t(t + 1) / std::size_t(threads);
    results.push_back(std::make_unique<ThreadResult>());
    senders.push_back(std::make_unique<Sender>(cfg, first, last - first, t, *results.back()));
  }
  // Open every session (all threads at once), then start the streams together.
  std::atomic<int> opened{0};
  std::atomic<std::int64_t> t0{0};
  const std::int64_t drain = std::int64_t(std::max(0.5, 4e-3 * (cfg.impairment.delay_ms + cfg.impairment.jitter_ms)) * 1e9);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      prctl(PR_SET_TIMERSLACK, 1000UL);  // wake within 1 µs of a pose's time, not the default 50 µs
      try {
        senders[std::size_t(t)]->open();
      } catch (const std::exception& ex) {
        results[std::size_t(t)]->error = ex.what();
      }
      opened.fetch_add(1);
      while (t0.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (!results[std::size_t(t)]->error.empty()) return;
      try {
        senders[std::size_t(t)]->stream(t0.load(), drain, stop);
        senders[std::size_t(t)]->finish(200'000'000);
      } catch (const std::exception& ex) {
        results[std::size_t(t)]->error = ex.what();
      }
    });
  while (opened.load() < threads) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::size_t sessions = 0;
  for (const auto& r : results) sessions += r->opened;
  const int serverPid = cfg.server_pid > 0 ? cfg.server_pid : (cfg.transport == "udp" ? pidOfUdpPort(cfg.port) : 0);
  const double serverCpu0 = cpuSeconds(serverPid), selfCpu0 = selfCpuSeconds();
  const std::int64_t start = nowNs() + 20'000'000;
  t0 = start;
  // The progress line, once a second, while the streams run.
  std::int64_t nextLine = start + 1'000'000'000;
  const std::int64_t end = start + std::int64_t(cfg.duration_s * 1e9);
  // Resident memory, once a second; growth is counted from the end of a warm-up (a tenth of the
  // run, at least 1 s), after the first windows and buffers are allocated (a soak's measure).
  const int self = int(getpid());
  const std::int64_t warmEnd = start + std::int64_t(std::max(1.0, 0.1 * cfg.duration_s) * 1e9);
  std::int64_t nextSample = start, serverWarm = -1, serverRss = -1, serverMax = -1, selfWarm = -1, selfRss = -1,
               selfMax = -1;
  while (nowNs() < end && !stop.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (nowNs() >= nextSample) {
      serverRss = rssKb(serverPid);
      selfRss = rssKb(self);
      serverMax = std::max(serverMax, serverRss);
      selfMax = std::max(selfMax, selfRss);
      if (serverWarm < 0 && nowNs() >= warmEnd) serverWarm = serverRss, selfWarm = selfRss;
      nextSample += 1'000'000'000;
    }
    if (nowNs() < nextLine || !progress || sessions == 0) continue;
    std::uint64_t sent = 0, answered = 0;
    LatenessHistogram h;
    for (auto& r : results) {
      std::lock_guard<std::mutex> l(r->m);
      sent += r->live_sent;
      answered += r->live_answered;
      h.merge(r->live_rtt);
      r->live_sent = r->live_answered = 0;
      r->live_rtt.clear();
    }
    char line[256];
    std::snprintf(line, sizeof line,
                  "%4.0f s  %zu sessions  sent %llu  answered %llu  rtt p50 %.0f us  p99 %.0f us  max %.0f us",
                  double(nextLine - start) * 1e-9, sessions, static_cast<unsigned long long>(sent),
                  static_cast<unsigned long long>(answered), h.percentileUs(0.5), h.percentileUs(0.99), h.maxUs());
    progress(line);
    nextLine += 1'000'000'000;
  }
  const double serverCpu1 = cpuSeconds(serverPid), selfCpu1 = selfCpuSeconds();
  const double measured = double(std::min(nowNs(), end) - start) * 1e-9;
  for (auto& t : pool) t.join();

  // The report.
  std::uint64_t sent = 0, answered = 0, reordered = 0, duplicates = 0, late = 0, generatorLate = 0, windows = 0;
  std::uint64_t forged = 0, replayed = 0, malformed = 0, serverReceived = 0, statsAnswers = 0;
  std::map<std::string, std::uint64_t> refused;
  wire::ImpairCounters imp;
  std::string errors;
  LatenessHistogram total;
  std::vector<Second> seconds(results.front()->seconds.size());
  for (const auto& r : results) {
    for (std::size_t s = 0; s < seconds.size(); ++s) {
      seconds[s].sent += r->seconds[s].sent;
      seconds[s].answered += r->seconds[s].answered;
      seconds[s].rtt.merge(r->seconds[s].rtt);
    }
    reordered += r->reordered;
    duplicates += r->duplicates;
    late += r->late;
    generatorLate += r->generator_late;
    windows += r->windows;
    forged += r->dropped_forged;
    replayed += r->dropped_replayed;
    malformed += r->dropped_malformed;
    serverReceived += r->server_received;
    statsAnswers += r->stats_answers;
    for (const auto& [why, n] : r->refused) refused[why] += n;
    imp.passed += r->impairment.passed;
    imp.lost += r->impairment.lost;
    imp.outage_lost += r->impairment.outage_lost;
    imp.duplicated += r->impairment.duplicated;
    imp.reordered += r->impairment.reordered;
    imp.corrupted += r->impairment.corrupted;
    if (!r->error.empty()) errors += (errors.empty() ? "" : "; ") + r->error;
  }
  if (sessions == 0) {
    std::string why;
    for (const auto& [reason, n] : refused) why += (why.empty() ? "" : ", ") + reason + " (" + std::to_string(n) + ")";
    throw std::runtime_error("no session opened with " + (cfg.transport == "dds" ? "the dds server of scene " + cfg.scene_name
                                                                                 : cfg.host + ":" + std::to_string(cfg.port)) +
                             ": " + (errors.empty() ? why : errors));
  }
  nlohmann::json per = nlohmann::json::array();
  double worstSecondLoss = 0;
  for (std::size_t s = 0; s < seconds.size(); ++s) {
    if (seconds[s].sent == 0) continue;
    sent += seconds[s].sent;
    answered += seconds[s].answered;
    total.merge(seconds[s].rtt);
    const double loss = 1.0 - double(seconds[s].answered) / double(seconds[s].sent);
    worstSecondLoss = std::max(worstSecondLoss, loss);
    per.push_back({{"t", s}, {"sent", seconds[s].sent}, {"received", seconds[s].answered}, {"loss", loss},
                   {"rtt_us", histogramJson(seconds[s].rtt)}});
  }
  nlohmann::json j;
  j["clients"] = cfg.clients;
  j["transport"] = cfg.transport;
  j["rate_hz"] = cfg.rate_hz;
  j["duration_s"] = measured;
  j["sent"] = sent;
  j["received"] = answered;
  j["loss"] = sent ? 1.0 - double(answered) / double(sent) : 0.0;
  j["rtt_us"] = histogramJson(total);
  j["sessions"] = sessions;
  j["refused"] = refused;
  j["reordered"] = reordered;
  j["duplicates"] = duplicates;
  j["late_or_unknown"] = late;
  j["worst_second_loss"] = worstSecondLoss;
  j["generator_late_sends"] = generatorLate;
  j["windows_completed"] = windows;
  j["dropped"] = {{"forged", forged}, {"replayed", replayed}, {"malformed", malformed}};
  // What the server itself counted (its answers to a stats request at the end): tells loss on the
  // way there from loss on the way back.
  j["server_counted"] = {{"sessions_answering", statsAnswers}, {"datagrams_received", serverReceived}};
  if (serverPid > 0 && serverCpu0 >= 0 && serverCpu1 >= 0) {
    j["server_pid"] = serverPid;
    j["server_cpu_percent"] = 100.0 * (serverCpu1 - serverCpu0) / measured;
    // The server's whole CPU per answered pose: what one core of it can carry, whatever limits
    // the load generator on the same machine.
    j["server_cpu_us_per_pose"] = answered ? 1e6 * (serverCpu1 - serverCpu0) / double(answered) : 0.0;
  } else {
    j["server_pid"] = nullptr;
    j["server_cpu_percent"] = nullptr;
    j["server_cpu_us_per_pose"] = nullptr;
  }
  j["linktest_cpu_percent"] = 100.0 * (selfCpu1 - selfCpu0) / measured;
  const auto memory = [](std::int64_t warm, std::int64_t last, std::int64_t max) {
    return warm < 0 || last < 0 ? nlohmann::json(nullptr)
                                : nlohmann::json{{"after_warmup", warm}, {"end", last}, {"max", max}};
  };
  j["server_rss_kb"] = memory(serverWarm, serverRss, serverMax);
  j["server_rss_growth_kb"] = serverWarm >= 0 && serverRss >= 0 ? nlohmann::json(serverRss - serverWarm) : nullptr;
  j["linktest_rss_kb"] = memory(selfWarm, selfRss, selfMax);
  j["linktest_rss_growth_kb"] = selfWarm >= 0 && selfRss >= 0 ? nlohmann::json(selfRss - selfWarm) : nullptr;
  j["threads"] = threads;
  j["impairment"] = {{"applied", cfg.impairment.describe()}, {"passed", imp.passed},   {"lost", imp.lost},
                     {"outage_lost", imp.outage_lost},       {"duplicated", imp.duplicated},
                     {"reordered", imp.reordered},           {"corrupted", imp.corrupted}};
  j["per_second"] = per;
  if (!errors.empty()) j["errors"] = errors;
  return j;
}

}  // namespace ariadne::linktest
