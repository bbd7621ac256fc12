#pragma once
// Small helpers shared by trajset's sources: the one shape of an options message, the
// one way of throwing it, and result timings.

#include <chrono>
#include <sstream>
#include <string>

#include "covernet/core/error.hpp"

namespace covernet::trajset::detail {

// "<field> = <value>: <rule>", e.g. "epsilon_m = -1: must be > 0" (values as a stream
// prints them: -1, 0.25, nan, inf).
template <typename T>
std::string invalid_field(const std::string& field, const T& value, const std::string& rule) {
  std::ostringstream os;
  os << field << " = " << value << ": " << rule;
  return os.str();
}

// Throws InputError "<what>: <problem>" unless `problem` (a validate() result) is empty.
inline void throw_if_invalid(const std::string& what, const std::string& problem) {
  if (!problem.empty()) throw InputError(what + ": " + problem);
}

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace covernet::trajset::detail
