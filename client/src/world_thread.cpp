#include "world_thread.h"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <spdlog/spdlog.h>

namespace ariadne::client {

namespace {
bool sameSlice(const std::optional<Eigen::Quaterniond>& a, const std::optional<Eigen::Quaterniond>& b) {
  return a.has_value() == b.has_value() && (!a || a->angularDistance(*b) <= 1e-9);
}
}  // namespace

std::optional<Eigen::Quaterniond> firstSlice(const Scene& scene) {
  if (scene.topology() != Space::SE3) return std::nullopt;
  return Eigen::Quaterniond(rpyRotation(scene.init_rpy));
}

std::optional<double> firstCut(const Scene& scene) {
  if (scene.topology() != Space::SE2) return std::nullopt;
  return wrapAngle(scene.init.z() + kPi);
}

Scene WorldMaker::scene(const Vec3& goal, const std::vector<wire::MovedObstacle>& moved,
                        const std::optional<Eigen::Quaterniond>& slice, const std::optional<double>& cut) const {
  Scene s = scene_;
  s.goal = goal;
  if (slice && s.topology() == Space::SE3) s.init_rpy = rpyOf(slice->toRotationMatrix());
  for (const auto& m : moved)
    if (m.index < s.obstacles.size()) s.obstacles[m.index].pose = m.pose;
  if (cut && s.topology() == Space::SE2) s = headingInArc(s, robotSwing(scene_), *cut);
  return s;
}

std::shared_ptr<const guidance::ClearanceField> WorldMaker::field(CollisionChecker& checker,
                                                                  const std::vector<wire::MovedObstacle>& moved,
                                                                  const std::optional<Eigen::Quaterniond>& slice,
                                                                  const std::optional<double>& cut) {
  if (wall_reach_ > 0 &&
      (!field_ || !wire::sameMoves(moved, field_moves_) || !sameSlice(slice, field_slice_) || cut != field_cut_)) {
    field_ = std::make_shared<const guidance::ClearanceField>(
        guidance::guidanceClearance(checker, wall_reach_, mapping_));
    field_moves_ = moved;
    field_slice_ = slice;
    field_cut_ = cut;
  }
  return field_;
}

WorldThread::WorldThread(const Scene& scene, const guidance::WorkspaceMapping& mapping,
                         const haptic::OperatorParams& op, haptic::TripleBuffer<WorldSlot>& worlds,
                         const haptic::ContactRenderer* contact, double wall_reach, SessionRecorder* recorder)
    : mapping_(mapping),
      op_(op),
      worlds_(worlds),
      contact_(contact),
      recorder_(recorder),
      asked_goal_(scene.goal),
      asked_slice_(firstSlice(scene)),
      asked_cut_(firstCut(scene)),
      maker_(scene, mapping, wall_reach, worlds.front().clearance) {}  // setup, before the loop runs

void WorldThread::start() {
  thread_ = std::thread([this] { body(); });
}

void WorldThread::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> l(mutex_);
    stop_ = true;
  }
  cv_.notify_one();
  thread_.join();
}

void WorldThread::follow(const Vec3& goal, const std::vector<wire::MovedObstacle>& moved,
                         const std::optional<Eigen::Quaterniond>& slice, const std::optional<double>& cut) {
  const bool newGoal = (goal - asked_goal_).norm() >= 1e-12, newMoves = !wire::sameMoves(moved, asked_moved_);
  const bool newSlice = slice && !sameSlice(slice, asked_slice_);
  const bool newCut = cut && cut != asked_cut_;
  if (slice) asked_slice_ = slice;
  if (cut) asked_cut_ = cut;
  if (!newGoal && !newMoves && !newSlice && !newCut) return;
  if (newCut) spdlog::info("heading cut now at {:.4f} rad: the contact world is rebuilt", *cut);
  if (newGoal) spdlog::info("goal now ({}, {}, {}): the operator re-plans", goal.x(), goal.y(), goal.z());
  if (newMoves) spdlog::info("{} obstacle(s) moved: the operator re-plans", moved.size());
  if (newSlice) {
    const Eigen::Vector3d r = rpyOf(slice->toRotationMatrix());
    spdlog::info("slice now at rpy ({:.4f}, {:.4f}, {:.4f}): the contact world is rebuilt", r.x(), r.y(), r.z());
  }
  asked_goal_ = goal;
  asked_moved_ = moved;
  {
    std::lock_guard<std::mutex> l(mutex_);
    request_ = Request{goal, moved, asked_slice_, asked_cut_};
  }
  cv_.notify_one();
}

// The slot a new world replaces is freed here, not on the loop.
void WorldThread::body() {
  sched_param normal{};  // created by the SCHED_FIFO loop thread: not real-time itself
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  // Below the network thread too: a re-plan (hundreds of milliseconds in 3-D) must never keep
  // datagrams waiting on a busy machine. Best effort: a refusal leaves it at the default.
  (void)setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 10);
  for (;;) {
    Request r;
    {
      std::unique_lock<std::mutex> l(mutex_);
      cv_.wait(l, [&] { return stop_ || request_.has_value(); });
      if (stop_) return;
      r = std::move(*request_);
      request_.reset();
    }
    try {
      const Scene s = maker_.scene(r.goal, r.moved, r.slice, r.cut);
      worlds_.back().op = std::make_unique<haptic::SimulatedOperator>(s, mapping_, op_);
      worlds_.back().checker = std::make_unique<CollisionChecker>(s);
      if (contact_) contact_->prepare(*worlds_.back().checker);
      worlds_.back().clearance = maker_.field(*worlds_.back().checker, r.moved, r.slice, r.cut);
      const std::uint64_t serial = built_.load(std::memory_order_relaxed) + 1;
      worlds_.back().serial = serial;
      if (recorder_) recorder_->world(serial, r.goal, r.moved, r.slice, r.cut);  // ahead of every tick that renders it
      worlds_.publish();
      built_.store(serial, std::memory_order_release);
    } catch (const std::exception& ex) {
      spdlog::error("the operator could not re-plan: {}", ex.what());
    }
  }
}

}  // namespace ariadne::client
