#pragma once
// A complete window of the local channel turned into what the loop renders (the method's
// guidance over the window's cells) and what the live view draws. Network thread only: these
// allocate.
#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/guidance/safety.h"
#include "ariadne/wire/channel_codec.h"
#include "client_view.h"
#include "handoff.h"

namespace ariadne::client {

// Fills `b` from the assembled window: model, ids, goal and the method's guidance over them
// (method nullptr when the window holds nothing to guide along). heading_radius > 0 (SE2): the
// cells, goal and path measured in arc units at it, unrolled at the window's heading cut
// (guidance/heading.h). Throws std::invalid_argument for a window the guidance cannot take
// (WindowAssembler::build names the field; an SE2 window without a heading cut).
void installWindow(Bundle& b, const wire::WindowAssembler& a, wire::Method method, const guidance::GuidanceGains& gains,
                   int dim, std::uint64_t session, double heading_radius = 0);

// The window as the live view draws it.
ViewChannel viewOf(const wire::WindowAssembler& a, const Bundle& b, wire::Method method, int dim);

// Method 2's chain: the local cells from the window's current cell down the descent to the goal.
std::vector<std::int32_t> descentChain(const Bundle& b, std::int32_t current_id);

}  // namespace ariadne::client
