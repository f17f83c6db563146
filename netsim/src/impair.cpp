#include "ariadne/netsim/impair.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <spdlog/spdlog.h>

#include <stdexcept>

namespace ariadne::netsim {

using wire::PeerId;
using wire::Stream;
using wire::TransportStats;

bool Impairment::any() const noexcept {
  return loss > 0 || delay_ms > 0 || jitter_ms > 0 || reorder > 0 || duplicate > 0 || corrupt > 0 || !outages.empty();
}

void Impairment::validate() const {
  auto probability = [](double p, const char* name) {
    if (!(p >= 0 && p <= 1))
      throw std::invalid_argument(std::string("--") + name + ": " + std::to_string(p) +
                                  " is not a probability in [0, 1]");
  };
  auto millis = [](double v, const char* name) {
    if (!(v >= 0 && v <= 60000))
      throw std::invalid_argument(std::string("--") + name + ": " + std::to_string(v) + " ms is outside [0, 60000]");
  };
  probability(loss, "loss");
  probability(reorder, "reorder");
  probability(duplicate, "duplicate");
  probability(corrupt, "corrupt");
  millis(delay_ms, "delay-ms");
  millis(jitter_ms, "jitter-ms");
  for (const auto& o : outages)
    if (!(o.start_s >= 0 && std::isfinite(o.start_s) && o.duration_s > 0 && std::isfinite(o.duration_s)))
      throw std::invalid_argument("--outage: needs a start >= 0 and a duration > 0 (got " + std::to_string(o.start_s) +
                                  ":" + std::to_string(o.duration_s) + ")");
}

std::string Impairment::describe() const {
  if (!any()) return "none";
  std::ostringstream s;
  const char* sep = "";
  auto item = [&](const std::string& text) {
    s << sep << text;
    sep = ", ";
  };
  if (loss > 0) item("loss " + std::to_string(loss).substr(0, 5));
  if (delay_ms > 0 || jitter_ms > 0) {
    std::ostringstream d;
    d << "delay " << delay_ms << "±" << jitter_ms << " ms";
    item(d.str());
  }
  if (reorder > 0) item("reorder " + std::to_string(reorder).substr(0, 5));
  if (duplicate > 0) item("duplicate " + std::to_string(duplicate).substr(0, 5));
  if (corrupt > 0) item("corrupt " + std::to_string(corrupt).substr(0, 5));
  for (const auto& o : outages) {
    std::ostringstream d;
    d << "outage " << o.duration_s << " s at " << o.start_s << " s";
    item(d.str());
  }
  s << sep << "seed " << seed;
  return s.str();
}

namespace {

std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
// A datagram held back for reordering goes anyway after this long, when nothing overtook it.
constexpr std::int64_t kMaxHoldNs = 50'000'000;

struct Held {
  std::size_t who = 0;  // peer id or group member; 0 on a client
  Stream stream = Stream::Control;
  std::vector<std::uint8_t> bytes;
};

// One direction of an impaired link: the fate of each datagram is drawn when it enters, and it
// waits in a queue ordered by its release time.
class Path {
 public:
  Path(const Impairment& imp, std::uint64_t direction, std::int64_t t0, ImpairCounters& c)
      : imp_(imp), rng_(imp.seed * 0x9E3779B97F4A7C15ull + direction), t0_(t0), c_(c) {}

  void admit(std::int64_t now, std::size_t who, Stream s, std::span<const std::uint8_t> d) {
    if (inOutage(now)) {
      ++c_.outage_lost;
      return;
    }
    if (coin(imp_.loss)) {
      ++c_.lost;
      return;
    }
    const bool twice = coin(imp_.duplicate);
    if (twice) ++c_.duplicated;
    const bool hold = coin(imp_.reorder);
    for (int k = 0; k < (twice ? 2 : 1); ++k) {
      Held h{who, s, {d.begin(), d.end()}};
      if (!h.bytes.empty() && coin(imp_.corrupt)) {
        std::uniform_int_distribution<std::size_t> bit(0, 8 * h.bytes.size() - 1);
        const std::size_t b = bit(rng_);
        h.bytes[b / 8] ^= std::uint8_t(1u << (b % 8));
        ++c_.corrupted;
      }
      const std::int64_t due = now + delayNs();
      if (k == 0 && hold) {
        if (held_) queue(held_due_, std::move(*held_));  // one held at a time
        held_ = std::move(h);
        held_due_ = due;
        ++c_.reordered;
        continue;
      }
      queue(due, std::move(h));
      if (held_) {  // the held one goes right behind the one that overtook it
        queue(std::max(held_due_, due), std::move(*held_));
        held_.reset();
      }
    }
  }

