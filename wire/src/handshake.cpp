#include "ariadne/wire/handshake.h"

#include "ariadne/wire/convert.h"
#include "ariadne/wire/link.h"

namespace ariadne::wire {

namespace {
std::string bytes(const Nonce& n) { return std::string(n.begin(), n.end()); }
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
}

Nonce makeHello(const HelloParams& p, Envelope& out) {
  const Nonce nonce = randomNonce();
  makeHello(p, nonce, out);
  return nonce;
}

DeviceCapabilities capsOf(const Hello& h) {
  DeviceCapabilities caps;
  caps.workspace_lo = fromWire(h.caps().workspace_lo());
  caps.workspace_hi = fromWire(h.caps().workspace_hi());
  caps.max_force = h.caps().max_force();
  caps.max_stiffness = h.caps().max_stiffness();
  caps.max_damping = h.caps().max_damping();
  caps.max_force_rate = h.caps().max_force_rate();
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
  *w->mutable_scene() = scene;
}

void makeRefused(RefusalCode code, const std::string& reason, Envelope& out) {
  out.Clear();
  auto* r = out.mutable_refused();
  r->set_reason(reason);
  r->set_protocol_version(kProtocolVersion);
  r->set_code(code);
}

Key serverSessionKey(const Key& psk, const Hello& hello, const Nonce& server_nonce) {
  const std::string& cn = hello.client_nonce();
  return sessionKey(psk, std::span(reinterpret_cast<const std::uint8_t*>(cn.data()), cn.size()), server_nonce);
}

Answer acceptWelcome(std::span<const std::uint8_t> datagram, const std::optional<Key>& psk, std::uint32_t version,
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
  if (!e.has_welcome()) return a;
  const auto& w = e.welcome();
  if (w.client_nonce() != bytes(nonce)) return a;  // answers another Hello
  a.kind = Answer::Kind::Welcome;
  a.session = w.session_id();
  a.update_period_us = w.update_period_us();
  a.server_version = w.protocol_version();
  if (psk) {
    const std::string& sn = w.server_nonce();
    a.session_key = sessionKey(*psk, nonce, std::span(reinterpret_cast<const std::uint8_t*>(sn.data()), sn.size()));
  }
  a.scene = w.scene();
  return a;
}

}  // namespace ariadne::wire
