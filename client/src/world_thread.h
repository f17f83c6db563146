#pragma once
// The simulated person's re-planning for a new goal or moved obstacles, on a thread of its own:
// the network thread asks (newest request wins), this thread builds the operator and the
// collision model and hands them to the loop through the worlds triple buffer. On the network
// thread it took 0.11 s on hole3d (seconds under TSan), and the watchdog faded the guidance at
// every goal change.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "ariadne/common/scene.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/haptic/contact.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/wire/channel_codec.h"
#include "handoff.h"
#include "session_recorder.h"

namespace ariadne::client {

// SE3: the slice the first world is built at, the scene's init orientation; nullopt elsewhere.
std::optional<Eigen::Quaterniond> firstSlice(const Scene& scene);
// SE2: the heading cut the first world is unrolled at, before a window names the plan's:
// opposite init's heading; nullopt elsewhere.
std::optional<double> firstCut(const Scene& scene);

// How a world is made from the session's scene for a goal and moved obstacles, by the world
// thread and by ariadne-replay alike: the scene with them, and the clearance field, kept while
// the obstacles stay where the last field was built for (it depends on them alone). Setup work.
class WorldMaker {
 public:
  // first: the first world's field (built for no moves), nullptr to build it on the first ask.
  WorldMaker(const Scene& scene, const guidance::WorkspaceMapping& mapping, double wall_reach,
             std::shared_ptr<const guidance::ClearanceField> first = nullptr)
      : scene_(scene),
        mapping_(mapping),
        wall_reach_(wall_reach),
        field_(std::move(first)),
        field_slice_(firstSlice(scene)),
        field_cut_(firstCut(scene)) {}
  // slice (SE3): the orientation the world is built at, as the scene's init orientation. cut
  // (SE2): the world as the guidance measures it, the heading an arc unrolled there
  // (headingInArc); the goal is given in the scene's radians.
  Scene scene(const Vec3& goal, const std::vector<wire::MovedObstacle>& moved,
              const std::optional<Eigen::Quaterniond>& slice = std::nullopt,
              const std::optional<double>& cut = std::nullopt) const;
  // The field for `checker`'s world, whose obstacles are moved as `moved` says and whose robot is
  // at `slice` (nullptr when guidance keeps no clearance).
  std::shared_ptr<const guidance::ClearanceField> field(CollisionChecker& checker,
                                                        const std::vector<wire::MovedObstacle>& moved,
                                                        const std::optional<Eigen::Quaterniond>& slice = std::nullopt,
                                                        const std::optional<double>& cut = std::nullopt);

 private:
  const Scene& scene_;
  const guidance::WorkspaceMapping& mapping_;
  double wall_reach_;  // robot radii; 0: no clearance field
  std::shared_ptr<const guidance::ClearanceField> field_;
  std::vector<wire::MovedObstacle> field_moves_;
  std::optional<Eigen::Quaterniond> field_slice_;
  std::optional<double> field_cut_;
};

class WorldThread {
 public:
  // Setup: the scene and mapping of the session, the operator's parameters, where to publish
  // (its front() is the first world, whose clearance field new goals keep while no obstacle
  // moves). `contact`, when the loop renders contact, prepares each new collision world for it.
  WorldThread(const Scene& scene, const guidance::WorkspaceMapping& mapping, const haptic::OperatorParams& op,
              haptic::TripleBuffer<WorldSlot>& worlds, const haptic::ContactRenderer* contact = nullptr,
              double wall_reach = 0, SessionRecorder* recorder = nullptr);
  ~WorldThread() { stop(); }
  WorldThread(const WorldThread&) = delete;
  WorldThread& operator=(const WorldThread&) = delete;

  void start();  // throws std::system_error when no thread can be made
  // Stops and joins; a re-plan under way is finished first. Idempotent.
  void stop();

  // Network thread: re-plan for this goal, these moved obstacles and (SE3) this slice or (SE2)
  // this heading cut when they differ from the last asked for. Never waits for the re-plan. May
  // throw std::bad_alloc.
  void follow(const Vec3& goal, const std::vector<wire::MovedObstacle>& moved,
              const std::optional<Eigen::Quaterniond>& slice = std::nullopt,
              const std::optional<double>& cut = std::nullopt);

  // Worlds published so far. Any thread.
  std::uint64_t built() const noexcept { return built_.load(std::memory_order_acquire); }

 private:
  struct Request {
    Vec3 goal;
    std::vector<wire::MovedObstacle> moved;
    std::optional<Eigen::Quaterniond> slice;
    std::optional<double> cut;
  };
  void body();

  const guidance::WorkspaceMapping& mapping_;
  haptic::OperatorParams op_;
  haptic::TripleBuffer<WorldSlot>& worlds_;
  const haptic::ContactRenderer* contact_;
  SessionRecorder* recorder_;  // --record: each world built (nullptr: none)
  // Network thread only: what was last asked for.
  Vec3 asked_goal_;
  std::vector<wire::MovedObstacle> asked_moved_;
  // SE3: the first world is built at the scene's init orientation.
  std::optional<Eigen::Quaterniond> asked_slice_;
  std::optional<double> asked_cut_;  // SE2: the first world's is firstCut()
  // Network thread ↔ world thread.
  std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<Request> request_;  // the newest not yet taken
  bool stop_ = false;
  std::atomic<std::uint64_t> built_{0};  // written by the world thread
  WorldMaker maker_;                     // world thread (the first world's field to begin with)
  std::thread thread_;
};

}  // namespace ariadne::client
