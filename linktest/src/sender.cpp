#include "sender.h"

#include <algorithm>
#include <cmath>

#include "ariadne/netsim/impair.h"
#include "ariadne/wire/convert.h"
#include "ariadne/wire/version.h"

namespace ariadne::linktest {

Sender::Sender(const LinkTestConfig& cfg, std::size_t first, std::size_t count, int index, ThreadResult& out)
    : cfg_(cfg), first_(first), out_(out), members_(count) {
  wire::TransportConfig tc;
  tc.kind = cfg.transport;
  tc.host = cfg.host;
  tc.port = cfg.port;
  tc.scene_name = cfg.scene_name;
  tc.dds_domain = cfg.dds_domain;
  netsim::Impairment imp = cfg.impairment;
  imp.seed += std::uint64_t(index) * 7919;  // each thread its own stream
  group_ = netsim::makeClientGroup(tc, count, imp);
  period_ns_ = std::int64_t(1e9 / cfg.rate_hz);
  const std::size_t ring = std::size_t(std::clamp(cfg.rate_hz * 4, 64.0, 16384.0));
  for (auto& m : members_) {
    m.ring.assign(ring, 0);
    m.acked.assign(ring, 0);
  }
  out_.seconds.resize(std::size_t(std::ceil(cfg.duration_s)) + 1);
}

void Sender::open() {
  // DDS: wait for discovery first, or the first Hellos are lost; if no server matched, the
  // Hellos below still try until the handshake timeout.
  (void)group_->ready(cfg_.handshake_timeout_s * 1000);
  const std::int64_t deadline = nowNs() + std::int64_t(cfg_.handshake_timeout_s * 1e9);
  const int maxPending = std::max(1, cfg_.max_pending_hellos);
  for (;;) {
    const std::int64_t now = nowNs();
    int pending = 0;
    std::size_t done = 0;
    for (std::size_t i = 0; i < members_.size(); ++i) {
      Member& m = members_[i];
      if (m.state == Member::State::Hello && m.attempt->due(now)) sendHello(i, now);  // a copy, same nonce
      pending += m.state == Member::State::Hello;
      done += m.state == Member::State::Open || m.state == Member::State::Failed;
    }
    if (done == members_.size() || now >= deadline) break;
    for (std::size_t i = 0; i < members_.size() && pending < maxPending; ++i) {
      Member& m = members_[i];
      if (m.state != Member::State::Waiting || now < m.retry_at) continue;
      sendHello(i, now);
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

void Sender::stream(std::int64_t t0, std::int64_t drain_ns, const std::atomic<bool>& stop) {
  t0_ = t0;
  const std::int64_t end = t0 + std::int64_t(cfg_.duration_s * 1e9);
  // Sessions are spread over the period, as independent devices would be.
  std::vector<std::size_t> open;
  for (std::size_t i = 0; i < members_.size(); ++i)
    if (members_[i].state == Member::State::Open) open.push_back(i);
  const std::size_t total = std::max<std::size_t>(1, cfg_.clients);
  for (std::size_t k = 0; k < open.size(); ++k)
    members_[open[k]].next_pose = t0 +
                                  std::int64_t(double(period_ns_) * double((first_ + open[k]) % total) / double(total));
  std::sort(open.begin(), open.end(),
            [&](std::size_t a, std::size_t b) { return members_[a].next_pose < members_[b].next_pose; });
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

void Sender::finish(std::int64_t wait_ns) {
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
  out_.impairment = netsim::impairCounters(*group_);
}

void Sender::sendEnvelope(std::size_t i, wire::SecureLink& l, wire::Envelope& e, wire::Stream s) {
  const auto d = l.pack(e);
  group_->send(i, s, d);
}

void Sender::sendHello(std::size_t i, std::int64_t now) {
  Member& m = members_[i];
  if (!m.attempt) {
    wire::HelloParams p;
    p.method = cfg_.method;
    p.client_name = "ariadne-linktest";
    m.attempt.emplace(p, cfg_.key);
    m.attempt->begin(now);
  }
  group_->send(i, wire::Stream::Control, m.attempt->copy(now));
  m.state = Member::State::Hello;
}

void Sender::sendPose(std::size_t i, std::int64_t now) {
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

std::size_t Sender::secondOf(std::int64_t t) const {
  const std::int64_t s = (t - t0_) / 1'000'000'000;
  return std::size_t(std::clamp<std::int64_t>(s, 0, std::int64_t(out_.seconds.size()) - 1));
}

void Sender::onAnswer(Member& m, std::int64_t echo, std::int64_t now) {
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

void Sender::onHandshake(Member& m, std::span<const std::uint8_t> d, std::int64_t now) {
  // A server of another version is not answered: its Hellos time out as "no answer".
  const wire::Answer a = m.attempt->take(d, now);
  if (a.kind == wire::Answer::Kind::Refused) {
    m.refused = a.reason;
    if (a.code == wire::REFUSAL_BUSY) {  // planning is behind: ask again soon, the same attempt
      m.state = Member::State::Waiting;
      m.retry_at = now + 200'000'000;
    } else {
      m.state = Member::State::Failed;
    }
    return;
  }
  if (a.kind != wire::Answer::Kind::Welcome) return;
  m.session = a.session;
  if (a.session_key) m.link.setKey(*a.session_key);
  m.link.setSession(m.session);
  m.assembler.emplace(int(a.scene.dim()), wire::fromWire(a.scene.lo()), wire::fromWire(a.scene.hi()));
  m.position = wire::fromWire(a.scene.init());
  m.state = Member::State::Open;
}

void Sender::onDatagram(std::size_t i, std::span<const std::uint8_t> d) {
  Member& m = members_[i];
  const std::int64_t now = nowNs();
  if (m.state == Member::State::Hello) {
    onHandshake(m, d, now);
    return;
  }
  if (m.state != Member::State::Open) return;
  wire::Envelope e;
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

}  // namespace ariadne::linktest
