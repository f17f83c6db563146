// The device plug-in ABI in-process: the simulated device loaded through it behaves as the
// simulated device does, every way a library can be wrong is refused with its reason, names are
// found on the search path, and a device that paces the loop clocks it and is seen to stall.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>

#include "ariadne/haptic/device_loop.h"
#include "ariadne/haptic/fault_device.h"
#include "ariadne/haptic/hand.h"
#include "ariadne/haptic/plugin_device.h"
#include "ariadne/haptic/sim_device.h"
#include "test_support.h"

using namespace ariadne;
using namespace ariadne::haptic;
using ariadne::test::tempDir;

namespace {

const std::string kBad = ARIADNE_BAD_PLUGIN_DIR;

std::string badPlugin(const std::string& kind) { return kBad + "/libariadne_device_bad_" + kind + ".so"; }

// What loading `path` says; "" when it loads.
std::string refusal(const std::string& path, const std::string& options = "") {
  try {
    PluginDevice::load(path, options);
  } catch (const DevicePluginError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(DevicePlugin, TheSimulatedDeviceThroughTheAbiMovesAsTheBuiltInOneDoes) {
  auto dev = PluginDevice::load(findDevicePlugin("sim"));
  EXPECT_STREQ(dev->name(), "sim");
  const SimDeviceParams params;
  const DeviceCapabilities& c = dev->capabilities();
  EXPECT_EQ(c.workspace_lo, params.caps.workspace_lo);
  EXPECT_EQ(c.workspace_hi, params.caps.workspace_hi);
  EXPECT_EQ(c.max_force, params.caps.max_force);
  EXPECT_EQ(c.max_stiffness, params.caps.max_stiffness);
  EXPECT_EQ(c.rate_hz, 1000.0);
  EXPECT_EQ(c.dof_in, 3);
  EXPECT_FALSE(dev->pacesLoop());
  ASSERT_NE(dev->stylus(), nullptr);
  Vec3 p;
  EXPECT_EQ(dev->position(p), DeviceStatus::NotOpen);
  ASSERT_EQ(dev->open(), DeviceStatus::Ok);

  // The same pushes on the plug-in and on a SimulatedDevice: the same path, to the last bit.
  SimulatedDevice local(params);
  local.open();
  SimulatedStylus& a = *dev->stylus();
  SimulatedStylus& b = local;
  for (SimulatedStylus* s : {&a, &b}) {
    s->addMass(0.2);
    s->place(Vec3(0.01, -0.02, 0), Vec3::Zero());
  }
  for (int k = 0; k < 500; ++k) {
    const Vec3 hand(1.0 * std::sin(k * 0.01), 0.5, -0.2), motor(0.3, -4.0, 0.1);  // -4 N: above the limit
    EXPECT_EQ(dev->setForce(motor), DeviceStatus::Ok);
    local.setForce(motor);
    a.setHandForce(hand);
    b.setHandForce(hand);
    a.step(1e-3);
    b.step(1e-3);
  }
  Vec3 pl, v, vl;
  ASSERT_EQ(dev->position(p), DeviceStatus::Ok);
  ASSERT_EQ(dev->velocity(v), DeviceStatus::Ok);
  local.position(pl);
  local.velocity(vl);
  EXPECT_EQ(p, pl);
  EXPECT_EQ(v, vl);
  EXPECT_NEAR(a.motorForce().norm(), params.caps.max_force, 1e-12);  // clamped by the device
  // A non-finite force never reaches the plug-in: its motors go to zero.
  EXPECT_EQ(dev->setForce(Vec3(std::nan(""), 0, 0)), DeviceStatus::BadValue);
  EXPECT_EQ(a.motorForce(), Vec3::Zero());
  EXPECT_EQ(dev->close(), DeviceStatus::Ok);
}

TEST(DevicePlugin, EveryWayALibraryIsWrongIsRefusedWithItsReason) {
  const std::string text = ariadne::test::writeFile("not-a-library.so", "this is text\n");
  const struct {
    std::string path, options, says;
  } cases[] = {
      {(tempDir() / "absent.so").string(), "", "absent.so: no such file"},
      {text, "", "not-a-library.so: cannot be loaded: "},
      {badPlugin("no_entry"), "", "has no ariadne_device_plugin symbol: not an Ariadne device plug-in"},
      {badPlugin("abi"), "", "it was built for device ABI version 99; this host speaks version 1"},
      {badPlugin("size"), "", "its function table is 16 bytes, ABI version 1's is at least "},
      {badPlugin("no_set_force"), "", "its table has no set_force function"},
      {badPlugin("refuses_host"), "", "its entry refused this host (device ABI version 1)"},
      {badPlugin("none"), "", "refused to start: no device on USB (is it plugged in and powered?)"},
      {badPlugin("caps"), "", "capabilities: workspace_lo[1] must be finite and below workspace_hi[1]"},
      {badPlugin("paced"), "", "capabilities: paces_loop is 1 but its table has no wait_tick function"},
      {badPlugin("no_orientation"), "", "capabilities: orientation is 1 but its table has no orientation function"},
      {badPlugin("no_set_torque"), "", "max_torque is above 0 but its table has no set_torque function"},
      {badPlugin("torque_limit"), "", "max_torque: -0.2"},
      {findDevicePlugin("sim"), "paced,mass=-1", "option 'mass=-1': mass must be a number of kg in (0, 10)"},
      {findDevicePlugin("sim"), "turbo",
       "unknown option 'turbo' (sim knows: paced, mass=KG, gimbal, turning[=LEVER_M], no-torque)"},
      {findDevicePlugin("sim"), "no-torque", "option 'no-torque': only with 'turning'"},
      {findDevicePlugin("sim"), "turning=2",
       "option 'turning=2': the turning axis's lever must be a number of m in (0, 1)"},
      {findDevicePlugin("sim"), "turning=x", "option 'turning=x': the turning axis's lever must be"},
  };
  for (const auto& k : cases) {
    const std::string said = refusal(k.path, k.options);
    EXPECT_NE(said.find(k.says), std::string::npos) << k.path << " [" << k.options << "]: " << said;
    EXPECT_EQ(said.rfind("device plug-in " + k.path + ": ", 0), 0u) << said;  // names the library first
  }
}

// A plug-in built against ABI 1's first header ends its table before the fields appended since
// (orientation, sim_turn): it loads, and the host reads nothing beyond its table. This one says
// it senses orientation (the flag is older than the call) and has a trap beyond its size.
TEST(DevicePlugin, ATableOfAbiOnesFirstHeaderLoadsAndSensesNoOrientation) {
  auto dev = PluginDevice::load(badPlugin("first_table"));
  EXPECT_FALSE(dev->capabilities().orientation);
  EXPECT_NE(dev->orientationNote().find("predates the orientation call"), std::string::npos);
  Eigen::Quaterniond q(0, 1, 0, 0);
  EXPECT_EQ(dev->orientation(q), DeviceStatus::Unavailable);
  EXPECT_TRUE(q.isApprox(Eigen::Quaterniond::Identity()));
}

// The simulated device's optional rotational axis (--device-options gimbal): the hand turns the
// stylus, the device senses it through the ABI; without the option it senses none.
TEST(DevicePlugin, TheSimulatedGimbalSensesWhatTheHandTurnedItTo) {
  const Eigen::Quaterniond turned(Eigen::AngleAxisd(0.5, Eigen::Vector3d(0, 0.6, 0.8)));
  for (const bool gimbal : {true, false}) {
    auto dev = PluginDevice::load(findDevicePlugin("sim"), gimbal ? "gimbal" : "");
    EXPECT_EQ(dev->capabilities().orientation, gimbal);
    ASSERT_EQ(dev->open(), DeviceStatus::Ok);
    Eigen::Quaterniond q;
    EXPECT_EQ(dev->orientation(q), gimbal ? DeviceStatus::Ok : DeviceStatus::Unavailable);
    EXPECT_TRUE(q.isApprox(Eigen::Quaterniond::Identity())) << q.coeffs().transpose();
    dev->stylus()->turn(turned);
    dev->stylus()->turn(Eigen::Quaterniond(2, 0, 0, 0));  // no rotation: ignored
    dev->stylus()->turn(Eigen::Quaterniond(std::nan(""), 0, 0, 1));
    EXPECT_EQ(dev->orientation(q), gimbal ? DeviceStatus::Ok : DeviceStatus::Unavailable);
    if (gimbal) {
      EXPECT_LT(q.angularDistance(turned), 1e-12);
    } else {
      EXPECT_TRUE(q.isApprox(Eigen::Quaterniond::Identity()));
    }
  }
}

// The simulated device's turning axis through the ABI (--device-options turning): its torque
// limit, the torque it renders and the turn the hand's torque makes are the built-in device's,
// tick for tick; a fault injector passes it on and cuts its torque while faulted; an older
// table (first_table) and the sim without the option have none.
TEST(DevicePlugin, TheSimulatedTurningAxisThroughTheAbiTurnsAsTheBuiltInOneDoes) {
  auto dev = PluginDevice::load(findDevicePlugin("sim"), "turning=0.03");
  const SimDeviceParams p = SimDeviceParams::turning({}, 0.03);
  EXPECT_DOUBLE_EQ(dev->capabilities().max_torque, p.caps.max_torque);
  EXPECT_TRUE(dev->capabilities().orientation);
  SimulatedDevice ref(p);
  ASSERT_EQ(dev->open(), DeviceStatus::Ok);
  ref.open();
  for (SimulatedStylus* s : {static_cast<SimulatedStylus*>(dev->stylus()), static_cast<SimulatedStylus*>(&ref)})
    s->addInertia(2e-4);
  for (int k = 0; k < 500; ++k) {
    const Vec3 tau(0, 0, 0.08 * std::sin(k * 0.02)), hand(0, 0, 0.03 * std::cos(k * 0.013));
    ASSERT_EQ(dev->setTorque(tau), DeviceStatus::Ok);
    ref.setTorque(tau);
    dev->stylus()->setHandTorque(hand);
    ref.setHandTorque(hand);
    dev->stylus()->step(1e-3);
    ref.step(1e-3);
    Vec3 w, wr;
    ASSERT_EQ(dev->angularVelocity(w), DeviceStatus::Ok);
    ref.angularVelocity(wr);
    ASSERT_EQ(w, wr) << "tick " << k;
    ASSERT_EQ(dev->stylus()->motorTorque(), ref.motorTorque()) << "tick " << k;
  }
  Eigen::Quaterniond q, qr;
  dev->orientation(q);
  ref.orientation(qr);
  EXPECT_LT(q.angularDistance(qr), 1e-12);
  EXPECT_GT(q.angularDistance(Eigen::Quaterniond::Identity()), 0.01);  // it turned
  EXPECT_EQ(dev->setTorque(Vec3(0, 0, NAN)), DeviceStatus::BadValue);
  EXPECT_EQ(dev->stylus()->motorTorque().z(), 0.0);
  FaultInjectingDevice faulty(*dev, FaultPlan::parse("fault@2,return@4"));
  for (int k = 0; k < 2; ++k) {
    Vec3 p;
    (void)faulty.position(p);  // the device's tick
  }
  EXPECT_EQ(faulty.setTorque(Vec3(0, 0, 0.05)), DeviceStatus::Fault);
  EXPECT_EQ(dev->stylus()->motorTorque().z(), 0.0);
  Vec3 w;
  EXPECT_EQ(faulty.angularVelocity(w), DeviceStatus::Fault);
  auto passive = PluginDevice::load(findDevicePlugin("sim"), "turning,no-torque");
  passive->open();
  EXPECT_EQ(passive->capabilities().max_torque, 0.0);
  EXPECT_EQ(passive->setTorque(Vec3(0, 0, 0.01)), DeviceStatus::Unavailable);
  EXPECT_EQ(passive->angularVelocity(w), DeviceStatus::Ok);  // sensed, turned by the hand
  for (const char* none : {"", "gimbal"}) {
    auto plain = PluginDevice::load(findDevicePlugin("sim"), none);
    plain->open();
    EXPECT_EQ(plain->capabilities().max_torque, 0.0);
    EXPECT_EQ(plain->setTorque(Vec3(0, 0, 0.01)), DeviceStatus::Unavailable);
    EXPECT_EQ(plain->angularVelocity(w), DeviceStatus::Unavailable) << none;
  }
  auto old = PluginDevice::load(badPlugin("first_table"));
  EXPECT_EQ(old->setTorque(Vec3(0, 0, 0.01)), DeviceStatus::Unavailable);
  EXPECT_EQ(old->angularVelocity(w), DeviceStatus::Unavailable);
}

// --device-faults wraps the device: the orientation passes through, and is not read while the
// device is faulted or unplugged.
TEST(DevicePlugin, AFaultInjectingDevicePassesTheOrientationOn) {
  SimDeviceParams params;
  params.caps.orientation = true;
  SimulatedDevice sim(params);
  ASSERT_EQ(sim.open(), DeviceStatus::Ok);
  const Eigen::Quaterniond turned(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  sim.turn(turned);
  FaultInjectingDevice dev(sim, FaultPlan::parse("fault@3,return@4,disconnect@5"));
  const DeviceStatus expect[] = {DeviceStatus::Ok, DeviceStatus::Ok, DeviceStatus::Fault, DeviceStatus::Ok,
                                 DeviceStatus::Unavailable};
  for (const DeviceStatus e : expect) {
    Vec3 p;
    (void)dev.position(p);  // the device's tick
    Eigen::Quaterniond q;
    EXPECT_EQ(dev.orientation(q), e);
    if (e == DeviceStatus::Ok) {
      EXPECT_LT(q.angularDistance(turned), 1e-12);
    }
  }
}

// The simulated person's turn (operator turn_* fields): none before turn_at_s, the whole turn
// after turn_s more, evenly between.
TEST(DevicePlugin, TheOperatorsTurnIsTimedAndEven) {
  OperatorParams p;
  EXPECT_FALSE(p.turns());
  EXPECT_TRUE(p.turnAt(5).isApprox(Eigen::Quaterniond::Identity()));
  p.turn_at_s = 1;
  p.turn_s = 2;
  p.turn_yaw_deg = 40;
  ASSERT_TRUE(p.turns());
  const auto deg = [&](double t) { return p.turnAt(t).angularDistance(Eigen::Quaterniond::Identity()) * 180 / M_PI; };
  EXPECT_NEAR(deg(0.5), 0, 1e-9);
  EXPECT_NEAR(deg(1.0), 0, 1e-9);
  EXPECT_NEAR(deg(2.0), 20, 1e-9);
  EXPECT_NEAR(deg(3.0), 40, 1e-9);
  EXPECT_NEAR(deg(9.0), 40, 1e-9);
  const Eigen::Vector3d axis = Eigen::AngleAxisd(p.turnAt(2)).axis();
  EXPECT_TRUE(axis.isApprox(Eigen::Vector3d::UnitZ(), 1e-9)) << axis.transpose();
  p.turn_pitch_deg = 400;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(DevicePlugin, NamesAreFoundOnTheSearchPathAndOthersRefusedNamingWhereItLooked) {
  const auto dir = tempDir() / "devices";
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(findDevicePlugin("sim"), dir / "libariadne_device_copy.so",
                             std::filesystem::copy_options::overwrite_existing);
  ASSERT_EQ(setenv("ARIADNE_DEVICE_PATH", ("/nonexistent:" + dir.string()).c_str(), 1), 0);
  EXPECT_EQ(findDevicePlugin("copy"), (dir / "libariadne_device_copy.so").string());
  EXPECT_STREQ(PluginDevice::load(findDevicePlugin("copy"))->name(), "sim");
  std::string said;
  try {
    findDevicePlugin("falcon");
  } catch (const DevicePluginError& e) {
    said = e.what();
  }
  EXPECT_NE(said.find("no libariadne_device_falcon.so in /nonexistent, " + dir.string() + ", "), std::string::npos)
      << said;
  for (const char* bad : {"../sim", "", "Sim", "a/b", "x y"}) {
    said.clear();
    try {
      findDevicePlugin(bad);
    } catch (const DevicePluginError& e) {
      said = e.what();
    }
    EXPECT_NE(said.find("a device name is 1 to 32 of a-z 0-9 _ -"), std::string::npos) << bad << ": " << said;
  }
  unsetenv("ARIADNE_DEVICE_PATH");
}

TEST(DeviceClockedLoop, APacedDeviceClocksEveryTickAndAStallIsSeenOnEachTickItLasts) {
  auto dev = PluginDevice::load(findDevicePlugin("sim"), "paced");
  ASSERT_TRUE(dev->pacesLoop());
  ASSERT_EQ(dev->open(), DeviceStatus::Ok);
  FaultInjectingDevice faulty(*dev, FaultPlan::parse("stall@40,return@45"));
  ASSERT_TRUE(faulty.pacesLoop());
  LoopStats stats;
  std::vector<std::uint64_t> stalled;
  stalled.reserve(16);
  int reads = 0;
  const LoopResult r = runDeviceClockedLoop(
      faulty, 1000000, 2000000, 100,
      [&](std::uint64_t tick, double, double dt, bool ticked) {
        EXPECT_EQ(dt, 1e-3);
        if (!ticked) {
          stalled.push_back(tick);
          return TickResult::Continue;
        }
        Vec3 p;
        reads += faulty.position(p) == DeviceStatus::Ok;
        return TickResult::Continue;
      },
      stats);
  EXPECT_EQ(r, LoopResult::TickLimit);
  EXPECT_EQ(stats.ticks, 100u);
  // Ticks 40 to 44 of the device's clock (the loop's 39 to 43) stalled; every other tick read well.
  EXPECT_EQ(stalled, (std::vector<std::uint64_t>{39, 40, 41, 42, 43}));
  EXPECT_EQ(reads, 95);
  // A stall of 2 ms on a 1 ms clock is an interval that skipped at least one period.
  EXPECT_GE(stats.overruns, 5u);
}
