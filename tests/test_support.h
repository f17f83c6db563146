#pragma once
// Helpers shared by the tests: temporary files, scene text, running a binary.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "ariadne/common/error.h"
#include "ariadne/common/scene.h"

namespace ariadne::test {

// The scene text is refused with a message holding `expect` (and `where`, when given).
inline void expectSceneRefused(const std::string& xml, const std::string& expect, const std::string& where = "") {
  try {
    parseScene(xml, "x.xml");
    ADD_FAILURE() << "accepted: " << xml;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    if (!where.empty()) {
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    }
  }
}

// Built under AddressSanitizer or ThreadSanitizer (scripts/sanitize.sh): what runs is several
// times slower, and a few timing bounds of the process tests are wider there. gcc names them by
// macro, clang by __has_feature.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define ARIADNE_TEST_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || defined(ARIADNE_TEST_SANITIZED)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// Draw order: seeded cases draw a point's coordinates one statement at a time, the last one
// first. The arguments of one call are evaluated in an order the compiler picks (gcc: last
// first, clang: first first), so `Vec3(u(rng), u(rng), w(rng))` is another point under each, and
// a failing case's printed seed and sample would not reproduce under the other compiler. Last
// first is the order the cases were written and checked under.

inline std::filesystem::path tempDir() {
  static std::filesystem::path dir = [] {
    std::random_device rd;
    auto p = std::filesystem::temp_directory_path() / ("ariadne-test-" + std::to_string(rd()));
    std::filesystem::create_directories(p);
    return p;
  }();
  return dir;
}

// Mode 0600 whatever the umask: a key file others may read is refused (wire::loadKeyFile).
inline std::string writeFile(const std::string& name, const std::string& text) {
  auto p = tempDir() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
  std::filesystem::permissions(p, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  return p.string();
}

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout, with stderr unless the command redirected it
};

inline RunResult run(const std::string& command) {
  RunResult r;
  // stderr joins stdout unless the command redirects it itself.
  const bool ownStderr = command.find("2>") != std::string::npos;
  FILE* pipe = popen((ownStderr ? command : command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A 2-D serpentine maze: `walls` walls across the unit square with gaps at alternating ends.
inline std::string serpentineScene(int walls, int maxDepth, double robotRadius = 0.008) {
  std::ostringstream o;
  const double pitch = 1.0 / (walls + 1), thick = 0.01, gap = 0.06;
  o << "<scene name='serpentine" << walls << "' dim='2'>\n <bounds min='0 0' max='1 1' z='0'/>\n"
    << " <robot name='puck'><cylinder radius='" << robotRadius << "' length='0.05'/></robot>\n";
  for (int w = 0; w < walls; ++w) {
    const double y = pitch * (w + 1);
    const double len = 1.0 - gap;
    const double cx = (w % 2 == 0) ? len / 2 : 1.0 - len / 2;  // gap right, then left
    o << " <obstacle name='w" << w << "'><box size='" << len << " " << thick << " 0.2' xyz='" << cx << " " << y
      << " 0'/></obstacle>\n";
  }
  const double x0 = (walls % 2 == 0) ? 0.05 : 0.95;  // far end of the last lane from its gap
  o << " <query init='0.05 " << pitch / 2 << "' goal='" << x0 << " " << 1.0 - pitch / 2 << "'/>\n"
    << " <planner max-depth='" << maxDepth << "'/>\n</scene>\n";
  return o.str();
}

// A 3-D scene of `plates` horizontal plates across the box, each with a square hole at a place
// drawn from `seed` (a hole `holeOver` robot diameters wide), and a shelf over some holes; a
// sphere robot goes from below the first plate to above the last.
inline std::string platesScene(unsigned seed, int plates, int maxDepth, double robotRadius, double holeOver = 1.6) {
  std::ostringstream o;
  unsigned x = seed * 2654435761u + 12345u;
  auto uniform = [&](double lo, double hi) {
    x = x * 1664525u + 1013904223u;
    return lo + (hi - lo) * ((x >> 8) & 0xffffff) / double(0x1000000);
  };
  const double thick = 0.03, hole = holeOver * 2 * robotRadius;
  o << "<scene name='plates" << seed << "' dim='3'>\n <bounds min='0 0 0' max='1 1 1'/>\n"
    << " <robot name='ball'><sphere radius='" << robotRadius << "'/></robot>\n";
  for (int p = 0; p < plates; ++p) {
    const double z = (p + 1.0) / (plates + 1);
    const double hx = uniform(0.15, 0.85), hy = uniform(0.15, 0.85);
    const double x0 = hx - hole / 2, x1 = hx + hole / 2, y0 = hy - hole / 2, y1 = hy + hole / 2;
    auto box = [&](const char* name, double ax, double bx, double ay, double by) {
      if (bx - ax <= 1e-9 || by - ay <= 1e-9) return;
      o << " <obstacle name='p" << p << name << "'><box size='" << bx - ax << " " << by - ay << " " << thick
        << "' xyz='" << (ax + bx) / 2 << " " << (ay + by) / 2 << " " << z << "'/></obstacle>\n";
    };
    box("w", 0, x0, 0, 1);
    box("e", x1, 1, 0, 1);
    box("s", x0, x1, 0, y0);
    box("n", x0, x1, y1, 1);
    if (uniform(0, 1) < 0.5)  // a shelf above the hole, off to one side
      o << " <obstacle name='shelf" << p << "'><box size='" << hole << " " << hole << " 0.02' xyz='" << hx + hole << " "
        << hy << " " << z + 4 * thick + robotRadius << "'/></obstacle>\n";
  }
  o << " <query init='0.5 0.5 " << 0.5 / (plates + 1) << "' goal='0.5 0.5 " << 1 - 0.5 / (plates + 1) << "'/>\n"
    << " <planner max-depth='" << maxDepth << "'/>\n</scene>\n";
  return o.str();
}

}  // namespace ariadne::test
