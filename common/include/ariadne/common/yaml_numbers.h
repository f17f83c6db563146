#pragma once
// Settings files that are a YAML map of numbers (server --config, operator files). Link yaml-cpp
// to use it. Setup only.
#include <yaml-cpp/yaml.h>

#include <string>

#include "ariadne/common/error.h"

namespace ariadne {

// Calls on(field, line, value) for each entry of the map in `path`. Throws InputError naming the
// file (and line) when it cannot be read, is not YAML, is not a map, or a value is not a number;
// `on` throws InputError itself for an unknown field or a bad value.
template <class On>
void forEachYamlNumber(const std::string& path, const std::string& what, On&& on) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, 0, "cannot read the " + what + " file");
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "not YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(path, 1, "expected a map of " + what + " settings");
  for (const auto& kv : root) {
    const int line = kv.first.Mark().line + 1;
    // A key that is not a scalar (`[1]: 2`, `? {a: 1}`, `? :`, `~: 1`) names no setting; as<std::string>()
    // threw YAML::TypedBadConversion past the caller for the first three (found by tests/fuzz/fuzz_yaml).
    if (!kv.first.IsScalar()) throw InputError(path, line, "expected a setting name as each key");
    const std::string field = kv.first.Scalar();
    double value;
    try {
      value = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(path, line, field + ": expected a number");
    }
    on(field, line, value);
  }
}

}  // namespace ariadne
