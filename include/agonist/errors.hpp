// agonist: the error type raised for invalid parameters, and the helpers that build its messages
// (the checks themselves are in validation.hpp).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace agonist {

/// Raised at construction (never inside a per-tick call) when a parameter is invalid.
/// The message names the owner, the field and the offending value, e.g.
/// "Sigmoid: linear_limit (x0) must be > 0, got -0.01".
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace detail {

inline std::string format_value(double value) {
  std::ostringstream text;
  text.precision(17);
  text << value;
  return text.str();
}

[[noreturn]] inline void throw_config_error(const std::string& owner, const std::string& field,
                                            const std::string& requirement, double value) {
  throw ConfigError(owner + ": " + field + " must be " + requirement + ", got " +
                    format_value(value));
}

[[noreturn]] inline void throw_size_error(const std::string& owner, const std::string& field,
                                          long expected, long got) {
  throw ConfigError(owner + ": " + field + " must have " + std::to_string(expected) +
                    " entries, got " + std::to_string(got));
}

}  // namespace detail
}  // namespace agonist
