// Device plug-ins in the real client against a real server on loopback: the simulated device's
// plug-in paced by its own servo clock, a stall of that clock, refused plug-ins, and a plug-in
// written from docs/devices.md alone, built outside the tree against the installed header.
#include <algorithm>
#include <fstream>

#include "split_support.h"
#include "test_support.h"

using namespace ariadne;
using namespace ariadne::test;

namespace {

const std::string kSource = ARIADNE_SOURCE_DIR;
const std::string kBuild = ARIADNE_BUILD_DIR;

// The client's arguments with `device` (its device options) in place of --device sim.
std::vector<std::string> withDevice(const Server& s, const std::vector<std::string>& device,
                                    const std::vector<std::string>& extra) {
  std::vector<std::string> argv = clientArgs(s, extra);
  const auto at = std::find(argv.begin(), argv.end(), "--device");
  argv.erase(at, at + 2);
  argv.insert(argv.begin() + 1, device.begin(), device.end());
  return argv;
}

// The text between the docs' markers: the example plug-in's code block.
std::string docsExample() {
  std::ifstream in(kSource + "/docs/devices.md");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string begin = "<!-- example plug-in: begin -->\n```c\n", end = "```\n<!-- example plug-in: end -->";
  const auto a = text.find(begin), b = text.find(end);
  if (a == std::string::npos || b == std::string::npos || b < a) return "";
  return text.substr(a + begin.size(), b - a - begin.size());
}

}  // namespace

TEST(DevicePluginRun, APacedDeviceClocksTheClientToTheGoalWithoutACollision) {
  Server s("udp", "paced");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("paced");
  Process c(withDevice(s, {"--device", "sim", "--device-options", "paced"},
                       {"--until-goal", "--seconds", "60", "--json", report}),
            (tempDir() / "client-paced.log").string());
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  EXPECT_EQ(j["device"], "sim");
  EXPECT_TRUE(j["device_paces_loop"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["device_plugin"], kBuild + "/lib/ariadne/devices/libariadne_device_sim.so");
  EXPECT_EQ(j["device_faults"]["episodes"], 0) << j["device_faults"].dump(2);
  EXPECT_NE(c.output().find("device sim: plug-in " + kBuild +
                            "/lib/ariadne/devices/libariadne_device_sim.so (device ABI 1), its servo clock paces "
                            "the loop"),
            std::string::npos)
      << c.output();
}

TEST(DevicePluginRun, AStalledDeviceClockZeroesTheForceInThatTickAndEndsTheRunWithExitFive) {
  Server s("udp", "stall");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("stall");
  Process c(withDevice(s, {"--device", "sim", "--device-options", "paced", "--device-faults", "stall@1500"},
                       {"--seconds", "20", "--json", report}),
            (tempDir() / "client-stall.log").string());
  ASSERT_EQ(c.wait(40), 5) << c.output();
  const auto j = readJson(report);
  const auto& d = j["device_faults"];
  EXPECT_EQ(d["first"], "stalled") << d.dump(2);
  EXPECT_EQ(d["first_tick"], 1499) << d.dump(2);  // the device's 1500th tick did not come
  EXPECT_EQ(d["ticks"], 1) << d.dump(2);
  EXPECT_EQ(d["max_force_n"].get<double>(), 0.0) << d.dump(2);
  EXPECT_TRUE(d["ended_run"].get<bool>()) << d.dump(2);
  EXPECT_GT(j["peak_force_n"].get<double>(), 0.0) << "guidance was felt before the stall";
  EXPECT_NE(c.output().find("device fault-injection: stalled at tick 1499: force zeroed"), std::string::npos)
      << c.output();
  // A plan that stalls a device that does not pace the loop is refused before anything starts.
  Process u(withDevice(s, {"--device", "sim", "--device-faults", "stall@10"}, {}),
            (tempDir() / "client-stall-unpaced.log").string());
  EXPECT_EQ(u.wait(20), 2) << u.output();
  EXPECT_NE(u.output().find("device sim does not pace the loop"), std::string::npos) << u.output();
}

TEST(DevicePluginRun, PluginsNotFoundOrRefusedAreExitTwoWithTheReason) {
  Server s("udp", "refused");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string text = writeFile("plain.so", "not a library\n");
  const struct {
    std::vector<std::string> device;
    std::string says;
  } cases[] = {
      {{"--device", "falcon"}, "--device falcon: no libariadne_device_falcon.so in "},
      {{"--device", "Falcon!"}, "--device: sim, mouse or a device plug-in's name"},
      {{"--device-plugin", text}, "device plug-in " + text + ": cannot be loaded: "},
      {{"--device", "sim", "--device-options", "turbo"}, "refused to start: unknown option 'turbo'"},
      {{"--device-plugin", kBuild + "/tests/plugins/libariadne_device_bad_abi.so"},
       "it was built for device ABI version 99; this host speaks version 1"},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.says);
    Process c(withDevice(s, k.device, {}), (tempDir() / "client-refused.log").string());
    EXPECT_EQ(c.wait(20), 2) << c.output();
    EXPECT_NE(c.output().find(k.says), std::string::npos) << c.output();
  }
}

TEST(DevicePluginRun, APluginWrittenFromTheDocsBuildsOutsideTheTreeAgainstTheInstalledHeaderAndCompletesARun) {
  const std::string code = docsExample();
  ASSERT_FALSE(code.empty()) << "docs/devices.md has no example plug-in between its markers";
  const auto prefix = tempDir() / "prefix", work = tempDir() / "outside";
  std::filesystem::create_directories(work);
  // The installed header only: the example sees nothing of the source tree.
  const RunResult installed = run("cmake --install '" + kBuild + "' --prefix '" + prefix.string() +
                                  "' --component device-sdk");
  ASSERT_EQ(installed.exit_code, 0) << installed.out;
  ASSERT_TRUE(std::filesystem::is_regular_file(prefix / "include/ariadne/haptic/device_plugin.h")) << installed.out;
  std::ofstream(work / "point_mass.c") << code;
  const std::string so = (work / "libariadne_device_pointmass.so").string();
  const RunResult built = run(std::string(ARIADNE_C_COMPILER) +
                              " -std=c11 -O2 -shared -fPIC -Wall -Wextra -Werror -I'" + prefix.string() +
                              "/include' '" + (work / "point_mass.c").string() + "' -o '" + so + "' -lm");
  ASSERT_EQ(built.exit_code, 0) << built.out;

  Server s("udp", "outside");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("outside");
  Process c(withDevice(s, {"--device-plugin", so}, {"--until-goal", "--seconds", "60", "--json", report}),
            (tempDir() / "client-outside.log").string());
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  EXPECT_EQ(j["device"], "point-mass");
  EXPECT_EQ(j["device_plugin"], so);
  // Found by name on ARIADNE_DEVICE_PATH too (devicecheck reads it and prints its record).
  const RunResult check = run("ARIADNE_DEVICE_PATH='" + work.string() + "' '" + kBin +
                              "/ariadne-devicecheck' --device pointmass --seconds 0.2");
  EXPECT_EQ(check.exit_code, 0) << check.out;
  EXPECT_NE(check.out.find("device point-mass: workspace [-0.080 -0.060 -0.035] .. [0.080 0.060 0.035] m, max "
                           "force 3.00 N"),
            std::string::npos)
      << check.out;
}
