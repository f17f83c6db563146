#include "ariadne/wire/handshake.h"

#include <openssl/crypto.h>

#include <algorithm>
#include <chrono>

#include "ariadne/wire/convert.h"

namespace ariadne::wire {

namespace {
std::string bytes(const Nonce& n) { return std::string(n.begin(), n.end()); }
std::span<const std::uint8_t> span(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}
std::uint64_t wallClockUs() {
  return std::uint64_t(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}
}  // namespace

void makeHello(const HelloParams& p, const Nonce& nonce, Envelope& out) {
  out.Clear();
  auto* h = out.mutable_hello();
  h->set_protocol_version(p.protocol_version);
  h->set_method(p.method);
  h->set_client_name(p.client_name);
  h->set_client_nonce(bytes(nonce));
  auto* c = h->mutable_caps();
  toWire(c->mutable_workspace_lo(), p.caps.workspace_lo);
  toWire(c->mutable_workspace_hi(), p.caps.workspace_hi);
  c->set_max_force(p.caps.max_force);
  c->set_max_stiffness(p.caps.max_stiffness);
  c->set_max_damping(p.caps.max_damping);
  c->set_max_force_rate(p.caps.max_force_rate);
  c->set_max_speed(p.caps.max_speed);
}

DeviceCapabilities capsOf(const Hello& h) {
  DeviceCapabilities caps;
  caps.workspace_lo = fromWire(h.caps().workspace_lo());
  caps.workspace_hi = fromWire(h.caps().workspace_hi());
  caps.max_force = h.caps().max_force();
  caps.max_stiffness = h.caps().max_stiffness();
  caps.max_damping = h.caps().max_damping();
  caps.max_force_rate = h.caps().max_force_rate();
  caps.max_speed = h.caps().max_speed();
  return caps;
}

void makeWelcome(const Hello& hello, std::uint64_t session, const Nonce& server_nonce, std::uint32_t update_period_us,
                 const SceneSummary& scene, Envelope& out) {
  out.Clear();
  auto* w = out.mutable_welcome();
  w->set_protocol_version(kProtocolVersion);
  w->set_session_id(session);
  w->set_server_nonce(bytes(server_nonce));
  w->set_client_nonce(hello.client_nonce());
  w->set_method(hello.method());
  w->set_update_period_us(update_period_us);
  w->set_echo_ns(hello.echo_ns());
  *w->mutable_scene() = scene;
}

void makeChallenge(const Hello& hello, const std::string& cookie, Envelope& out) {
  out.Clear();
  auto* c = out.mutable_challenge();
  c->set_protocol_version(kProtocolVersion);
  c->set_client_nonce(hello.client_nonce());
  c->set_cookie(cookie);
  c->set_echo_ns(hello.echo_ns());
}

void makeRefused(RefusalCode code, const std::string& reason, Envelope& out) {
  out.Clear();
  auto* r = out.mutable_refused();
  r->set_reason(reason);
  r->set_protocol_version(kProtocolVersion);
  r->set_code(code);
}

Key serverSessionKey(const Key& psk, const Hello& hello, const Nonce& server_nonce) {
  return sessionKey(psk, span(hello.client_nonce()), server_nonce);
}

Answer acceptAnswer(std::span<const std::uint8_t> datagram, const std::optional<Key>& psk, std::uint32_t version,
                    const Nonce& nonce) {
  Answer a;
  SecureLink hs;
  hs.setKey(psk);
  Envelope e;
  const auto st = hs.unpack(datagram, e, false);
  if (st == FrameStatus::VersionMismatch ||
      (st == FrameStatus::Ok && e.has_welcome() && e.welcome().protocol_version() != version)) {
    a.kind = Answer::Kind::VersionMismatch;
    a.server_version = e.protocol_version();
    return a;
  }
  if (st != FrameStatus::Ok) return a;
  if (e.has_refused()) {
    a.kind = Answer::Kind::Refused;
    a.code = e.refused().code();
    a.reason = e.refused().reason();
    a.server_version = e.refused().protocol_version();
    return a;
  }
  if (e.has_challenge()) {
    const auto& c = e.challenge();
    if (c.client_nonce() != bytes(nonce) || c.cookie().empty() || c.cookie().size() > 64) return a;
    a.kind = Answer::Kind::Challenge;
    a.cookie = c.cookie();
    a.echo_ns = c.echo_ns();
    return a;
  }
  if (!e.has_welcome()) return a;
  const auto& w = e.welcome();
  if (w.client_nonce() != bytes(nonce)) return a;  // answers another attempt
  a.kind = Answer::Kind::Welcome;
  a.session = w.session_id();
  a.update_period_us = w.update_period_us();
  a.static_world = w.static_world();
  a.server_version = w.protocol_version();
  a.echo_ns = w.echo_ns();
  if (psk) a.session_key = sessionKey(*psk, nonce, span(w.server_nonce()));
  a.scene = w.scene();
  return a;
}

HelloAttempt::HelloAttempt(const HelloParams& p, const std::optional<Key>& psk) : p_(p), psk_(psk) {
  hs_.setKey(psk);
  hs_.setVersion(p.protocol_version);
}

double HelloAttempt::firstTimeoutS() const noexcept {
  if (srtt_s_ <= 0) return kFirstTimeoutS;
  return std::clamp(1.5 * srtt_s_, kMinTimeoutS, kMaxTimeoutS);
}

void HelloAttempt::begin(std::int64_t now_ns, std::uint64_t resume) {
  nonce_ = randomNonce();
  attempt_us_ = std::max(wallClockUs(), attempt_us_ + 1);
  resume_ = resume;
  next_ns_ = now_ns;
  interval_ns_ = std::int64_t(firstTimeoutS() * 1e9);
  copies_ = 0;
}

std::vector<std::uint8_t> HelloAttempt::copy(std::int64_t now_ns) {
  Envelope e;
  makeHello(p_, nonce_, e);
  auto* h = e.mutable_hello();
  h->set_cookie(cookie_);
  h->set_attempt_time_us(attempt_us_);
  h->set_echo_ns(now_ns);
  h->set_resume_session(resume_);
  next_ns_ = now_ns + interval_ns_;
  interval_ns_ = std::min(std::int64_t(double(interval_ns_) * 1.5), std::int64_t(kMaxTimeoutS * 1e9));
  ++copies_;
  return hs_.pack(e);
}

Answer HelloAttempt::take(std::span<const std::uint8_t> datagram, std::int64_t now_ns) {
  Answer a = acceptAnswer(datagram, psk_, p_.protocol_version, nonce_);
  if ((a.kind == Answer::Kind::Challenge || a.kind == Answer::Kind::Welcome) && a.echo_ns > 0 && a.echo_ns <= now_ns) {
    const double rtt = double(now_ns - a.echo_ns) * 1e-9;
    srtt_s_ = srtt_s_ > 0 ? 0.875 * srtt_s_ + 0.125 * rtt : rtt;
  }
  if (a.kind == Answer::Kind::Challenge) {
    cookie_ = a.cookie;
    next_ns_ = now_ns;  // the next copy, with the cookie, goes at once
    interval_ns_ = std::int64_t(firstTimeoutS() * 1e9);
  }
  return a;
}

Answer runAttempt(ClientTransport& t, HelloAttempt& attempt, double timeout_s, std::vector<std::uint8_t>* last_copy) {
  const auto clock = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  const std::int64_t deadline = clock() + std::int64_t(timeout_s * 1e9);
  attempt.begin(clock());
  std::array<std::uint8_t, 65536> buf{};
  Answer last;
  for (std::int64_t now = clock(); now < deadline; now = clock()) {
    if (attempt.due(now)) {
      const auto copy = attempt.copy(now);
      t.send(Stream::Control, copy);
      if (last_copy) *last_copy = copy;
    }
    if (!t.wait(double(std::min(attempt.nextDue(), deadline) - clock()) / 1e6)) continue;
    while (const std::size_t n = t.receive(buf)) {
      Answer a = attempt.take({buf.data(), n}, clock());
      if (a.kind == Answer::Kind::Welcome || a.kind == Answer::Kind::Refused || a.kind == Answer::Kind::VersionMismatch)
        return a;
      if (a.kind != Answer::Kind::Ignored) last = std::move(a);
    }
  }
  return last;
}

namespace {
Key randomKey() {
  Key k{};
  const auto a = randomNonce(), b = randomNonce();
  std::copy(a.begin(), a.end(), k.begin());
  std::copy(b.begin(), b.end(), k.begin() + a.size());
  return k;
}
}  // namespace

CookieJar::CookieJar() : mac_(randomKey()) {}

std::string CookieJar::at(std::int64_t period, const std::string& source) const {
  std::string msg(8, '\0');
  for (int i = 0; i < 8; ++i) msg[std::size_t(i)] = char((std::uint64_t(period) >> (8 * i)) & 0xff);
  msg += source;
  const auto t = mac_.tag(span(msg));
  return std::string(t.begin(), t.begin() + kBytes);
}

std::string CookieJar::make(const std::string& source, std::int64_t now_ns) const {
  return at(now_ns / kPeriodNs, source);
}

bool CookieJar::valid(const std::string& cookie, const std::string& source, std::int64_t now_ns) const {
  if (cookie.size() != kBytes) return false;
  const std::int64_t p = now_ns / kPeriodNs;
  for (std::int64_t k : {p, p - 1}) {
    const std::string c = at(k, source);
    if (CRYPTO_memcmp(c.data(), cookie.data(), kBytes) == 0) return true;
  }
  return false;
}

void RecentHellos::expire(std::int64_t now_ns) {
  while (!order_.empty() && now_ns - order_.front().first > kKeepNs) {
    by_nonce_.erase(order_.front().second);
    order_.pop_front();
  }
}

std::optional<std::uint64_t> RecentHellos::find(const std::string& nonce, std::int64_t now_ns) {
  expire(now_ns);
  const auto it = by_nonce_.find(nonce);
  if (it == by_nonce_.end()) return std::nullopt;
  return it->second;
}

bool RecentHellos::remember(const std::string& nonce, std::uint64_t session, std::int64_t now_ns) {
  expire(now_ns);
  if (by_nonce_.size() >= capacity_) return false;
  if (by_nonce_.emplace(nonce, session).second) order_.emplace_back(now_ns, nonce);
  return true;
}

}  // namespace ariadne::wire
