#pragma once
// Private to io: typed, line-aware access to a YAML document for the controller configs. Every
// failure is a ConfigError naming the field path, the offending value and, where known, the line.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <utility>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/io/config_error.hpp"

namespace so3nmpc::detail {

inline constexpr double kDeg = M_PI / 180.0;

inline std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

inline std::string indexed(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

inline std::string listOf(const std::vector<std::string>& keys) {
  std::string s;
  for (const std::string& k : keys) s += (s.empty() ? "" : ", ") + k;
  return s;
}

/// Renders a node for an error message: the scalar as written, or a flow-style excerpt.
inline std::string show(const YAML::Node& n) {
  if (!n.IsDefined()) return "nothing";
  if (n.IsNull()) return "an empty value";
  if (n.IsScalar()) return (n.Tag() == "!" ? "the string '" : "'") + n.Scalar() + "'";
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << n;
  std::string s = e.c_str();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return (n.IsSequence() ? "the list " : "the map ") + s;
}

/// Typed access to one document; every failure is a ConfigError with field, value and line.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& field,
                         const std::string& problem) const {
    int line = 0;
    if (at.IsDefined()) {
      const YAML::Mark m = at.Mark();
      if (!m.is_null()) line = m.line + 1;
    }
    throw ConfigError(source_, field, problem, line);
  }

  /// `n` must be a map whose keys are all in `allowed`, each at most once.
  void checkMap(const YAML::Node& n, const std::string& field,
                const std::vector<std::string>& allowed) const {
    if (!n.IsMap()) fail(n, field, "expected a map of keys, got " + show(n));
    std::set<std::string> seen;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(kv.first, field, "keys must be plain names");
      const std::string key = kv.first.Scalar();
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        fail(kv.first, join(field, key), "unknown key; allowed keys are: " + listOf(allowed));
      if (!seen.insert(key).second) fail(kv.first, join(field, key), "duplicate key");
    }
  }

  YAML::Node required(const YAML::Node& map, const std::string& path,
                      const std::string& key) const {
    const YAML::Node c = map[key];
    if (!c.IsDefined()) fail(map, join(path, key), "missing required key");
    return c;
  }

  /// Which of two mutually exclusive keys is given: 0 for `a`, 1 for `b`, -1 for neither
  /// (an error when `needed`).
  int oneOf(const YAML::Node& map, const std::string& path, const std::string& a,
            const std::string& b, bool needed) const {
    const bool has_a = map[a].IsDefined(), has_b = map[b].IsDefined();
    if (has_a && has_b)
      fail(map[b], join(path, b), "give either " + a + " or " + b + ", not both");
    if (!has_a && !has_b && needed)
      fail(map, join(path, a), "missing required key (or give " + b + " instead)");
    return has_a ? 0 : has_b ? 1 : -1;
  }

  double positive(const YAML::Node& n, const std::string& field) const {
    const double v = number(n, field);
    if (!(v > 0.0)) fail(n, field, "must be > 0, got " + show(n));
    return v;
  }

  double nonNegative(const YAML::Node& n, const std::string& field) const {
    const double v = number(n, field);
    if (!(v >= 0.0)) fail(n, field, "must be >= 0, got " + show(n));
    return v;
  }

  /// The optional non-negative number at map[key], or `fallback` when the key is absent.
  double optionalNonNegative(const YAML::Node& map, const std::string& key,
                             double fallback) const {
    const YAML::Node n = map[key];
    return n.IsDefined() ? nonNegative(n, key) : fallback;
  }

  void requireSequence(const YAML::Node& n, const std::string& field, std::size_t len,
                       const std::string& what) const {
    if (!n.IsSequence()) fail(n, field, "expected " + what + ", got " + show(n));
    if (n.size() != len)
      fail(n, field,
           "expected " + what + " (" + std::to_string(len) + " entries), got " +
               std::to_string(n.size()) + " entries");
  }

  /// A finite number written as a plain (unquoted) YAML scalar.
  double number(const YAML::Node& n, const std::string& field) const {
    double v = 0.0;
    if (!n.IsScalar() || n.Tag() == "!" || !YAML::convert<double>::decode(n, v)) {
      fail(n, field, "expected a number, got " + show(n));
    }
    if (!std::isfinite(v)) fail(n, field, "must be a finite number, got " + show(n));
    return v;
  }

  /// A number, or .inf where the setting means "no limit".
  double numberOrInfinity(const YAML::Node& n, const std::string& field) const {
    if (n.IsScalar() && n.Tag() != "!" && (n.Scalar() == ".inf" || n.Scalar() == ".Inf")) {
      return std::numeric_limits<double>::infinity();
    }
    return number(n, field);
  }

  int integer(const YAML::Node& n, const std::string& field) const {
    const double v = number(n, field);
    if (v != std::floor(v) || std::abs(v) > 1e9) {
      fail(n, field, "expected a whole number, got " + show(n));
    }
    return static_cast<int>(v);
  }

  bool boolean(const YAML::Node& n, const std::string& field) const {
    if (n.IsScalar() && n.Tag() != "!" && (n.Scalar() == "true" || n.Scalar() == "false")) {
      return n.Scalar() == "true";
    }
    fail(n, field, "expected true or false, got " + show(n));
  }

  /// One of `names` (a plain scalar); returns its index.
  int choice(const YAML::Node& n, const std::string& field,
             const std::vector<std::string>& names) const {
    if (n.IsScalar()) {
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (n.Scalar() == names[i]) return static_cast<int>(i);
      }
    }
    std::string list;
    for (const std::string& a : names) list += (list.empty() ? "" : " or ") + a;
    fail(n, field, "expected " + list + ", got " + show(n));
  }

  Vec3 vec3(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence() || n.size() != 3) {
      fail(n, field, "expected a list of three numbers [x, y, z], got " + show(n));
    }
    Vec3 v;
    for (std::size_t i = 0; i < 3; ++i) {
      v(static_cast<int>(i)) = number(n[i], field + "[" + std::to_string(i) + "]");
    }
    return v;
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

