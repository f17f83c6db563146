#include "ariadne/client/client.h"

#include <fstream>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "ariadne/common/error.h"
#include "ariadne/haptic/device_loop.h"
#include "ariadne/wire/convert.h"
#include "client_link.h"
#include "client_view.h"
#include "guidance_loop.h"
#include "session_header.h"
#include "session_recorder.h"
#include "trace_writer.h"
#include "handoff.h"
#include "report.h"
#include "world_thread.h"

namespace ariadne::client {

DeviceKind deviceKindOf(const std::string& name) {
  if (name == "sim") return DeviceKind::Sim;
  if (name == "mouse") return DeviceKind::Mouse;
  if (!haptic::isDevicePluginName(name))
    throw std::invalid_argument("--device: sim, mouse or a device plug-in's name, 1 to 32 of a-z 0-9 _ - (got '" +
                                name + "')");
  return DeviceKind::Plugin;
}

const char* toString(DeviceKind d) noexcept {
  switch (d) {
    case DeviceKind::Sim: return "sim";
    case DeviceKind::Mouse: return "mouse";
    case DeviceKind::Plugin: return "plugin";
  }
  return "?";
}

DeviceFaultPolicy deviceFaultPolicyOf(const std::string& name) {
  if (name == "exit") return DeviceFaultPolicy::Exit;
  if (name == "wait") return DeviceFaultPolicy::Wait;
  throw std::invalid_argument("--on-device-fault: 'exit' or 'wait' (got '" + name + "')");
}

const char* toString(DeviceFaultPolicy p) noexcept { return p == DeviceFaultPolicy::Wait ? "wait" : "exit"; }

namespace {
const ClientConfig& checked(const ClientConfig& c) {
  if (!(c.pose_rate_hz > 0 && c.pose_rate_hz <= 1000)) throw std::invalid_argument("pose rate must be in (0, 1000] Hz");
  if (!(c.max_seconds > 0)) throw std::invalid_argument("--seconds must be > 0");
  if (!(c.wall_reach >= 0) || !std::isfinite(c.wall_reach)) throw std::invalid_argument("--wall-reach must be >= 0");
  if (c.transport.kind == wire::TransportKind::Dds && c.transport.scene_name.empty())
    throw std::invalid_argument("--transport dds needs --scene-name");
  if (!c.device_faults.empty()) {
    if (c.device == DeviceKind::Mouse) throw std::invalid_argument("--device-faults needs a device, not the mouse");
    (void)haptic::FaultPlan::parse(c.device_faults);  // names the item that is wrong
  }
  if (c.device == DeviceKind::Plugin && c.device_name.empty() == c.device_plugin.empty())
    throw std::invalid_argument("a device plug-in by name (--device NAME) or by file (--device-plugin PATH), not both");
  if (c.device != DeviceKind::Plugin && !c.device_plugin.empty())
    throw std::invalid_argument("--device-plugin PATH and --device " + std::string(toString(c.device)) + ": give one");
  if (c.device == DeviceKind::Mouse && !c.device_options.empty())
    throw std::invalid_argument("--device-options are a device plug-in's; the mouse takes none");
  if (c.device == DeviceKind::Mouse && c.view.empty())
    throw std::invalid_argument("--device mouse needs --view HOST:PORT: the page's mouse drives the user");
  if (!c.view_token.empty() && c.view.empty()) throw std::invalid_argument("--view-token needs --view HOST:PORT");
  c.pose_coding.check();
  if (!c.trace.empty() && !(c.trace_rate_hz > 0 && c.trace_rate_hz <= 1000))
    throw std::invalid_argument("--trace-rate must be in (0, 1000] Hz");
  if (!c.trace.empty() && !std::ofstream(c.trace))  // refused before the session, not after
    throw std::invalid_argument("--trace: cannot write " + c.trace);
  if (!c.record.empty() && !std::ofstream(c.record)) throw std::invalid_argument("--record: cannot write " + c.record);
  if (!wire::Method_IsValid(c.method)) throw std::invalid_argument("unknown method " + std::to_string(int(c.method)));
  return c;
}
}  // namespace

namespace {
// The device the loop drives, opened (nullptr: the view's mouse). Setup; throws.
std::unique_ptr<haptic::PluginDevice> openDevice(const ClientConfig& c) {
  if (c.device == DeviceKind::Mouse) return nullptr;
  auto dev = haptic::loadDevicePlugin(
      c.device == DeviceKind::Sim ? "sim" : c.device_name, c.device_plugin, c.device_options,
      c.device_faults.empty() ? haptic::FaultPlan{} : haptic::FaultPlan::parse(c.device_faults));
  if (const haptic::DeviceStatus s = dev->open(); s != haptic::DeviceStatus::Ok)
    throw haptic::DeviceError("device " + std::string(dev->name()) + " (" + dev->path() +
                              ") cannot be opened: " + haptic::toString(s));
  spdlog::info("device {}: plug-in {} (device ABI {}){}", dev->name(), dev->path(), ARIADNE_DEVICE_ABI_VERSION,
               dev->pacesLoop() ? ", its servo clock paces the loop" : "");
  if (!dev->orientationNote().empty()) spdlog::warn("device {}: {}", dev->name(), dev->orientationNote());
  return dev;
}
}  // namespace

HapticClient::HapticClient(const ClientConfig& cfg) : cfg_(checked(cfg)), device_(openDevice(cfg_)) {
  DeviceCapabilities caps = device_ ? device_->capabilities() : DeviceCapabilities{};
  // The simulated hand's top speed is its operator's: the server sizes the first windows for it.
  if (device_ && device_->stylus()) caps.max_speed = cfg_.op.max_speed;
  link_ = std::make_unique<ClientLink>(cfg_, caps);
  if (!cfg_.view.empty()) view_ = std::make_unique<ClientView>(cfg_.view, cfg_.view_token);
}

HapticClient::~HapticClient() = default;

void HapticClient::connect() { link_->connect(); }

std::string HapticClient::viewUrl() const { return view_ ? view_->url() : std::string(); }

nlohmann::json HapticClient::run(const std::atomic<bool>& stop) {
  if (cfg_.realtime) spdlog::info("{}", haptic::tryRealtime(80).line);
  const Scene& scene = link_->scene();
  const guidance::WorkspaceMapping& mapping = link_->mapping();
  guidance::GuidanceGains felt;
  felt.paper_local_paths = cfg_.paper_local_paths;
  const guidance::GuidanceGains gains = guidance::gainsInScene(felt, mapping);
  Handoff handoff;
  std::unique_ptr<SessionRecorder> recorder;
  // SE2: the loop's world measures the heading as an arc, unrolled at the first cut until a
  // window names the plan's (the world thread rebuilds it then).
  const Scene guided = WorldMaker(scene, mapping, 0).scene(scene.goal, {}, std::nullopt, firstCut(scene));
  if (!cfg_.record.empty()) {
    const DeviceCapabilities caps = device_ ? device_->capabilities() : DeviceCapabilities{};
    recorder = std::make_unique<SessionRecorder>(
        cfg_.record,
        recordHeader({cfg_, scene, link_->sceneFile(), link_->sceneSha(), mapping, caps, link_->session()}));
  }
  GuidanceLoop loop(cfg_, guided, mapping, gains, handoff, view_.get(), device_.get(),
                    device_ ? device_->stylus() : nullptr, recorder.get());
  if (view_)
    view_->start(scene, mapping, wire::methodName(cfg_.method), device_ ? device_->name() : "mouse", loop.maxForce(),
                 cfg_.watchdog.timeout_s);
  haptic::MonotonicClock clock;
  haptic::LoopStats stats;
  handoff.loop_start_ns = clock.now();
  handoff.watchdog.heard(handoff.loop_start_ns);  // setup took time; the link was fine at the handshake
  WorldThread world(scene, mapping, cfg_.op, handoff.worlds, loop.contact(), cfg_.wall_reach, recorder.get());
  world.start();  // stopped and joined by its destructor however run() leaves
  link_->record(recorder.get());
  if (recorder) recorder->start();  // stopped by its destructor however run() leaves
  std::unique_ptr<TraceWriter> trace;
  if (!cfg_.trace.empty()) {
    trace = std::make_unique<TraceWriter>(cfg_.trace, cfg_.trace_rate_hz, handoff.trace);
    trace->start();  // stopped by its destructor however run() leaves
  }
  std::atomic<bool> netStop{false};
  std::thread net([&] { link_->serve(handoff, world, view_.get(), gains, netStop); });
  // One line for each episode of a failing device, off the loop's thread.
  int logged = 0;
  const auto logDevice = [&] {
    for (const int n = loop.deviceFaults(); logged < n; logged = n)
      spdlog::error("device {}: {} at tick {}: force zeroed; {}", loop.deviceName(), loop.deviceFault(),
                    loop.deviceFaultTick(),
                    cfg_.on_device_fault == DeviceFaultPolicy::Exit ? "the run ends (--on-device-fault exit)"
                                                                    : "waiting for it (--on-device-fault wait)");
  };
  std::thread deviceLog([&] {
    while (!netStop.load()) {
      logDevice();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  // The device's servo clock, when it paces the loop; else the client's timer at the device's rate.
  const double rate = device_ ? device_->capabilities().rate_hz : 1000.0;
  const auto period = std::int64_t(std::llround(1e9 / rate));
  const auto ticks = std::uint64_t(cfg_.max_seconds * rate);
  const auto result = device_ && device_->pacesLoop()
                          ? haptic::runDeviceClockedLoop(
                                loop.device(), period, 5 * period, ticks,
                                [&](std::uint64_t tick, double t, double dt, bool ticked) {
                                  return loop.tick(tick, t, dt, ticked ? nullptr : "stalled");
                                },
                                stats, &stop)
                          : haptic::runDeadlineLoop(
                                clock, period, ticks,
                                [&](std::uint64_t tick, double t, double dt) { return loop.tick(tick, t, dt); }, stats,
                                &stop);
  netStop = true;
  net.join();
  deviceLog.join();
  logDevice();
  world.stop();  // the network thread asks no more; built() is read below
  if (view_) view_->stop();
  link_->bye();
  const LoopFigures lf = loop.figures();
  const LinkFigures nf = link_->figures();
  nlohmann::json j = clientReport(
      {cfg_, scene.name, stats, result, lf, nf, handoff.watchdog, world.built(), device_.get()});
  if (view_) j["view"] = view_->report();
  if (scene.topology() == Space::SE3)
    j["orientation"] = {{"sensed", device_ && device_->capabilities().orientation},
                        {"max_turn_deg", lf.max_turn_deg},
                        {"slices", nf.slices_seen}};
  if (scene.topology() == Space::SE2)  // max_turn_deg: the stylus's yaw from its start, the robot's turn
    j["orientation"] = {{"sensed", device_ && device_->capabilities().orientation},
                        {"torque", device_ && device_->capabilities().max_torque > 0},
                        {"max_turn_deg", lf.max_turn_deg}};
  if (recorder) {
    recorder->stop();
    j["record"] = {{"file", cfg_.record},
                   {"ticks", recorder->ticks()},
                   {"dropped_ticks", recorder->dropped()},
                   {"write_failed", recorder->failed()}};
  }
  if (trace) {
    trace->stop();
    j["trace"] = {{"file", cfg_.trace},
                  {"rate_hz", cfg_.trace_rate_hz},
                  {"rows", trace->rows()},
                  {"write_failed", trace->failed()}};
  }
  return j;
}

}  // namespace ariadne::client
