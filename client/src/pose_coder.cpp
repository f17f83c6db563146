#include "ariadne/client/pose_coder.h"

#include <cmath>
#include <stdexcept>

namespace ariadne::client {

PoseCoding poseCodingOf(const std::string& name) {
  if (name == "every") return PoseCoding::Every;
  if (name == "deadband") return PoseCoding::Deadband;
  throw std::invalid_argument("--pose-coding: 'every' or 'deadband' (got '" + name + "')");
}

const char* toString(PoseCoding c) noexcept { return c == PoseCoding::Every ? "every" : "deadband"; }

void PoseCodingConfig::check() const {
  if (!(weber >= 0 && weber <= 10)) throw std::invalid_argument("--deadband-weber must be in [0, 10]");
  if (!(velocity_floor >= 0 && std::isfinite(velocity_floor)))
    throw std::invalid_argument("--deadband-floor must be a finite number >= 0 (m/s)");
  if (!(drift >= 0 && std::isfinite(drift)))
    throw std::invalid_argument("--deadband-drift must be a finite number >= 0 (m)");
  if (!(keepalive_s > 0 && keepalive_s <= 1)) throw std::invalid_argument("--keepalive-ms must be in (0, 1000]");
}

PoseCoder::PoseCoder(const PoseCodingConfig& c) noexcept
    : c_(c), keepalive_ns_(std::int64_t(std::llround(c.keepalive_s * 1e9))) {}

const char* PoseCoder::toString(Why w) noexcept {
  switch (w) {
    case Why::Held: return "held";
    case Why::Every: return "every";
    case Why::Forced: return "forced";
    case Why::Cell: return "cell";
    case Why::Velocity: return "velocity";
    case Why::Drift: return "drift";
    case Why::KeepAlive: return "keepalive";
  }
  return "?";
}

Eigen::Vector3d PoseCoder::predicted(std::int64_t t_ns) const noexcept {
  return sent_q_ + sent_v_ * (double(t_ns - sent_t_) * 1e-9);
}

PoseCoder::Why PoseCoder::decide(std::int64_t now_ns, std::int64_t t_ns, const Eigen::Vector3d& q,
                                 const Eigen::Vector3d& v, std::int32_t cell, bool force) const noexcept {
  if (c_.coding == PoseCoding::Every) return Why::Every;
  if (force || !have_sent_) return Why::Forced;
  // The server's windows follow the cell; going back to the cell sent before is a tremor on
  // the boundary (in narrow2d's strips it flipped the cell at every other pose).
  if (cell != sent_cell_ && cell != before_cell_) return Why::Cell;
  // Weber's law: a change is noticed when it is a fixed share of what was there; the floor
  // stands for the least change noticed at all.
  if ((v - sent_v_).norm() > c_.weber * sent_v_.norm() + c_.velocity_floor) return Why::Velocity;
  if ((q - predicted(t_ns)).norm() > c_.drift) return Why::Drift;
  if (now_ns - sent_at_ >= keepalive_ns_) return Why::KeepAlive;
  return Why::Held;
}

PoseCoder::Why PoseCoder::offer(std::int64_t now_ns, std::int64_t t_ns, const Eigen::Vector3d& q,
                                const Eigen::Vector3d& v, std::int32_t cell, bool force) noexcept {
  const Why w = decide(now_ns, t_ns, q, v, cell, force);
  ++counts_[std::size_t(w)];
  if (w == Why::Held) return w;
  have_sent_ = true;
  sent_at_ = now_ns;
  sent_t_ = t_ns;
  sent_q_ = q;
  sent_v_ = v;
  if (cell != sent_cell_) {
    before_cell_ = sent_cell_;
    sent_cell_ = cell;
  }
  return w;
}

std::uint64_t PoseCoder::sent() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t k = 1; k < kWhys; ++k) n += counts_[k];
  return n;
}

}  // namespace ariadne::client
