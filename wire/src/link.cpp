#include "ariadne/wire/link.h"

namespace ariadne::wire {

std::vector<std::uint8_t> SecureLink::pack(Envelope& e) {
  e.set_protocol_version(version_);
  e.set_session_id(session_);
  e.set_seq(++seq_);
  std::vector<std::uint8_t> d(e.ByteSizeLong());
  e.SerializeToArray(d.data(), int(d.size()));
  seal(d, mac_ ? &*mac_ : nullptr);
  ++c_.sent;
  return d;
}

FrameStatus SecureLink::unpack(std::span<const std::uint8_t> datagram, Envelope& out, bool check_replay) {
  std::span<const std::uint8_t> payload;
  FrameStatus s = open(datagram, mac_ ? &*mac_ : nullptr, payload);
  if (s == FrameStatus::Ok && !out.ParseFromArray(payload.data(), int(payload.size()))) s = FrameStatus::Malformed;
  if (s == FrameStatus::Ok && out.body_case() == Envelope::BODY_NOT_SET) s = FrameStatus::Malformed;
  if (s == FrameStatus::Ok && out.protocol_version() != kProtocolVersion) s = FrameStatus::VersionMismatch;
  if (s == FrameStatus::Ok && check_replay && (out.session_id() != session_ || !replay_.accept(out.seq())))
    s = FrameStatus::Replayed;
  switch (s) {
    case FrameStatus::Ok: ++c_.received; break;
    case FrameStatus::Oversized: ++c_.oversized; break;
    case FrameStatus::TooShort:
    case FrameStatus::Forged: ++c_.forged; break;
    case FrameStatus::Replayed: ++c_.replayed; break;
    case FrameStatus::Malformed: ++c_.malformed; break;
    case FrameStatus::VersionMismatch: ++c_.version; break;
  }
  return s;
}

}  // namespace ariadne::wire