  // The next datagram due by `now`, if any. A datagram due in an outage is lost.
  bool take(std::int64_t now, Held& out) {
    if (held_ && now >= held_due_ + kMaxHoldNs) {
      queue(held_due_ + kMaxHoldNs, std::move(*held_));
      held_.reset();
    }
    while (!q_.empty() && q_.begin()->first.first <= now) {
      auto node = q_.extract(q_.begin());
      if (inOutage(now)) {
        ++c_.outage_lost;
        continue;
      }
      out = std::move(node.mapped());
      ++c_.passed;
      return true;
    }
    return false;
  }

  std::int64_t nextDue() const {
    std::int64_t t = q_.empty() ? kNever : q_.begin()->first.first;
    if (held_) t = std::min(t, held_due_ + kMaxHoldNs);
    return t;
  }

 private:
  bool coin(double p) { return p > 0 && (p >= 1 || std::uniform_real_distribution<double>(0, 1)(rng_) < p); }
  std::int64_t delayNs() {
    double ms = imp_.delay_ms;
    if (imp_.jitter_ms > 0) ms += std::uniform_real_distribution<double>(-imp_.jitter_ms, imp_.jitter_ms)(rng_);
    return std::int64_t(std::max(0.0, ms) * 1e6);
  }
  bool inOutage(std::int64_t now) const {
    const double t = double(now - t0_) * 1e-9;
    for (const auto& o : imp_.outages)
      if (t >= o.start_s && t < o.start_s + o.duration_s) return true;
    return false;
  }
  void queue(std::int64_t due, Held&& h) { q_.emplace(std::make_pair(due, order_++), std::move(h)); }

