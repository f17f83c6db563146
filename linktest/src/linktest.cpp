#include "ariadne/linktest/linktest.h"

#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "ariadne/common/histogram.h"
#include "ariadne/wire/transport.h"
#include "proc_stat.h"
#include "sender.h"

namespace ariadne::linktest {

// --- requirements ---

const std::vector<std::string>& Requirement::keys() {
  static const std::vector<std::string> k{"loss",
                                          "rtt_p50_us",
                                          "rtt_p90_us",
                                          "rtt_p99_us",
                                          "rtt_max_us",
                                          "sent",
                                          "received",
                                          "sessions",
                                          "reordered",
                                          "duplicates",
                                          "server_cpu_percent",
                                          "server_cpu_us_per_pose",
                                          "generator_late_sends",
                                          "server_rss_growth_kb",
                                          "linktest_rss_growth_kb",
                                          "worst_second_loss"};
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

using Results = std::vector<std::unique_ptr<ThreadResult>>;

void checkConfig(const LinkTestConfig& cfg) {
  if (cfg.clients == 0) throw std::invalid_argument("--clients: at least 1");
  if (!(cfg.rate_hz > 0 && cfg.rate_hz <= 100000)) throw std::invalid_argument("--rate: outside (0, 100000] Hz");
  if (!(cfg.duration_s > 0 && cfg.duration_s <= 86400)) throw std::invalid_argument("--duration: outside (0, 86400] s");
}

// One sender thread: opens its sessions, waits for the common start t0, streams, then asks for
// the server's counts. An error ends the thread and is reported with the rest.
void senderThread(Sender& sender, ThreadResult& result, std::atomic<int>& opened, const std::atomic<std::int64_t>& t0,
                  std::int64_t drain, const std::atomic<bool>& stop) {
  prctl(PR_SET_TIMERSLACK, 1000UL);  // wake within 1 µs of a pose's time, not the default 50 µs
  try {
    sender.open();
  } catch (const std::exception& ex) {
    result.error = ex.what();
  }
  opened.fetch_add(1);
  while (t0.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (!result.error.empty()) return;
  try {
    sender.stream(t0.load(), drain, stop);
    sender.finish(200'000'000);
  } catch (const std::exception& ex) {
    result.error = ex.what();
  }
}

// The live counts of every thread since the last line, as one progress line; clears them.
std::string progressLine(const Results& results, double at_s, std::size_t sessions) {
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
                "%4.0f s  %zu sessions  sent %llu  answered %llu  rtt p50 %.0f us  p99 %.0f us  max %.0f us", at_s,
                sessions, static_cast<unsigned long long>(sent), static_cast<unsigned long long>(answered),
                h.percentileUs(0.5), h.percentileUs(0.99), h.maxUs());
  return line;
}

// A process's resident memory in KiB, sampled once a second (-1: not read).
struct Rss {
  std::int64_t warm = -1, last = -1, max = -1;  // warm: at the end of the warm-up
  void sample(std::int64_t kb) {
    last = kb;
    max = std::max(max, kb);
  }
  nlohmann::json json() const {
    return warm < 0 || last < 0 ? nlohmann::json(nullptr)
                                : nlohmann::json{{"after_warmup", warm}, {"end", last}, {"max", max}};
  }
  nlohmann::json growth() const { return warm >= 0 && last >= 0 ? nlohmann::json(last - warm) : nullptr; }
};

// What the main thread watched while the streams ran: CPU and memory of the server and of this
// process, and the time measured.
struct Watch {
  int server_pid = 0;
  double server_cpu0 = -1, server_cpu1 = -1, self_cpu0 = 0, self_cpu1 = 0;
  Rss server, self;
  double measured_s = 0;
};

// Starts the streams at a common t0 and watches them for the configured duration: a progress
// line once a second, and resident memory, whose growth is counted from the end of a warm-up (a
// tenth of the run, at least 1 s), after the first windows and buffers are allocated (a soak's
// measure).
Watch watchStreams(const LinkTestConfig& cfg, const Results& results, std::size_t sessions,
                   std::atomic<std::int64_t>& t0, const std::function<void(const std::string&)>& progress,
                   const std::atomic<bool>& stop) {
  Watch w;
  w.server_pid = cfg.server_pid > 0 ? cfg.server_pid
                                    : (cfg.transport == wire::TransportKind::Udp ? pidOfUdpPort(cfg.port) : 0);
  w.server_cpu0 = cpuSeconds(w.server_pid), w.self_cpu0 = selfCpuSeconds();
  const std::int64_t start = nowNs() + 20'000'000;
  t0 = start;
  std::int64_t nextLine = start + 1'000'000'000;
  const std::int64_t end = start + std::int64_t(cfg.duration_s * 1e9);
  const int self = int(getpid());
  const std::int64_t warmEnd = start + std::int64_t(std::max(1.0, 0.1 * cfg.duration_s) * 1e9);
  std::int64_t nextSample = start;
  while (nowNs() < end && !stop.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (nowNs() >= nextSample) {
      w.server.sample(rssKb(w.server_pid));
      w.self.sample(rssKb(self));
      if (w.server.warm < 0 && nowNs() >= warmEnd) w.server.warm = w.server.last, w.self.warm = w.self.last;
      nextSample += 1'000'000'000;
    }
    if (nowNs() < nextLine || !progress || sessions == 0) continue;
    progress(progressLine(results, double(nextLine - start) * 1e-9, sessions));
    nextLine += 1'000'000'000;
  }
  w.server_cpu1 = cpuSeconds(w.server_pid), w.self_cpu1 = selfCpuSeconds();
  w.measured_s = double(std::min(nowNs(), end) - start) * 1e-9;
  return w;
}

// Every thread's counts together.
struct Totals {
  std::vector<Second> seconds;
  std::uint64_t reordered = 0, duplicates = 0, late = 0, generator_late = 0, windows = 0;
  std::uint64_t forged = 0, replayed = 0, malformed = 0, server_received = 0, stats_answers = 0;
  std::map<std::string, std::uint64_t> refused;
  wire::ImpairCounters impaired;
  std::string errors;
};

Totals aggregate(const Results& results) {
  Totals t;
  t.seconds.resize(results.front()->seconds.size());
  for (const auto& r : results) {
    for (std::size_t s = 0; s < t.seconds.size(); ++s) {
      t.seconds[s].sent += r->seconds[s].sent;
      t.seconds[s].answered += r->seconds[s].answered;
      t.seconds[s].rtt.merge(r->seconds[s].rtt);
    }
    t.reordered += r->reordered;
    t.duplicates += r->duplicates;
    t.late += r->late;
    t.generator_late += r->generator_late;
    t.windows += r->windows;
    t.forged += r->dropped_forged;
    t.replayed += r->dropped_replayed;
    t.malformed += r->dropped_malformed;
    t.server_received += r->server_received;
    t.stats_answers += r->stats_answers;
    for (const auto& [why, n] : r->refused) t.refused[why] += n;
    t.impaired.passed += r->impairment.passed;
    t.impaired.lost += r->impairment.lost;
    t.impaired.outage_lost += r->impairment.outage_lost;
    t.impaired.duplicated += r->impairment.duplicated;
    t.impaired.reordered += r->impairment.reordered;
    t.impaired.corrupted += r->impairment.corrupted;
    if (!r->error.empty()) t.errors += (t.errors.empty() ? "" : "; ") + r->error;
  }
  return t;
}

std::string noSessionMessage(const LinkTestConfig& cfg, const Totals& t) {
  std::string why;
  for (const auto& [reason, n] : t.refused) why += (why.empty() ? "" : ", ") + reason + " (" + std::to_string(n) + ")";
  return "no session opened with " +
         (cfg.transport == wire::TransportKind::Dds ? "the dds server of scene " + cfg.scene_name
                                                    : cfg.host + ":" + std::to_string(cfg.port)) +
         ": " + (t.errors.empty() ? why : t.errors);
}

nlohmann::json histogramJson(const LatenessHistogram& h) {
  return {{"p50", h.percentileUs(0.5)},
          {"p90", h.percentileUs(0.9)},
          {"p99", h.percentileUs(0.99)},
          {"max", h.maxUs()},
          {"mean", h.meanUs()}};
}

// The seconds that had poses: their sums, their worst loss and the report's per_second.
struct SecondsSummary {
  std::uint64_t sent = 0, answered = 0;
  LatenessHistogram rtt;
  double worst_loss = 0;
  nlohmann::json per = nlohmann::json::array();
};

SecondsSummary summarise(const std::vector<Second>& seconds) {
  SecondsSummary sum;
  for (std::size_t s = 0; s < seconds.size(); ++s) {
    if (seconds[s].sent == 0) continue;
    sum.sent += seconds[s].sent;
    sum.answered += seconds[s].answered;
    sum.rtt.merge(seconds[s].rtt);
    const double loss = 1.0 - double(seconds[s].answered) / double(seconds[s].sent);
    sum.worst_loss = std::max(sum.worst_loss, loss);
    sum.per.push_back({{"t", s},
                       {"sent", seconds[s].sent},
                       {"received", seconds[s].answered},
                       {"loss", loss},
                       {"rtt_us", histogramJson(seconds[s].rtt)}});
  }
  return sum;
}

nlohmann::json report(const LinkTestConfig& cfg, int threads, std::size_t sessions, const Totals& t, const Watch& w) {
  const SecondsSummary sum = summarise(t.seconds);
  nlohmann::json j;
  j["clients"] = cfg.clients;
  j["transport"] = wire::toString(cfg.transport);
  j["rate_hz"] = cfg.rate_hz;
  j["duration_s"] = w.measured_s;
  j["sent"] = sum.sent;
  j["received"] = sum.answered;
  j["loss"] = sum.sent ? 1.0 - double(sum.answered) / double(sum.sent) : 0.0;
  j["rtt_us"] = histogramJson(sum.rtt);
  auto& bins = j["rtt_us"]["bins"] = nlohmann::json::array();  // [upper edge, count]: for plots
  sum.rtt.forEachBin([&](double us, std::uint64_t n) { bins.push_back({us, n}); });
  j["sessions"] = sessions;
  j["refused"] = t.refused;
  j["reordered"] = t.reordered;
  j["duplicates"] = t.duplicates;
  j["late_or_unknown"] = t.late;
  j["worst_second_loss"] = sum.worst_loss;
  j["generator_late_sends"] = t.generator_late;
  j["windows_completed"] = t.windows;
  j["dropped"] = {{"forged", t.forged}, {"replayed", t.replayed}, {"malformed", t.malformed}};
  // What the server itself counted (its answers to a stats request at the end): tells loss on the
  // way there from loss on the way back.
  j["server_counted"] = {{"sessions_answering", t.stats_answers}, {"datagrams_received", t.server_received}};
  if (w.server_pid > 0 && w.server_cpu0 >= 0 && w.server_cpu1 >= 0) {
    j["server_pid"] = w.server_pid;
    j["server_cpu_percent"] = 100.0 * (w.server_cpu1 - w.server_cpu0) / w.measured_s;
    // The server's whole CPU per answered pose: what one core of it can carry, whatever limits
    // the load generator on the same machine.
    j["server_cpu_us_per_pose"] = sum.answered ? 1e6 * (w.server_cpu1 - w.server_cpu0) / double(sum.answered) : 0.0;
  } else {
    j["server_pid"] = nullptr;
    j["server_cpu_percent"] = nullptr;
    j["server_cpu_us_per_pose"] = nullptr;
  }
  j["linktest_cpu_percent"] = 100.0 * (w.self_cpu1 - w.self_cpu0) / w.measured_s;
  j["server_rss_kb"] = w.server.json();
  j["server_rss_growth_kb"] = w.server.growth();
  j["linktest_rss_kb"] = w.self.json();
  j["linktest_rss_growth_kb"] = w.self.growth();
  j["threads"] = threads;
  const wire::ImpairCounters& imp = t.impaired;
  j["impairment"] = {{"applied", cfg.impairment.describe()},
                     {"passed", imp.passed},
                     {"lost", imp.lost},
                     {"outage_lost", imp.outage_lost},
                     {"duplicated", imp.duplicated},
                     {"reordered", imp.reordered},
                     {"corrupted", imp.corrupted}};
  j["per_second"] = sum.per;
  if (!t.errors.empty()) j["errors"] = t.errors;
  return j;
}

}  // namespace

nlohmann::json runLinkTest(const LinkTestConfig& cfg, const std::function<void(const std::string&)>& progress,
                           const std::atomic<bool>& stop) {
  checkConfig(cfg);
  const int threads = int(std::clamp<std::size_t>(std::size_t(std::max(1, cfg.threads)), 1, cfg.clients));
  Results results;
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
  const std::int64_t drain = std::int64_t(std::max(0.5, 4e-3 * (cfg.impairment.delay_ms + cfg.impairment.jitter_ms)) *
                                          1e9);
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < std::size_t(threads); ++t)
    pool.emplace_back([&, t] { senderThread(*senders[t], *results[t], opened, t0, drain, stop); });
  while (opened.load() < threads) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::size_t sessions = 0;
  for (const auto& r : results) sessions += r->opened;
  const Watch w = watchStreams(cfg, results, sessions, t0, progress, stop);
  for (auto& t : pool) t.join();
  const Totals totals = aggregate(results);
  if (sessions == 0) throw std::runtime_error(noSessionMessage(cfg, totals));
  return report(cfg, threads, sessions, totals, w);
}

}  // namespace ariadne::linktest