/// Calls f(node, field) for map[key] when present.
template <class F>
inline void ifPresent(const YAML::Node& map, const std::string& path, const char* key, F&& f) {
  const YAML::Node n = map[key];
  const std::string field = join(path, key);
  if (n.IsDefined()) f(n, field);
}

/// The node at a dotted path (for the line of a validation error); undefined if absent.
inline YAML::Node findNode(YAML::Node n, const std::string& path) {
  std::stringstream ss(path);
  std::string key;
  while (std::getline(ss, key, '.')) {
    if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    n = n[key];
    if (!n.IsDefined()) return n;
  }
  return n;
}

/// Loads `yaml_text`; a syntax error is a ConfigError with the line.
inline YAML::Node loadYaml(const std::string& yaml_text, const std::string& source_name) {
  try {
    return YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source_name, "", "not valid YAML: " + e.msg,
                      e.mark.is_null() ? 0 : e.mark.line + 1);
  }
}

/// Throws the ConfigError for a validate() message "field.path must be ..." at that field's node;
/// `renames` maps SI field names in the message to the file's keys (e.g. degrees).
[[noreturn]] inline void failValidation(
    const Reader& rd, const YAML::Node& root, const std::string& message,
    const std::vector<std::pair<std::string, std::string>>& renames) {
  const std::string first = message.substr(0, message.find(' '));
  const std::string problem = message.substr(first.size() + 1);
  std::string field = first.back() == ':' ? first.substr(0, first.size() - 1) : first;
  bool renamed = false;
  for (const auto& [si, file] : renames) {
    const std::size_t at = field.find(si);
    if (at != std::string::npos) {
      field.replace(at, si.size(), file);
      renamed = true;
    }
  }
  const YAML::Node node = findNode(root, field);
  // A key the file gives in other units (degrees): say what the file wrote next to the SI text.
  std::string note = " (value in SI units)";
  if (renamed && node.IsDefined() && node.IsScalar())
    note = " (value in SI units; the file says " + node.Scalar() + ")";
  rd.fail(node, field, problem + note);
}

/// The whole file; ConfigError naming it if it cannot be read.
inline std::string readConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open the file");
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

}  // namespace so3nmpc::detail
