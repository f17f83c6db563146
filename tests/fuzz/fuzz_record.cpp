// Fuzz target: session records as ariadne-replay reads them (docs/record.md). The input is the
// file's bytes; the scene is the shipped corridor2d (the seeds were recorded on it), so that a
// header that passes leads on into the windows, worlds and ticks. ariadne::InputError and
// std::invalid_argument (a header this build cannot take) are the expected errors. The seeds are a
// corridor2d session recorded with `ariadne-client --record`, cut to its first 9 and 169 ticks
// (with the window they render, and an end record that counts them).
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "ariadne/client/replay.h"
#include "ariadne/common/error.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  ariadne::client::ReplayOptions o;
  o.scene_file = ARIADNE_SCENE_DIR "/corridor2d.xml";
  ariadne::client::ReplayResult r;
  try {
    r = ariadne::client::replaySession(in, "fuzz.rec", o);
  } catch (const ariadne::InputError& e) {
    FUZZ_CHECK(!e.message().empty());
    return 0;
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(std::string(e.what()).size() > 0);
    return 0;
  }
  FUZZ_CHECK(r.compared + r.fault_ticks <= r.ticks);
  FUZZ_CHECK(r.mismatched <= r.compared);
  FUZZ_CHECK(!(r.max_difference_n < 0));
  return 0;
}
