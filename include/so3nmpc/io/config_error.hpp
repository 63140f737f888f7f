#pragma once
// The one exception every configuration reader throws (vehicles, controllers, scenarios), so a
// caller can catch bad input in one place and show the user where it is.
#include <stdexcept>
#include <string>
#include <utility>

namespace so3nmpc {

/// A configuration that cannot be used. what() reads
/// `<source>[:<line>]: <field>: <problem>`, e.g.
/// `configs/vehicles/firefly.yaml:21: rotors[2].angle_deg: expected a number, got 'north'`.
class ConfigError : public std::runtime_error {
 public:
  /// @param source  the file path, or a name for text that did not come from a file
  /// @param field   path of the offending entry, keys joined by '.' and list indices in
  ///                brackets (`rotors[2].spin`); empty for problems with the whole document
  /// @param problem what is wrong, quoting the offending value
  /// @param line    1-based line in `source`, or 0 when unknown
  ConfigError(std::string source, std::string field, std::string problem, int line = 0)
      : std::runtime_error(format(source, field, problem, line)),
        source_(std::move(source)),
        field_(std::move(field)),
        problem_(std::move(problem)),
        line_(line) {}

  const std::string& source() const noexcept { return source_; }
  const std::string& field() const noexcept { return field_; }
  const std::string& problem() const noexcept { return problem_; }
  /// 1-based line of the offending entry, 0 when unknown.
  int line() const noexcept { return line_; }

 private:
  static std::string format(const std::string& source, const std::string& field,
                            const std::string& problem, int line) {
    std::string m = source;
    if (line > 0) m += ":" + std::to_string(line);
    m += ": ";
    if (!field.empty()) m += field + ": ";
    return m + problem;
  }

  std::string source_, field_, problem_;
  int line_;
};

}  // namespace so3nmpc
