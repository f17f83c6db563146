#include "ariadne/client/replay.h"

#include <spdlog/spdlog.h>

#include <fstream>
#include <map>
#include <memory>
#include <optional>

#include "ariadne/common/error.h"
#include "ariadne/common/tool.h"
#include "ariadne/kautham/problem.h"
#include "ariadne/wire/frame.h"
#include "force_stage.h"
#include "handoff.h"
#include "session_header.h"
#include "session_record.h"
#include "window_guidance.h"
#include "world_thread.h"

namespace ariadne::client {

nlohmann::json ReplayResult::toJson() const {
  const auto v = [](const Eigen::Vector3d& x) { return nlohmann::json::array({x.x(), x.y(), x.z()}); };
  nlohmann::json j = {{"scene", scene},
                      {"ticks", ticks},
                      {"compared", compared},
                      {"mismatched", mismatched},
                      {"fault_ticks", fault_ticks},
                      {"windows", windows},
                      {"worlds", worlds},
                      {"requests", requests},
                      {"max_difference_n", max_difference_n},
                      {"complete", complete},
                      {"passed", passed()}};
  if (first_mismatch_tick >= 0)
    j["first_mismatch"] = {
        {"tick", first_mismatch_tick}, {"recorded_n", v(first_recorded)}, {"replayed_n", v(first_replayed)}};
  return j;
}

namespace {

struct RecordedWorld {
  Eigen::Vector3d goal;
  std::vector<wire::MovedObstacle> moved;
  std::optional<Eigen::Quaterniond> slice;  // SE3
  std::optional<double> cut;                // SE2
  std::size_t bytes = 0;                    // of its record
};

struct RecordedWindow {
  std::vector<std::string> chunks;
  std::size_t bytes = 0;
};

// One world as the client's world thread builds it (WorldMaker): the collision model for
// contact and the clearance field.
struct ReplayWorld {
  std::unique_ptr<CollisionChecker> checker;
  std::shared_ptr<const guidance::ClearanceField> field;
};

class Replayer {
 public:
  Replayer(std::istream& in, const std::string& name, const ReplayOptions& o) : path_(name), opt_(o), in_(in) {}

  ReplayResult run() {
    std::string magic(session::kMagic.size(), '\0');
    in_.read(magic.data(), std::streamsize(magic.size()));
    if (!in_ || magic != session::kMagic) throw InputError(path_, 0, "not a session record (--record): no magic line");
    session::Type type{};
    std::string payload;
    if (!next(type, payload) || type != session::Type::Header) fail("the first record is not the header");
    setUp(payload);
    while (next(type, payload)) {
      try {
        take(type, payload);
      } catch (const std::out_of_range& e) {
        fail(std::string("a short record: ") + e.what());
      }
    }
    if (!r_.complete) spdlog::warn("{}: no end record (the client did not stop): replayed what is there", path_);
    return r_;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(path_, 0, "at byte " + std::to_string(record_at_) + ": " + what);
  }

  // The next record, or false at the end of the file.
  bool next(session::Type& type, std::string& payload) {
    record_at_ = std::uint64_t(in_.tellg());
    char head[5];
    in_.read(head, 5);
    if (in_.gcount() == 0) return false;
    if (in_.gcount() != 5) fail("the file ends inside a record's head (truncated)");
    type = session::Type(std::uint8_t(head[0]));
    std::uint32_t n;
    std::memcpy(&n, head + 1, 4);
    if (n > session::kMaxRecord) fail("a record of " + std::to_string(n) + " bytes, more than any the client writes");
    // A megabyte at a time: a length that claims more than the file holds allocates no more.
    payload.clear();
    while (payload.size() < n) {
      const std::size_t part = std::min<std::size_t>(n - payload.size(), std::size_t(1) << 20), at = payload.size();
      payload.resize(at + part);
      in_.read(payload.data() + at, std::streamsize(part));
      if (std::size_t(in_.gcount()) != part) fail("the file ends inside a record (truncated)");
    }
    return true;
  }