  Impairment imp_;
  std::mt19937_64 rng_;
  std::int64_t t0_;
  ImpairCounters& c_;
  std::map<std::pair<std::int64_t, std::uint64_t>, Held> q_;  // by (release time, arrival order)
  std::optional<Held> held_;
  std::int64_t held_due_ = 0;
  std::uint64_t order_ = 0;
};

// Milliseconds to wait until `next`, rounded up so that a due datagram is never missed by a
// wait that ends just short of it.
int waitMs(std::int64_t now, std::int64_t next) {
  if (next <= now) return 0;
  return int(std::min<std::int64_t>((next - now + 999'999) / 1'000'000, 1'000'000));
}

// Both directions of one impaired endpoint.
struct Link {
  explicit Link(const Impairment& imp) : t0(nowNs()), in(imp, 1, t0, counters), out(imp, 2, t0, counters) {}
  std::int64_t t0;
  ImpairCounters counters;
  Path in, out;
  Held scratch, out_scratch;  // apart: a send from inside a delivery must not overwrite it
};

// The receive loop of the sides that hand datagrams to a callback (server, group): deliver what
// is due (at most `max`); when nothing is, wait on the inner transport until the next release
// or the deadline (`wait(now, next)`, next == now: do not wait), and look once more at the end.
template <class Deliver, class Flush, class Wait>
void receiveLoop(Link& l, std::int64_t until, int max, Deliver&& deliver, Flush&& flush, Wait&& wait) {
  for (bool last = false;;) {
    const std::int64_t now = nowNs();
    flush(now);
    int delivered = 0;
    while (delivered < max && l.in.take(now, l.scratch)) {
      deliver(l.scratch);
      ++delivered;
    }
    if (delivered > 0 || last) return;
    if (now >= until) {
      last = true;
      wait(now, now);
      continue;
    }
    wait(now, std::min({until, l.in.nextDue(), l.out.nextDue()}));
  }
}

TransportStats withCounters(TransportStats s, const ImpairCounters& c) {
  s.impaired = c;
  return s;
}

class ImpairedServer final : public ServerTransport {
 public:
  ImpairedServer(std::unique_ptr<ServerTransport> inner, const Impairment& imp) : inner_(std::move(inner)), l_(imp) {}

  void receive(int timeout_ms, const std::function<void(std::span<const std::uint8_t>, PeerId)>& on) override {
    const auto pull = [this](std::span<const std::uint8_t> d, PeerId p) {
      l_.in.admit(nowNs(), p, Stream::Control, d);
    };
    receiveLoop(
        l_, nowNs() + std::int64_t(timeout_ms) * 1'000'000, kMaxDrain, [&](const Held& h) { on(h.bytes, h.who); },
        [this](std::int64_t now) { flush(now); },
        [&](std::int64_t now, std::int64_t next) { inner_->receive(waitMs(now, next), pull); });
    flush();  // what the deliveries answered goes out by the end of receive(), as unimpaired
  }
  void send(PeerId peer, Stream stream, std::span<const std::uint8_t> d) override {
    const std::int64_t now = nowNs();
    l_.out.admit(now, peer, stream, d);
    flush(now);
  }
  void flush() override {
    flush(nowNs());
    inner_->flush();
  }
  std::string peerName(PeerId peer) const override { return inner_->peerName(peer); }
  std::string describe() const override { return inner_->describe(); }
  void forget(PeerId peer) override { inner_->forget(peer); }
  PeerId adopt(PeerId peer) override { return inner_->adopt(peer); }
  std::uint64_t oversized() const noexcept override { return inner_->oversized(); }
  std::uint16_t port() const noexcept override { return inner_->port(); }
  TransportStats stats() const override { return withCounters(inner_->stats(), l_.counters); }

 private:
  void flush(std::int64_t now) {
    while (l_.out.take(now, l_.out_scratch))
      inner_->send(l_.out_scratch.who, l_.out_scratch.stream, l_.out_scratch.bytes);
  }
  std::unique_ptr<ServerTransport> inner_;
  Link l_;
};

class ImpairedClient final : public ClientTransport {
 public:
  ImpairedClient(std::unique_ptr<ClientTransport> inner, const Impairment& imp) : inner_(std::move(inner)), l_(imp) {}

  bool wait(double timeout_ms) override {
    const std::int64_t until = nowNs() + std::int64_t(std::max(0.0, timeout_ms) * 1e6);
    for (bool last = false;;) {
      const std::int64_t now = nowNs();
      flush(now);
      if (ready_ || (ready_ = l_.in.take(now, l_.scratch))) return true;
      if (last) return false;
      if (now >= until) {
        last = true;
        pull();
        continue;
      }
      const std::int64_t next = std::min({until, l_.in.nextDue(), l_.out.nextDue()});
      if (inner_->wait(double(next - now) * 1e-6)) pull();
    }
  }
  std::size_t receive(std::span<std::uint8_t> buf) override {
    const std::int64_t now = nowNs();
    flush(now);
    if (!ready_) {
      pull();  // what it pulls is stamped after `now`: take by a fresh clock
      ready_ = l_.in.take(nowNs(), l_.scratch);
    }
    if (!ready_) return 0;
    ready_ = false;
    const std::size_t n = std::min(buf.size(), l_.scratch.bytes.size());
    std::copy_n(l_.scratch.bytes.begin(), n, buf.begin());
    return n;
  }
  void send(Stream stream, std::span<const std::uint8_t> d) override {
    const std::int64_t now = nowNs();
    l_.out.admit(now, 0, stream, d);
    flush(now);
  }
  std::string describe() const override { return inner_->describe(); }
  bool ready(double timeout_ms) override { return inner_->ready(timeout_ms); }
  TransportStats stats() const override { return withCounters(inner_->stats(), l_.counters); }

 private:
  void pull() {
    const std::int64_t now = nowNs();
    while (const std::size_t n = inner_->receive(rx_)) l_.in.admit(now, 0, Stream::Control, std::span(rx_.data(), n));
  }
  void flush(std::int64_t now) {
    while (l_.out.take(now, l_.out_scratch)) inner_->send(l_.out_scratch.stream, l_.out_scratch.bytes);
  }
  std::unique_ptr<ClientTransport> inner_;
  Link l_;
  bool ready_ = false;  // l_.scratch holds a datagram due that receive() has not handed out
  std::array<std::uint8_t, 65536> rx_{};
};

class ImpairedGroup final : public ClientGroup {
 public:
  ImpairedGroup(std::unique_ptr<ClientGroup> inner, const Impairment& imp) : inner_(std::move(inner)), l_(imp) {}
  std::size_t size() const override { return inner_->size(); }
  void receive(double timeout_ms, const std::function<void(std::size_t, std::span<const std::uint8_t>)>& on) override {
    const auto pull = [this](std::size_t m, std::span<const std::uint8_t> d) {
      l_.in.admit(nowNs(), m, Stream::Control, d);
    };
    receiveLoop(
        l_, nowNs() + std::int64_t(std::max(0.0, timeout_ms) * 1e6), kMaxDrain,
        [&](const Held& h) { on(h.who, h.bytes); }, [this](std::int64_t now) { flush(now); },
        [&](std::int64_t now, std::int64_t next) { inner_->receive(double(next - now) * 1e-6, pull); });
  }
  void send(std::size_t member, Stream stream, std::span<const std::uint8_t> d) override {
    const std::int64_t now = nowNs();
    l_.out.admit(now, member, stream, d);
    flush(now);
  }
  std::string describe() const override { return inner_->describe(); }
  bool ready(double timeout_ms) override { return inner_->ready(timeout_ms); }
  TransportStats stats() const override { return withCounters(inner_->stats(), l_.counters); }

 private:
  void flush(std::int64_t now) {
    while (l_.out.take(now, l_.out_scratch))
      inner_->send(l_.out_scratch.who, l_.out_scratch.stream, l_.out_scratch.bytes);
  }
  std::unique_ptr<ClientGroup> inner_;
  Link l_;
};

}  // namespace

std::unique_ptr<ServerTransport> impair(std::unique_ptr<ServerTransport> inner, const Impairment& imp) {
  imp.validate();
  return std::make_unique<ImpairedServer>(std::move(inner), imp);
}
std::unique_ptr<ClientTransport> impair(std::unique_ptr<ClientTransport> inner, const Impairment& imp) {
  imp.validate();
  return std::make_unique<ImpairedClient>(std::move(inner), imp);
}
std::unique_ptr<ClientGroup> impair(std::unique_ptr<ClientGroup> inner, const Impairment& imp) {
  imp.validate();
  return std::make_unique<ImpairedGroup>(std::move(inner), imp);
}

namespace {
template <class T>
std::unique_ptr<T> wrapIfImpaired(std::unique_ptr<T> t, const Impairment& imp) {
  if (!imp.any()) return t;
  spdlog::warn("link impaired: {}", imp.describe());
  return impair(std::move(t), imp);
}
}  // namespace

std::unique_ptr<ServerTransport> makeServerTransport(const wire::TransportConfig& c, const Impairment& imp) {
  return wrapIfImpaired(wire::makeServerTransport(c), imp);
}
std::unique_ptr<ClientTransport> makeClientTransport(const wire::TransportConfig& c, const Impairment& imp) {
  return wrapIfImpaired(wire::makeClientTransport(c), imp);
}
std::unique_ptr<ClientGroup> makeClientGroup(const wire::TransportConfig& c, std::size_t members,
                                             const Impairment& imp) {
  return wrapIfImpaired(wire::makeClientGroup(c, members), imp);
}

void addImpairmentOptions(CLI::App& app, ImpairmentOptions& o) {
  const char* g = "Link impairment (user space, each way)";
  app.add_option("--loss", o.imp.loss, "probability that a datagram is lost")->group(g);
  app.add_option("--delay-ms", o.imp.delay_ms, "added one-way delay, ms")->group(g);
  app.add_option("--jitter-ms", o.imp.jitter_ms, "the delay varies uniformly within ± this, ms")->group(g);
  app.add_option("--reorder", o.imp.reorder, "probability that a datagram is overtaken by the next")->group(g);
  app.add_option("--duplicate", o.imp.duplicate, "probability that a datagram arrives twice")->group(g);
  app.add_option("--corrupt", o.imp.corrupt, "probability that one bit of a datagram flips")->group(g);
  app.add_option("--outage", o.outages, "cut the link D seconds long, T seconds in: T:D (repeatable)")->group(g);
  app.add_option("--impair-seed", o.imp.seed, "the impairment's seed")->group(g);
}

Impairment finishImpairment(const ImpairmentOptions& o) {
  Impairment imp = o.imp;
  for (const auto& s : o.outages) {
    const auto colon = s.find(':');
    Outage out;
    std::size_t used1 = 0, used2 = 0;
    try {
      if (colon == std::string::npos) throw std::invalid_argument("");
      out.start_s = std::stod(s.substr(0, colon), &used1);
      out.duration_s = std::stod(s.substr(colon + 1), &used2);
    } catch (const std::exception&) {
      throw std::invalid_argument("--outage: expected T:D in seconds, got '" + s + "'");
    }
    if (used1 != colon || used2 != s.size() - colon - 1)
      throw std::invalid_argument("--outage: expected T:D in seconds, got '" + s + "'");
    imp.outages.push_back(out);
  }
  imp.validate();
  return imp;
}

}  // namespace ariadne::netsim
