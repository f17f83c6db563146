#include "guidance_loop.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "ariadne/guidance/mapping.h"

namespace ariadne::client {

GuidanceLoop::GuidanceLoop(const ClientConfig& cfg, const Scene& scene, const guidance::WorkspaceMapping& mapping,
                           const guidance::GuidanceGains& gains, Handoff& handoff, ClientView* view,
                           haptic::HapticDevice* device, haptic::SimulatedStylus* stylus, SessionRecorder* recorder)
    : cfg_(cfg),
      scene_(scene),
      mapping_(mapping),
      h_(handoff),
      view_(view),
      mouse_(cfg.device == DeviceKind::Mouse),
      guides_(cfg.method != wire::METHOD_NONE),
      device_(device),
      stylus_(device ? stylus : nullptr),
      caps_(device ? device->capabilities() : DeviceCapabilities{}),
      recorder_(recorder),
      mouse_q_(scene.init),
      mouse_p_(mapping.toDevice(scene.init)) {
  if (!mouse_ && !device_) throw std::invalid_argument("the guidance loop needs a device or the view's mouse");
  if (scene.topology() == Space::SE3) {
    init_q_ = Eigen::Quaterniond(rpyRotation(scene.init_rpy));
    object_q_ = init_q_;
    senses_orientation_ = device_ && caps_.orientation;
  }
  if (device_ && !cfg.device_faults.empty()) faulty_.emplace(*device_, haptic::FaultPlan::parse(cfg.device_faults));
  dev_ = faulty_ ? static_cast<haptic::HapticDevice*>(&*faulty_) : device_;
  if (scene.topology() == Space::SE2) {  // the arc measure (scene: headingInArc's)
    heading_radius_ = scene.heading_scale;
    heading_period_ = 2 * kPi * scene.heading_scale;
    if (device_ && caps_.orientation) {
      turning_.emplace(guidance::turningLever(scene, mapping));
      turning_->reset(*dev_);
    }
  }
  if (stylus_) {
    stylus_->addMass(cfg.op.mass);
    Vec3 at = mapping.toDevice(scene.init);
    if (turning_) {
      at.z() = 0;  // the stylus's z is not the heading's: its yaw is
      stylus_->addInertia(cfg.op.mass * turning_->lever() * turning_->lever());
    }
    stylus_->place(at, Vec3::Zero());
  }
  h_.worlds.back().op = std::make_unique<haptic::SimulatedOperator>(scene, mapping, cfg.op);
  h_.worlds.back().checker = std::make_unique<CollisionChecker>(scene);
  if (cfg.wall_reach > 0)
    h_.worlds.back().clearance = std::make_shared<const guidance::ClearanceField>(
        guidance::guidanceClearance(*h_.worlds.back().checker, cfg.wall_reach, mapping));
  h_.worlds.publish();
  h_.worlds.update();
  op_ = h_.worlds.front().op.get();
  checker_ = h_.worlds.front().checker.get();
  op_->reset(cfg.seed);
  // SE2: the proxy starts at the device's arc (the mapping's zero at init's heading), not at the
  // world's unrolled init, which may lie a turn away.
  Vec3 start = scene.init;
  if (heading_radius_ > 0) start.z() = mapping.offset.z();
  stage_.configure(caps_, gains, mapping, cfg.contact, cfg.contact_params, *checker_, h_.worlds.front().clearance.get(),
                   start, scene.dim);
  h_.watchdog.configure(cfg.watchdog);
  const double longest = guidance::sceneExtent(scene.lo, scene.hi, scene.dim);
  tol_ = cfg.goal_tolerance > 0 ? cfg.goal_tolerance : 0.01 * longest;
  f_.goal = scene.goal;
}

// The user's position and velocity, device frame: the device's, or the page's mouse. The mouse's
// velocity is the step over the time since the last position (held between them), zero when the
// mouse rests. The device's reading is judged (haptic::readingProblem): a failing device is
// named in the return (nullptr: none). Real-time safe.
const char* GuidanceLoop::readUser(std::uint64_t tick, double dt, Vec3& p, Vec3& v) noexcept {
  if (!mouse_) {
    const haptic::DeviceStatus ps = dev_->position(p), vs = dev_->velocity(v);
    const char* problem = haptic::readingProblem(dev_->capabilities(), ps, vs, p, v);
    if (!problem && heading_radius_ > 0) readTurn(p, v);
    return problem;
  }
  if (view_->takeMouse(mouse_q_)) {
    const Vec3 np = mapping_.toDevice(mouse_q_);
    const double since = double(std::max<std::uint64_t>(1, tick - mouse_tick_)) * dt;
    mouse_v_ = since < 0.1 ? Vec3((np - mouse_p_) / since) : Vec3::Zero();
    mouse_p_ = np;
    mouse_tick_ = tick;
  } else if (double(tick - mouse_tick_) * dt > 0.1) {
    mouse_v_.setZero();
  }
  p = mouse_p_;
  v = mouse_v_.allFinite() ? mouse_v_ : Vec3::Zero();
  return nullptr;
}

// A tick the device read badly: zero force now, one episode counted (the client logs it off this
// thread), no pose published (the server keeps the last good one; the link's keep-alives hold
// the session); then the run ends or the loop waits (DeviceFaultPolicy). Real-time safe.
haptic::TickResult GuidanceLoop::deviceFailing(std::uint64_t tick, double t, double dt, const Vec3& p, const Vec3& v,
                                               const char* problem) noexcept {
  if (!mouse_) dev_->setForce(Vec3::Zero());
  record(tick, t, dt, p, v, 0, 0, 0, session::kFault, Vec3::Zero());
  if (stylus_) f_.device_force_in_fault_n = std::max(f_.device_force_in_fault_n, stylus_->motorForce().norm());
  ++f_.device_fault_ticks;
  if (!device_failing_) {
    device_failing_ = true;
    if (++f_.device_faults == 1) {
      f_.device_first_fault = problem;
      f_.device_first_fault_tick = tick;
    }
    device_fault_.store(problem, std::memory_order_relaxed);
    device_fault_tick_.store(tick, std::memory_order_relaxed);
    device_faults_.fetch_add(1, std::memory_order_release);
  }
  if (cfg_.on_device_fault == DeviceFaultPolicy::Exit) {
    f_.device_ended_run = true;
    return haptic::TickResult::Stop;
  }
  return haptic::TickResult::Continue;
}

// Real-time safe: the device's call and quaternion arithmetic. A failing read keeps the last
// orientation (the position's reading decides whether the device is failing).
void GuidanceLoop::readOrientation(double t) noexcept {
  if (!senses_orientation_) return;
  if (stylus_ && set_off_t_ >= 0) stylus_->turn(cfg_.op.turnAt(t - set_off_t_));
  Eigen::Quaterniond d;
  if (dev_->orientation(d) != haptic::DeviceStatus::Ok) return;
  object_q_ = (d * init_q_).normalized();
  f_.max_turn_deg = std::max(f_.max_turn_deg, object_q_.angularDistance(init_q_) / kRadPerDeg);
}

// Real-time safe: the device's orientation and rate calls and arithmetic. A failing read keeps
// the last heading. Without a turning reading the heading stays init's.
void GuidanceLoop::readTurn(Vec3& p, Vec3& v) noexcept {
  if (!turning_) {
    p.z() = v.z() = 0;
    return;
  }
  turning_->readTurn(*dev_, p, v);
  f_.max_turn_deg = std::max(f_.max_turn_deg, std::fabs(p.z() / turning_->lever()) / kRadPerDeg);
}

// Real-time safe: arithmetic and the world's scene by reference.
double GuidanceLoop::mapShift(const Vec3& p) const noexcept {
  if (!turning_ || !checker_) return 0;
  const Vec3 q = mapping_.toScene(p);
  return (guidance::headingInto(q, checker_->scene().lo.z(), heading_period_).z() - q.z()) / mapping_.scale;
}

// Real-time safe: the device's force (and torque) calls. The force's status decides whether the
// device is failing.
haptic::DeviceStatus GuidanceLoop::command(const Vec3& f, const Vec3& p) noexcept {
  if (!turning_) return dev_->setForce(heading_radius_ > 0 ? Vec3(f.x(), f.y(), 0) : f);
  if (!(caps_.max_torque > 0) && guides_ && bundle_) {
    shown_arc_ = haptic::shownArc(p.z(), f.z(), guidance::GuidanceGains{}.k_c, caps_.max_force);
    op_->showHeading(shown_arc_ + mapShift(p));  // the simulated person sees what the view shows
  }
  return turning_->write(*dev_, f);
}

// Real-time safe: a triple-buffer slot, no allocation, no lock.
void GuidanceLoop::publishPose(std::int64_t now_ns, const Vec3& q, const Vec3& vq) noexcept {
  PoseSample& ps = h_.poses.back();
  ps.t_ns = now_ns;
  ps.q = sceneOf(q);
  ps.v = vq;
  const bool channels = bundle_ && cfg_.method == wire::METHOD_CHANNELS;
  ps.cell = channels ? bundle_->idOf(bundle_->channels.currentCell()) : -1;
  ps.orientation = object_q_;
  ps.has_orientation = senses_orientation_;
  ps.valid = true;
  h_.poses.publish();
}

// Real-time safe: a fixed-size triple-buffer slot.
void GuidanceLoop::publishTrace(double t, const Vec3& q, const Vec3& qd, const Vec3& f, const Vec3& fc,
                                double gain) noexcept {
  TraceSample& ts = h_.trace.back();
  const guidance::GuidanceTick& gt = stage_.lastTick();
  ts.t_s = t;
  ts.q = sceneOf(q);
  ts.device = sceneOf(qd);
  ts.force = f;
  ts.method = mapping_.forceToDevice(gt.force);
  ts.parts = mapping_.forceToDevice(gt.parts);
  ts.contact = fc;
  ts.gain = gain;
  ts.cell = bundle_ && cfg_.method == wire::METHOD_CHANNELS ? bundle_->idOf(bundle_->channels.currentCell()) : gt.cell;
  ts.state = std::uint8_t(gt.state);
  ts.link_up = h_.watchdog.linkUp();
  h_.trace.publish();
}

// Real-time safe: the view's triple-buffer slot is fixed-size.
void GuidanceLoop::publishView(std::uint64_t tick, double t, const Vec3& q, const Vec3& qd, const Vec3& f,
                               double gain) noexcept {
  ViewSample& vs = view_->sample();
  const guidance::GuidanceTick& gt = stage_.lastTick();
  vs.tick = tick;
  vs.t_s = t;
  vs.q = sceneOf(q);
  vs.device = sceneOf(qd);
  vs.contact = cfg_.contact;
  vs.force = f;
  vs.gain = gain;
  vs.link_up = h_.watchdog.linkUp();
  vs.fade = std::uint8_t(h_.watchdog.reason());
  vs.state = std::uint8_t(gt.state);
  vs.cell = gt.cell;
  vs.next = gt.next;
  vs.local_path_count = 0;
  if (bundle_ && cfg_.method == wire::METHOD_CHANNELS) {
    vs.cell = bundle_->idOf(bundle_->channels.currentCell());
    vs.next = bundle_->idOf(bundle_->channels.nextCell());
    const auto& lp = bundle_->channels.localPath();
    vs.local_path_count = std::min<int>(lp.count, int(vs.local_path.size()));
    for (int k = 0; k < vs.local_path_count; ++k) vs.local_path[std::size_t(k)] = lp.points[std::size_t(k)];
  }
  vs.epoch = bundle_ ? bundle_->epoch : 0;
  vs.window = bundle_ ? bundle_->window : 0;
  vs.collisions = f_.collisions;
  vs.target_heading = std::isfinite(shown_arc_) && turning_
                          ? wrapAngle(scene_.init.z() / heading_radius_ + shown_arc_ / turning_->lever())
                          : std::numeric_limits<double>::quiet_NaN();
  vs.completed = f_.completed;
  vs.valid = true;
  view_->publish();
}

// Real-time safe: a fixed-size slot of the recorder's ring, dropped (and counted) when full.
void GuidanceLoop::record(std::uint64_t tick, double t, double dt, const Vec3& p, const Vec3& v, double gain,
                          double damping, double resume, std::uint8_t flags, const Vec3& f) noexcept {
  if (!recorder_) return;
  recorder_->tick({tick, t, dt, p, v, gain, damping, resume, bundle_serial_, world_serial_, flags, f});
}

haptic::TickResult GuidanceLoop::tick(std::uint64_t tick, double t, double dt, const char* clock_problem) noexcept {
  if (h_.bundles.update()) {
    bundle_ = &h_.bundles.front();
    stage_.replace(guides_ ? bundle_->method : nullptr);
    if (heading_period_ > 0) stage_.setHeadingRange(bundle_->model.lo.z(), heading_period_);
    f_.goal = bundle_->goal;
    bundle_serial_ = bundle_->serial;
    ++bundles_taken_;
  }
  if (clock_problem) return deviceFailing(tick, t, dt, Vec3::Zero(), Vec3::Zero(), clock_problem);
  Vec3 p, v;
  if (const char* problem = readUser(tick, dt, p, v)) return deviceFailing(tick, t, dt, p, v, problem);
  // Back (the episode ends once the force is taken too): the proxy and the person start again
  // where the hand is, the force ramps in.
  std::uint8_t flags = session::kStep;
  if (device_failing_) {
    resume_ = 0;
    stage_.resetContact(checker_, mapping_.toScene(p));
    op_->resume(p + Vec3(0, 0, mapShift(p)), cfg_.seed + bundles_taken_);
    flags |= session::kReset;
  }
  if (h_.worlds.update()) {
    op_ = h_.worlds.front().op.get();
    checker_ = h_.worlds.front().checker.get();
    op_->resume(p + Vec3(0, 0, mapShift(p)), cfg_.seed + bundles_taken_);
    stage_.setWorld(checker_, h_.worlds.front().clearance.get());
    world_serial_ = h_.worlds.front().serial;
    ++f_.worlds_taken;
  }
  // Inside the cached window (the previous tick's state) a static world's guidance stays true.
  const guidance::GuidanceState was = stage_.lastTick().state;
  const bool inCache = was != guidance::GuidanceState::OutOfModel && was != guidance::GuidanceState::AtWindowEnd;
  const double gain = h_.watchdog.update(clock_.now(), dt, inCache);
  f_.min_gain = std::min(f_.min_gain, gain);
  // Method none renders nothing, so a quiet link has nothing to fade and adds no damping.
  const double damping = guides_ ? h_.watchdog.damping() : 0.0;
  if (resume_ < 1) resume_ = std::min(1.0, resume_ + dt / 0.5);  // half a second back after a failure
  const ForceStage::Out o = stage_.step(p, v, dt, gain, damping, resume_);
  const Vec3 &q = o.q, &qd = o.qd, &fc = o.fc, &f = o.f;
  if (cfg_.contact) f_.max_penetration_m = std::max(f_.max_penetration_m, stage_.contactRenderer().depth());
  record(tick, t, dt, p, v, gain, damping, resume_, flags, f);
  // A device that refuses the force (an amplifier fault its encoders do not show) is failing too.
  if (!mouse_)
    if (const haptic::DeviceStatus s = command(f, p); s != haptic::DeviceStatus::Ok)
      return deviceFailing(tick, t, dt, p, v, haptic::toString(s));
  device_failing_ = false;
  f_.peak_force_n = std::max(f_.peak_force_n, stylus_ ? stylus_->motorForce().norm() : f.norm());
  if (gain > last_gain_ && gain < 1) f_.max_return_step_n = std::max(f_.max_return_step_n, (f - last_f_).norm());
  last_gain_ = gain;
  last_f_ = f;
  if (bundle_ && cfg_.method == wire::METHOD_CHANNELS) {
    ++f_.guided_ticks;
    f_.out_of_window_ticks += stage_.lastTick().state == guidance::GuidanceState::OutOfModel;
    f_.window_end_ticks += stage_.lastTick().state == guidance::GuidanceState::AtWindowEnd;
  }
  readOrientation(t);
  last_q_ = q;
  publishPose(clock_.now(), q, o.vq);
  if (!cfg_.trace.empty()) publishTrace(t, q, qd, f, fc, gain);
  // The simulated hand, and the collision check of the report.
  const bool colliding = (cfg_.contact && stage_.contactRenderer().state() == haptic::ContactState::Touching) ||
                         checker_->inCollision(q);
  contacts_.update(colliding, dt);
  f_.collisions = contacts_.count();
  // The simulated person sets off once guidance is there to follow (a guided session's first
  // window can take a round trip or more to come): before, the hand rests on the stylus.
  if (stylus_ && (!guides_ || bundle_)) {
    if (set_off_t_ < 0) set_off_t_ = t;
    if (turning_) {  // on the person's map, a turn from the mapping's zero perhaps
      const Vec3 s(0, 0, mapShift(p));
      haptic::stepSimulatedTurningHand(*stylus_, *op_, *turning_, p + s, v, colliding, dt, mapping_.toDevice(q) + s);
    } else haptic::stepSimulatedHand(*stylus_, *op_, p, v, colliding, dt, mapping_.toDevice(q));
  }
  if (view_ && (tick % 16 == 0)) publishView(tick, t, q, qd, f, gain);
  const Vec3 at = bundle_ ? guidance::headingInto(q, bundle_->model.lo.z(), heading_period_) : q;
  if (!f_.completed && guidance::sceneNorm(at - f_.goal, scene_.dim) <= tol_) {
    f_.completed = true;
    f_.completed_at_s = t;
    if (cfg_.until_goal) return haptic::TickResult::Stop;
  }
  return haptic::TickResult::Continue;
}

LoopFigures GuidanceLoop::figures() const {
  LoopFigures f = f_;
  Vec3 end = mapping_.toDevice(mouse_q_);
  if (device_) device_->position(end);
  f.end = heading_radius_ > 0 ? sceneOf(last_q_) : mapping_.toScene(end);  // SE2: the stylus's z is no heading
  f.goal = sceneOf(f.goal);
  return f;
}

}  // namespace ariadne::client
