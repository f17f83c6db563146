#include "session_header.h"

#include <cmath>
#include <stdexcept>

#include "ariadne/common/tool.h"
#include "ariadne/wire/convert.h"
#include "ariadne/wire/frame.h"

namespace ariadne::client {

namespace {
nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

std::string hex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (const unsigned char c : bytes) {
    out.push_back(digits[c >> 4]);
    out.push_back(digits[c & 15]);
  }
  return out;
}

// The key's value, or std::invalid_argument naming the key (a.b.c) and what it should hold.
const nlohmann::json& at(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw std::invalid_argument("header: no '" + where + key + "'");
  return j.at(key);
}
double number(const nlohmann::json& j, const char* key, const std::string& where = "") {
  const auto& v = at(j, key, where);
  if (!v.is_number()) throw std::invalid_argument("header: '" + where + key + "' is not a number");
  return v.get<double>();
}
// A whole number in [lo, hi], or std::invalid_argument naming the key.
int whole(const nlohmann::json& j, const char* key, const std::string& where, int lo, int hi) {
  const double v = number(j, key, where);
  if (!(v >= lo && v <= hi) || v != std::floor(v))
    throw std::invalid_argument("header: '" + where + key + "' is not a whole number in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  return static_cast<int>(v);
}
bool flag(const nlohmann::json& j, const char* key) {
  const auto& v = at(j, key, "");
  if (!v.is_boolean()) throw std::invalid_argument(std::string("header: '") + key + "' is not true or false");
  return v.get<bool>();
}
std::string text(const nlohmann::json& j, const char* key) {
  const auto& v = at(j, key, "");
  if (!v.is_string()) throw std::invalid_argument(std::string("header: '") + key + "' is not a string");
  return v.get<std::string>();
}
Eigen::Vector3d vecOf(const nlohmann::json& j, const char* key, const std::string& where) {
  const auto& v = at(j, key, where);
  if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
    throw std::invalid_argument("header: '" + where + key + "' is not three numbers");
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}
}  // namespace

nlohmann::json recordHeader(const HeaderInputs& in) {
  const auto& c = in.caps;
  const auto& m = in.mapping;
  return {{"format", 1},
          {"ariadne", kProjectVersion},
          {"protocol", wire::kProtocolVersion},
          {"scene", {{"file", in.scene_file}, {"sha256", hex(in.scene_sha)}, {"name", in.scene.name}}},
          {"model_dirs", in.cfg.model_dirs},
          {"method", wire::methodName(in.cfg.method)},
          {"contact", in.cfg.contact},
          {"contact_params",
           {{"stiffness", in.cfg.contact_params.stiffness},
            {"damping", in.cfg.contact_params.damping},
            {"skin", in.cfg.contact_params.skin}}},
          {"wall_reach", in.cfg.wall_reach},
          {"paper_local_paths", in.cfg.paper_local_paths},
          {"mapping",
           {{"dim", m.dim},
            {"scale", m.scale},
            {"force_scale", m.force_scale},
            {"offset", vec(m.offset)},
            {"height", m.height}}},
          {"device",
           {{"workspace_lo", vec(c.workspace_lo)},
            {"workspace_hi", vec(c.workspace_hi)},
            {"max_force", c.max_force},
            {"max_stiffness", c.max_stiffness},
            {"max_damping", c.max_damping},
            {"max_force_rate", c.max_force_rate},
            {"max_speed", c.max_speed},
            {"rate_hz", c.rate_hz},
            {"dof_in", c.dof_in},
            {"dof_out", c.dof_out},
            {"buttons", c.buttons},
            {"orientation", c.orientation}}},
          {"session", in.session}};
}

std::string sceneDigest(const std::string& file) { return hex(wire::sha256File(file)); }

RecordedSetup parseRecordHeader(const nlohmann::json& j) {
  RecordedSetup s;
  if (!(number(j, "format") == 1))
    throw std::invalid_argument("header: format " + at(j, "format", "").dump() + ", not 1");
  s.ariadne_version = text(j, "ariadne");
  s.protocol = std::uint32_t(whole(j, "protocol", "", 0, 1 << 30));
  const auto& scene = at(j, "scene", "");
  s.scene_file = text(scene, "file");
  s.scene_sha = text(scene, "sha256");  // hex
  s.scene_name = text(scene, "name");
  for (const auto& d : at(j, "model_dirs", "")) {
    if (!d.is_string()) throw std::invalid_argument("header: 'model_dirs' holds a non-string");
    s.model_dirs.push_back(d.get<std::string>());
  }
  s.method = wire::methodOf(text(j, "method"));
  s.contact = flag(j, "contact");
  s.paper_local_paths = flag(j, "paper_local_paths");
  const auto& cp = at(j, "contact_params", "");
  s.contact_params.stiffness = number(cp, "stiffness", "contact_params.");
  s.contact_params.damping = number(cp, "damping", "contact_params.");
  s.contact_params.skin = number(cp, "skin", "contact_params.");
  s.wall_reach = number(j, "wall_reach");
  const auto& m = at(j, "mapping", "");
  s.mapping.dim = whole(m, "dim", "mapping.", 2, 3);
  s.mapping.scale = number(m, "scale", "mapping.");
  s.mapping.force_scale = number(m, "force_scale", "mapping.");
  s.mapping.offset = vecOf(m, "offset", "mapping.");
  s.mapping.height = number(m, "height", "mapping.");
  const auto& d = at(j, "device", "");
  auto& c = s.caps;
  c.workspace_lo = vecOf(d, "workspace_lo", "device.");
  c.workspace_hi = vecOf(d, "workspace_hi", "device.");
  c.max_force = number(d, "max_force", "device.");
  c.max_stiffness = number(d, "max_stiffness", "device.");
  c.max_damping = number(d, "max_damping", "device.");
  c.max_force_rate = number(d, "max_force_rate", "device.");
  c.max_speed = number(d, "max_speed", "device.");
  c.rate_hz = number(d, "rate_hz", "device.");
  c.dof_in = whole(d, "dof_in", "device.", 0, 64);
  c.dof_out = whole(d, "dof_out", "device.", 0, 64);
  c.buttons = whole(d, "buttons", "device.", 0, 64);
  const auto& o = at(d, "orientation", "device.");
  if (!o.is_boolean()) throw std::invalid_argument("header: 'device.orientation' is not true or false");
  c.orientation = o.get<bool>();
  const auto& session = at(j, "session", "");
  if (!session.is_number_unsigned()) throw std::invalid_argument("header: 'session' is not a session id");
  s.session = session.get<std::uint64_t>();
  return s;
}

}  // namespace ariadne::client
