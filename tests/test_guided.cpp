// The papers' central result through the split system: every guided method, over UDP and over
// Cyclone DDS, brings the simulated person to the goal without a collision, on the maze and
// through narrow2d's strips (8 and 12 mm wider than the robot). Contact and clearance are on, as
// by default; the person is the Table 1 one (no operator file). The three clients run at once
// against one server, a session each.
// Measurement (scripts/bench_pose_coding.sh): ARIADNE_GUIDED_CLIENT_ARGS adds client arguments
// (split at spaces, e.g. "--pose-coding every --seed 3"); ARIADNE_GUIDED_REPORTS names a folder
// the reports are copied to.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "split_support.h"

using namespace ariadne;
using namespace ariadne::test;

namespace {
std::vector<std::string> extraClientArgs() {
  std::vector<std::string> args;
  const char* e = std::getenv("ARIADNE_GUIDED_CLIENT_ARGS");
  std::istringstream in(e ? e : "");
  for (std::string a; in >> a;) args.push_back(a);
  return args;
}

void keepReport(const std::string& path, const std::string& name) {
  const char* dir = std::getenv("ARIADNE_GUIDED_REPORTS");
  if (!dir || !*dir) return;
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(path, std::filesystem::path(dir) / name,
                             std::filesystem::copy_options::overwrite_existing);
}
}  // namespace

class GuidedSplit : public ::testing::TestWithParam<std::tuple<const char*, const char*>> {
 protected:
  std::string transport() const { return std::get<0>(GetParam()); }
  std::string sceneFile() const { return std::get<1>(GetParam()); }
};

TEST_P(GuidedSplit, EveryGuidedMethodReachesTheGoalWithoutACollision) {
  const std::string tag = sceneFile().substr(0, sceneFile().find('.'));
  Server s(transport(), tag, 0, sceneFile());
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::vector<std::string> methods = {"path", "balls", "channels"};
  std::vector<std::unique_ptr<Process>> clients;
  for (const auto& m : methods) {
    auto argv = clientArgs(s, {"--method", m, "--until-goal", "--seconds", "100", "--json", reportPath(tag + m)});
    argv.erase(argv.begin() + 3, argv.begin() + 5);  // no --operator: the default person
    const auto extra = extraClientArgs();
    argv.insert(argv.end(), extra.begin(), extra.end());
    clients.push_back(std::make_unique<Process>(
        argv, (tempDir() / ("client-" + transport() + "-" + tag + "-" + m + ".log")).string()));
  }
  for (std::size_t k = 0; k < methods.size(); ++k) {
    ASSERT_EQ(clients[k]->wait(150), 0) << clients[k]->output();
    const auto j = readJson(reportPath(tag + methods[k]));
    keepReport(reportPath(tag + methods[k]), transport() + "-" + tag + "-" + methods[k] + ".json");
    EXPECT_TRUE(j["completed"].get<bool>()) << methods[k] << " on " << tag << " over " << transport() << j.dump(2);
    EXPECT_EQ(j["collisions"].get<int>(), 0) << methods[k] << " on " << tag << " over " << transport() << j.dump(2);
    EXPECT_TRUE(j["contact"].get<bool>());
    EXPECT_EQ(j["method"], methods[k]);
  }
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0);
}

INSTANTIATE_TEST_SUITE_P(Scenes, GuidedSplit,
                         ::testing::Combine(::testing::Values("udp", "dds"),
                                            ::testing::Values("maze2d.xml", "narrow2d.xml")),
                         [](const auto& info) {
                           std::string s = std::get<1>(info.param);
                           return std::string(std::get<0>(info.param)) + "_" + s.substr(0, s.find('.'));
                         });
