// A device of your own behind ariadne::haptic::HapticDevice, guided along the channel: here a
// "device" whose stylus a script moves at constant speed towards wherever the guiding force
// points (a stand-in for your hardware's driver calls), which records the largest force it was
// asked for. Everything the client's loop would do with a real device is here in small: read
// and judge the reading, render, send the force, and stop on a failing device.
//   custom_device SCENE.xml
// Exit 0 at the goal, 1 for a failing device, 3 if the goal is not reached in 60 s.
#include <cstdio>
#include <exception>

#include "ariadne/common/error.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/device.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"

namespace g = ariadne::guidance;
namespace h = ariadne::haptic;

class ScriptedDevice final : public h::HapticDevice {
 public:
  explicit ScriptedDevice(const h::Vec3& start) : p_(start) {}
  const char* name() const noexcept override { return "scripted"; }
  h::DeviceStatus open() noexcept override {
    open_ = true;
    return h::DeviceStatus::Ok;
  }
  h::DeviceStatus close() noexcept override {
    open_ = false;
    return h::DeviceStatus::Ok;
  }
  const ariadne::DeviceCapabilities& capabilities() const noexcept override { return caps_; }
  h::DeviceStatus position(h::Vec3& p) const noexcept override {
    p = p_;
    return open_ ? h::DeviceStatus::Ok : h::DeviceStatus::NotOpen;
  }
  h::DeviceStatus velocity(h::Vec3& v) const noexcept override {
    v = v_;
    return open_ ? h::DeviceStatus::Ok : h::DeviceStatus::NotOpen;
  }
  h::DeviceStatus buttons(std::uint32_t& mask) const noexcept override {
    mask = 0;
    return open_ ? h::DeviceStatus::Ok : h::DeviceStatus::NotOpen;
  }
  h::DeviceStatus setForce(const h::Vec3& f) noexcept override {
    if (!open_) return h::DeviceStatus::NotOpen;
    if (!f.allFinite()) return h::DeviceStatus::BadValue;
    peak_ = std::max(peak_, f.norm());
    // The script: 2 cm/s along the force, the way a compliant hand would go.
    const double n = f.norm();
    v_ = n > 1e-3 ? h::Vec3(f / n * 0.02) : h::Vec3::Zero();
    p_ += v_ * 1e-3;
    return h::DeviceStatus::Ok;
  }
  double peak() const noexcept { return peak_; }

 private:
  ariadne::DeviceCapabilities caps_;
  h::Vec3 p_, v_ = h::Vec3::Zero();
  bool open_ = false;
  double peak_ = 0;
};

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: custom_device SCENE.xml\n");
    return 2;
  }
  try {
    const ariadne::Scene scene = ariadne::loadScene(argv[1]);
    ariadne::requireTranslation(scene, "this example");  // it guides translations
    ariadne::planner::KauthamPlanner planner(scene);
    if (planner.solve() != ariadne::planner::PlanStatus::Solved) {
      std::fprintf(stderr, "%s: no channel: %s\n", scene.name.c_str(), planner.message().c_str());
      return 3;
    }
    const g::CellModel model = ariadne::planner::makeCellModel(planner);
    const ariadne::DeviceCapabilities caps;
    const auto mapping = g::WorkspaceMapping::fit(scene.lo, scene.hi, scene.dim, caps);
    ScriptedDevice device(mapping.toDevice(scene.init));
    if (device.open() != h::DeviceStatus::Ok) return 1;
    const g::GuidanceGains gains = g::gainsInScene(g::GuidanceGains{}, mapping);
    g::ChannelGuidance channels;
    channels.install(&model, gains);
    g::GuidanceRenderer renderer;
    renderer.configure(device.capabilities(), gains, 0.5, mapping);
    renderer.select(&channels);
    const double tolerance = 0.01 * g::sceneExtent(scene.lo, scene.hi, scene.dim);
    for (long tick = 0; tick < 60000; ++tick) {
      h::Vec3 p, v;
      const h::DeviceStatus ps = device.position(p), vs = device.velocity(v);
      if (const char* problem = h::readingProblem(device.capabilities(), ps, vs, p, v)) {
        std::fprintf(stderr, "%s: %s\n", device.name(), problem);
        return 1;
      }
      const g::Vec3 q = mapping.toScene(p);
      if (g::sceneNorm(q - planner.goal(), scene.dim) <= tolerance) {
        std::printf("%s: %s device at the goal after %.3f s, peak force %.2f N\n", scene.name.c_str(), device.name(),
                    double(tick) * 1e-3, device.peak());
        return 0;
      }
      if (device.setForce(mapping.forceToDevice(renderer.render(q, mapping.velocityToScene(v), 1e-3))) !=
          h::DeviceStatus::Ok)
        return 1;
    }
    std::fprintf(stderr, "%s: not at the goal after 60 s\n", scene.name.c_str());
    return 3;
  } catch (const ariadne::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "custom_device: %s\n", e.what());
    return 1;
  }
}