  void setUp(const std::string& text) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
      setup_ = parseRecordHeader(j);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    if (setup_.ariadne_version != kProjectVersion)
      fail("recorded by Ariadne " + setup_.ariadne_version + ", this is " + kProjectVersion +
           ": forces are reproduced by the build that recorded them");
    const std::string file = opt_.scene_file.empty() ? setup_.scene_file : opt_.scene_file;
    if (sceneDigest(file) != setup_.scene_sha)
      throw InputError(file, 0, "this scene file differs from the recorded session's (" + setup_.scene_file + ")");
    std::vector<std::string> dirs = setup_.model_dirs;
    dirs.insert(dirs.end(), opt_.model_dirs.begin(), opt_.model_dirs.end());
    scene_ = kautham::loadAnyScene(file, dirs);
    r_.scene = scene_.name;
    guidance::GuidanceGains felt;
    felt.paper_local_paths = setup_.paper_local_paths;
    gains_ = guidance::gainsInScene(felt, setup_.mapping);
    maker_.emplace(scene_, setup_.mapping, setup_.wall_reach);
    // The first world as the loop made it: the scene (SE3: at init's slice), SE2 unrolled at the
    // first cut.
    const Scene first = maker_->scene(scene_.goal, {}, std::nullopt, firstCut(scene_));
    world_.checker = std::make_unique<CollisionChecker>(first);
    world_.field = maker_->field(*world_.checker, {}, firstSlice(scene_), firstCut(scene_));
    Vec3 start = first.init;  // SE2: at the device's arc, as the loop starts its proxy
    if (scene_.topology() == Space::SE2) {
      heading_radius_ = robotSwing(scene_);
      start.z() = setup_.mapping.offset.z();
    }
    stage_.configure(setup_.caps, gains_, setup_.mapping, setup_.contact, setup_.contact_params, *world_.checker,
                     world_.field.get(), start, first.dim);
  }

