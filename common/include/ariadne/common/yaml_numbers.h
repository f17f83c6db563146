#pragma once
// Settings files that are a YAML map of numbers (server --config, operator files). Link yaml-cpp
// to use it. Setup only.
#include <yaml-cpp/yaml.h>

#include <string>

#include "ariadne/common/error.h"

namespace ariadne {

// Every YAML file the tools read comes through here: a regular file of at most kMaxConfigBytes
// (input_file.h), parsed, with no key given twice in any map (yaml-cpp keeps both silently, and
// lookups see the first). Throws InputError naming the file, and the line where there is one.
YAML::Node loadYamlFile(const std::string& path, const std::string& what);

// One setting's value: a number (or, for flag(), true or false). Fields that count take integer(), which takes an
// integer literal only and refuses 4.9, 4.0 and 1e3, so a fraction is never cut off silently.
class YamlNumber {
 public:
  YamlNumber(const std::string& path, const std::string& field, int line, const YAML::Node& value);
  double real() const;        // throws InputError for true or false
  long long integer() const;  // throws InputError for what is not an integer literal
  // A yes-or-no setting: true or false (YAML 1.2's spellings only), nothing else.
  bool flag() const;

 private:
  std::string path_, field_;
  int line_;
  std::string text_;
  double real_ = 0;
  bool numeric_ = false;
};

// Calls on(field, line, const YamlNumber&) for each entry of the map in `path`. Throws InputError
// naming the file (and line) when it cannot be read, is not YAML, is not a map, has a key twice or
// a value is not a number; `on` throws InputError itself for an unknown field or a bad value.
template <class On>
void forEachYamlNumber(const std::string& path, const std::string& what, On&& on) {
  const YAML::Node root = loadYamlFile(path, what);
  if (!root.IsMap()) throw InputError(path, 1, "expected a map of " + what + " settings");
  for (const auto& kv : root) {
    const int line = kv.first.Mark().line + 1;
    // A key that is not a scalar (`[1]: 2`, `? {a: 1}`, `? :`, `~: 1`) names no setting; as<std::string>()
    // threw YAML::TypedBadConversion past the caller for the first three (found by tests/fuzz/fuzz_yaml).
    if (!kv.first.IsScalar()) throw InputError(path, line, "expected a setting name as each key");
    const std::string field = kv.first.Scalar();
    on(field, line, YamlNumber(path, field, line, kv.second));
  }
}

}  // namespace ariadne
