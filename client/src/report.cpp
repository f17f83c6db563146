#include "report.h"

#include "ariadne/wire/convert.h"

namespace ariadne::client {

namespace {
// The rule's parameters and how many poses went out for each of its reasons.
nlohmann::json poseCodingJson(const PoseCodingConfig& c, const PoseCoder& coder) {
  nlohmann::json why = nlohmann::json::object();
  for (std::size_t k = 1; k < PoseCoder::kWhys; ++k) {
    const auto w = PoseCoder::Why(k);
    if (coder.count(w) > 0) why[PoseCoder::toString(w)] = coder.count(w);
  }
  return {{"mode", toString(c.coding)},
          {"weber", c.weber},
          {"velocity_floor_mps", c.velocity_floor},
          {"drift_m", c.drift},
          {"keepalive_ms", c.keepalive_s * 1e3},
          {"sent_for", why}};
}

nlohmann::json linkJson(const RunFigures& r) {
  const LinkFigures& l = r.link;
  nlohmann::json j = {{"rtt_p50_us", l.rtt.percentileUs(0.5)},
                      {"rtt_p99_us", l.rtt.percentileUs(0.99)},
                      {"received", l.counters.received},
                      {"lost", l.poses_sent >= l.answers ? l.poses_sent - l.answers : 0},
                      {"poses_sent", l.poses_sent},
                      {"poses_suppressed", l.coder.count(PoseCoder::Why::Held)},
                      {"dropped", l.counters.dropped()},
                      {"quality_min", l.quality_min},
                      {"longest_silence_s", l.longest_silence_s},
                      {"reconnects", l.reconnects},
                      {"transport", wire::toString(r.cfg.transport.kind)},
                      {"deadline_misses", l.transport.deadline_misses}};
  j["pose_coding"] = poseCodingJson(r.cfg.pose_coding, l.coder);
  const auto& ic = l.transport.impaired;
  j["impairment"] = {{"applied", r.cfg.impairment.describe()},
                     {"passed", ic.passed},
                     {"lost", ic.lost},
                     {"outage_lost", ic.outage_lost},
                     {"duplicated", ic.duplicated},
                     {"reordered", ic.reordered},
                     {"corrupted", ic.corrupted}};
  return j;
}
}  // namespace

nlohmann::json clientReport(const RunFigures& r) {
  const LoopFigures& f = r.loop;
  nlohmann::json j;
  j["completed"] = f.completed;
  j["collisions"] = f.collisions;
  j["time_s"] = f.completed ? f.completed_at_s : double(r.stats.ticks) * 1e-3;
  j["loop"] = {{"ticks", r.stats.ticks},
               {"overruns", r.stats.overruns},
               {"lateness_p99_us", r.stats.lateness.percentileUs(0.99)},
               {"lateness_max_us", r.stats.lateness.maxUs()},
               {"out_of_window_ticks", f.out_of_window_ticks},
               {"guided_ticks", f.guided_ticks},
               {"window_end_ticks", f.window_end_ticks},
               {"ended", haptic::toString(r.result)}};
  j["link"] = linkJson(r);
  j["channel_updates"] = r.link.windows_complete;
  j["model_epochs"] = r.link.epochs_seen;
  j["world_updates"] = f.worlds_taken;  // re-planned worlds the loop took (goal or obstacle changes followed)
  j["worlds_built"] = r.worlds_built;   // re-plans finished, also one that ended after the loop
  j["watchdog"] = {{"fades", r.watchdog.fades()},
                   {"fades_stale_model", r.watchdog.fades(FadeReason::StaleModel)},
                   {"fades_out_of_cache", r.watchdog.fades(FadeReason::OutOfCache)},
                   {"static_world", r.watchdog.staticWorld()},
                   {"longest_fade_s", r.watchdog.longestFade()},
                   {"silence_to_zero_s", r.watchdog.longestSilenceToZero()},
                   {"max_return_step_n", f.max_return_step_n},
                   {"min_gain", f.min_gain}};
  j["peak_force_n"] = f.peak_force_n;
  j["contact"] = r.cfg.contact;
  if (r.cfg.contact) j["max_penetration_m"] = f.max_penetration_m;  // the device's depth beyond the proxy
  j["goal"] = {f.goal.x(), f.goal.y(), f.goal.z()};
  j["end"] = {f.end.x(), f.end.y(), f.end.z()};
  j["method"] = wire::methodName(r.cfg.method);
  j["device"] = r.device ? r.device->name() : "mouse";
  if (r.device) {
    j["device_plugin"] = r.device->path();
    j["device_paces_loop"] = r.device->pacesLoop();
  }
  j["device_faults"] = {{"episodes", f.device_faults},
                        {"ticks", f.device_fault_ticks},
                        {"first", f.device_first_fault},
                        {"first_tick", f.device_first_fault_tick},
                        {"max_force_n", f.device_force_in_fault_n},
                        {"policy", toString(r.cfg.on_device_fault)},
                        {"ended_run", f.device_ended_run}};
  j["scene"] = r.scene_name;
  return j;
}

}  // namespace ariadne::client