  void take(session::Type type, const std::string& payload) {
    session::Reader in(payload);
    switch (type) {
      case session::Type::Window: {
        const std::uint64_t serial = in.u64("window serial");
        const std::uint32_t n = in.u32("chunk count");
        std::vector<std::string> chunks;
        for (std::uint32_t k = 0; k < n; ++k) chunks.emplace_back(in.bytes(in.u32("chunk length"), "chunk"));
        held_ += payload.size();
        if (held_ > kMaxHeld) fail("more than 256 MiB of windows and worlds that no tick renders");
        RecordedWindow& slot = windows_[serial];
        held_ -= slot.bytes;  // a repeated serial replaces the earlier one
        slot = {std::move(chunks), payload.size()};
        ++r_.windows;
        return;
      }
      case session::Type::World: {
        const std::uint64_t serial = in.u64("world serial");
        RecordedWorld w;
        w.goal = in.vec("goal");
        const std::uint32_t n = in.u32("moved count");
        if (n > in.left()) fail("more moved obstacles than the record holds");
        for (std::uint32_t k = 0; k < n; ++k) {
          wire::MovedObstacle m;
          m.index = in.u32("obstacle index");
          Eigen::Matrix3d R;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) R(a, b) = in.f64("rotation");
          m.pose.linear() = R;
          m.pose.translation() = in.vec("translation");
          if (!R.allFinite() || !m.pose.translation().allFinite() ||
              !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9))
            fail("world " + std::to_string(serial) + " moves obstacle " + std::to_string(m.index) +
                 " to a pose that is not a rotation and a finite translation");
          w.moved.push_back(m);
        }
        if (in.left() > 0) readTurn(w, serial, in);
        held_ += payload.size();
        if (held_ > kMaxHeld) fail("more than 256 MiB of windows and worlds that no tick renders");
        w.bytes = payload.size();
        RecordedWorld& slot = worlds_[serial];
        held_ -= slot.bytes;
        slot = std::move(w);
        ++r_.worlds;
        return;
      }
      case session::Type::Request: ++r_.requests; return;
      case session::Type::Ticks: {
        const std::uint32_t n = in.u32("tick count");
        for (std::uint32_t k = 0; k < n; ++k) tick(in.tick());
        return;
      }
      case session::Type::End: {
        const std::uint64_t ticks = in.u64("ticks"), dropped = in.u64("dropped");
        if (dropped > 0) fail(std::to_string(dropped) + " ticks were lost while recording (the disk fell behind)");
        if (ticks != r_.ticks)
          fail("the end record counts " + std::to_string(ticks) + " ticks, the file holds " + std::to_string(r_.ticks));
        r_.complete = true;
        return;
      }
      case session::Type::Header: fail("a second header");
    }
    fail("an unknown record type " + std::to_string(int(type)));
  }

  // What a world's record appends: its slice (SE3) and heading cut (SE2), each checked.
  void readTurn(RecordedWorld& w, std::uint64_t serial, session::Reader& in) {
    const std::uint8_t what = in.u8("world's turn");
    if (what > 3) fail("world " + std::to_string(serial) + " says " + std::to_string(what) + " follows it");
    if (what & 1) {
      double x[4];
      for (double& c : x) c = in.f64("slice");
      const Eigen::Quaterniond q(x[3], x[0], x[1], x[2]);
      if (!q.coeffs().allFinite() || std::fabs(q.norm() - 1) > 1e-6)
        fail("world " + std::to_string(serial) + "'s slice is not a unit quaternion");
      w.slice = q;
    }
    if (what & 2) {
      w.cut = in.f64("heading cut");
      if (!(std::fabs(*w.cut) <= kPi + 1e-12)) fail("world " + std::to_string(serial) + "'s heading cut is no heading");
    }
  }

  // The tick as the loop ran it: the window it took, the proxy started again after a failing
  // device, the world it took, then the force stage.
  void tick(const session::TickRecord& t) {
    // Ticks follow each other; a force the device refused repeats its tick as a failure.
    if (r_.ticks > 0 && t.tick != last_tick_ + 1 && t.tick != last_tick_)
      fail("tick " + std::to_string(t.tick) + " follows tick " + std::to_string(last_tick_) +
           ": ticks are missing (lost while recording)");
    last_tick_ = t.tick;
    ++r_.ticks;
    if (t.bundle != bundle_serial_) installBundle(t);
    if (!(t.flags & session::kStep)) {
      ++r_.fault_ticks;
      return;
    }
    if (t.flags & session::kReset) stage_.resetContact(world_.checker.get(), setup_.mapping.toScene(t.p));
    if (t.world != world_serial_) installWorld(t);
    const ForceStage::Out o = stage_.step(t.p, t.v, t.dt, t.gain, t.damping, t.resume);
    ++r_.compared;
    const double d = (o.f - t.f).cwiseAbs().maxCoeff();
    r_.max_difference_n = std::max(r_.max_difference_n, d);
    if (!(d <= opt_.tolerance_n)) {
      if (r_.mismatched++ == 0) {
        r_.first_mismatch_tick = std::int64_t(t.tick);
        r_.first_recorded = t.f;
        r_.first_replayed = o.f;
      }
    }
  }

  void installBundle(const session::TickRecord& t) {
    const auto w = windows_.find(t.bundle);
    if (w == windows_.end())
      fail("tick " + std::to_string(t.tick) + " renders window " + std::to_string(t.bundle) +
           ", which the record holds nowhere before it");
    wire::WindowAssembler a(scene_.dim, scene_.lo, scene_.hi);
    for (const auto& bytes : w->second.chunks) {
      wire::ChannelUpdate u;
      if (!u.ParseFromString(bytes)) fail("window " + std::to_string(t.bundle) + " holds a chunk that does not parse");
      a.add(u);
    }
    if (!a.complete()) fail("window " + std::to_string(t.bundle) + " is not complete");
    auto b = std::make_unique<Bundle>();
    try {
      installWindow(*b, a, setup_.method, gains_, scene_.dim, setup_.session, heading_radius_);
    } catch (const std::exception& e) {
      fail("window " + std::to_string(t.bundle) + ": " + e.what());
    }
    stage_.replace(setup_.method != wire::METHOD_NONE ? b->method : nullptr);
    if (heading_radius_ > 0) stage_.setHeadingRange(b->model.lo.z(), 2 * kPi * heading_radius_);
    bundle_ = std::move(b);  // the stage now points into the new one: the old one may go
    bundle_serial_ = t.bundle;
    // Serials only grow: this window and older ones are never rendered again.
    for (auto it = windows_.begin(); it != std::next(w); ++it) held_ -= it->second.bytes;
    windows_.erase(windows_.begin(), std::next(w));
  }

  void installWorld(const session::TickRecord& t) {
    const auto w = worlds_.find(t.world);
    if (w == worlds_.end())
      fail("tick " + std::to_string(t.tick) + " renders world " + std::to_string(t.world) +
           ", which the record holds nowhere before it");
    ReplayWorld next;
    const RecordedWorld& rw = w->second;
    next.checker = std::make_unique<CollisionChecker>(maker_->scene(rw.goal, rw.moved, rw.slice, rw.cut));
    stage_.prepareWorld(*next.checker);
    next.field = maker_->field(*next.checker, rw.moved, rw.slice, rw.cut);
    stage_.setWorld(next.checker.get(), next.field.get());
    world_ = std::move(next);
    world_serial_ = t.world;
    for (auto it = worlds_.begin(); it != std::next(w); ++it) held_ -= it->second.bytes;
    worlds_.erase(worlds_.begin(), std::next(w));
  }

  std::string path_;
  ReplayOptions opt_;
  std::istream& in_;
  std::uint64_t record_at_ = 0;
  RecordedSetup setup_;
  Scene scene_;
  double heading_radius_ = 0;  // SE2: the arc measure's radius
  guidance::GuidanceGains gains_;
  ForceStage stage_;
  std::optional<WorldMaker> maker_;  // once the scene is loaded
  ReplayWorld world_;
  std::unique_ptr<Bundle> bundle_;
  std::uint64_t bundle_serial_ = 0, world_serial_ = 0;
  std::map<std::uint64_t, RecordedWindow> windows_;
  std::map<std::uint64_t, RecordedWorld> worlds_;
  static constexpr std::size_t kMaxHeld = std::size_t(256) << 20;
  std::size_t held_ = 0;  // bytes of windows and worlds read and not yet rendered (about)
  std::uint64_t last_tick_ = 0;
  ReplayResult r_;
};

}  // namespace

ReplayResult replaySession(const std::string& path, const ReplayOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot be read");
  return replaySession(in, path, options);
}

ReplayResult replaySession(std::istream& in, const std::string& name, const ReplayOptions& options) {
  return Replayer(in, name, options).run();
}

}  // namespace ariadne::client
