#pragma once
// The file --record writes and ariadne-replay reads (docs/record.md): a magic line, then
// records of one type byte, a little-endian u32 length and the payload. Numbers are
// little-endian, doubles IEEE 754 binary64, so a replay reads back exactly what the loop used.
#include <Eigen/Core>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ariadne::client::session {

inline constexpr std::string_view kMagic = "ARIADNE-RECORD 1\n";
inline constexpr std::uint32_t kMaxRecord = 64u << 20;  // bytes: a reader refuses a longer record

enum class Type : std::uint8_t {
  Header = 'H',  // JSON: versions, scene, method, mapping, device, contact
  Window = 'W',  // u64 serial, u32 chunks, each u32 length + a ChannelUpdate as received
  // u64 serial, goal (3 f64), u32 moved, each u32 index + rotation (9 f64) + translation (3 f64); then
  // (appended: older records end before it) u8 what follows, bit 0 an SE3 slice (x, y, z, w: 4 f64),
  // bit 1 an SE2 heading cut (f64).
  World = 'O',
  Request = 'R',  // JSON: a goal change or obstacle move the client asked for
  Ticks = 'T',    // u32 count, then count ticks of kTickBytes
  End = 'E',      // u64 ticks recorded, u64 ticks dropped (the ring was full)
};

// What a tick's flags say.
inline constexpr std::uint8_t kStep = 1;   // the force stage ran: f is what it commanded
inline constexpr std::uint8_t kReset = 2;  // the device came back: the proxy started again at p first
inline constexpr std::uint8_t kFault = 4;  // the device failed (or refused the force): zero force

// One tick of the loop, as it read and commanded the device (device frame). Serials: the
// window and world it rendered from (0: the first world; no window yet).
struct TickRecord {
  std::uint64_t tick = 0;
  double t = 0, dt = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  double gain = 1, damping = 0, resume = 1;
  std::uint64_t bundle = 0, world = 0;
  std::uint8_t flags = 0;
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
};
inline constexpr std::size_t kTickBytes = 137;

// Appends little-endian values to a byte string (the writer's thread; allocates).
class Writer {
 public:
  explicit Writer(std::string& out) : out_(out) {}
  void u8(std::uint8_t x) { out_.push_back(char(x)); }
  void u32(std::uint32_t x) { raw(&x, 4); }
  void u64(std::uint64_t x) { raw(&x, 8); }
  void f64(double x) { raw(&x, 8); }
  void vec(const Eigen::Vector3d& x) {
    for (int a = 0; a < 3; ++a) f64(x[a]);
  }
  void bytes(std::string_view b) { out_.append(b.data(), b.size()); }
  void tick(const TickRecord& r) {
    u64(r.tick);
    f64(r.t);
    f64(r.dt);
    vec(r.p);
    vec(r.v);
    f64(r.gain);
    f64(r.damping);
    f64(r.resume);
    u64(r.bundle);
    u64(r.world);
    u8(r.flags);
    vec(r.f);
  }

 private:
  void raw(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }  // x86, ARM: little-endian
  std::string& out_;
};

// Reads a payload back, refusing to read past its end (std::out_of_range naming what it wanted).
class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  std::size_t left() const noexcept { return in_.size() - at_; }
  std::uint8_t u8(const char* what) {
    std::uint8_t x;
    raw(&x, 1, what);
    return x;
  }
  std::uint32_t u32(const char* what) {
    std::uint32_t x;
    raw(&x, 4, what);
    return x;
  }
  std::uint64_t u64(const char* what) {
    std::uint64_t x;
    raw(&x, 8, what);
    return x;
  }
  double f64(const char* what) {
    double x;
    raw(&x, 8, what);
    return x;
  }
  Eigen::Vector3d vec(const char* what) {
    Eigen::Vector3d x;
    for (int a = 0; a < 3; ++a) x[a] = f64(what);
    return x;
  }
  std::string_view bytes(std::size_t n, const char* what) {
    if (n > left())
      throw std::out_of_range(std::string(what) + ": " + std::to_string(n) + " bytes, " + std::to_string(left()) +
                              " left in the record");
    const std::string_view b = in_.substr(at_, n);
    at_ += n;
    return b;
  }
  TickRecord tick() {
    TickRecord r;
    r.tick = u64("tick");
    r.t = f64("t");
    r.dt = f64("dt");
    r.p = vec("p");
    r.v = vec("v");
    r.gain = f64("gain");
    r.damping = f64("damping");
    r.resume = f64("resume");
    r.bundle = u64("window serial");
    r.world = u64("world serial");
    r.flags = u8("flags");
    r.f = vec("force");
    return r;
  }

 private:
  void raw(void* p, std::size_t n, const char* what) { std::memcpy(p, bytes(n, what).data(), n); }
  std::string_view in_;
  std::size_t at_ = 0;
};

}  // namespace ariadne::client::session
