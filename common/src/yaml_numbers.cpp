#include "ariadne/common/yaml_numbers.h"

#include <charconv>
#include <unordered_map>
#include <vector>

#include "ariadne/common/input_file.h"

namespace ariadne {
namespace {

// Far more values than a 1 MiB file can write out; only aliases (`*a`) reach it, expanding.
constexpr std::size_t kMaxYamlNodes = std::size_t(1) << 20;

void refuseDuplicateKeys(const YAML::Node& root, const std::string& path) {
  std::vector<YAML::Node> todo{root};
  std::size_t seen = 0;
  while (!todo.empty()) {
    const YAML::Node node = todo.back();
    todo.pop_back();
    if (++seen > kMaxYamlNodes)
      throw InputError(path, 0, "more than " + std::to_string(kMaxYamlNodes) + " values (aliases expanding?)");
    if (node.IsSequence()) {
      for (const auto& item : node) todo.push_back(item);
    } else if (node.IsMap()) {
      std::unordered_map<std::string, int> lines;  // scalar key -> its first line
      for (const auto& kv : node) {
        const int line = kv.first.Mark().line + 1;
        if (kv.first.IsScalar()) {
          const auto [first, fresh] = lines.emplace(kv.first.Scalar(), line);
          if (!fresh)
            throw InputError(path, line,
                             "duplicate key '" + kv.first.Scalar() + "' (first given at line " +
                                 std::to_string(first->second) + ")");
        } else {
          todo.push_back(kv.first);
        }
        todo.push_back(kv.second);
      }
    }
  }
}

}  // namespace

YAML::Node loadYamlFile(const std::string& path, const std::string& what) {
  const std::string text = readInputFile(path, kMaxConfigBytes, what);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "not YAML: " + e.msg);
  }
  refuseDuplicateKeys(root, path);
  return root;
}

YamlNumber::YamlNumber(const std::string& path, const std::string& field, int line, const YAML::Node& value)
    : path_(path), field_(field), line_(line) {
  text_ = value.IsScalar() ? value.Scalar() : std::string();
  // What the field is read as decides what is wrong with it: real() and integer() refuse what
  // is no number, flag() what is not true or false.
  if (text_ == "true" || text_ == "false") return;
  try {
    real_ = value.as<double>();
    numeric_ = true;
  } catch (const YAML::Exception&) {
  }
}

double YamlNumber::real() const {
  if (!numeric_) throw InputError(path_, line_, field_ + ": expected a number");
  return real_;
}

bool YamlNumber::flag() const {
  if (text_ == "true") return true;
  if (text_ == "false") return false;
  throw InputError(path_, line_, field_ + ": expected true or false, not '" + text_ + "'");
}

long long YamlNumber::integer() const {
  // An optional sign and digits, nothing else: a cast would read 4.9 as 4.
  const std::size_t sign = !text_.empty() && (text_[0] == '+' || text_[0] == '-') ? 1 : 0;
  const bool digits = text_.size() > sign && text_.find_first_not_of("0123456789", sign) == std::string::npos;
  if (!digits) throw InputError(path_, line_, field_ + ": expected an integer, not '" + text_ + "'");
  long long v = 0;
  const char* b = text_.data() + (text_[0] == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(b, text_.data() + text_.size(), v);
  if (ec != std::errc() || end != text_.data() + text_.size())
    throw InputError(path_, line_, field_ + ": " + text_ + " is out of range");
  return v;
}

}  // namespace ariadne
