#pragma once
// Errors that reach a user. Every failure caused by input names where it happened
// (file, record, field) and what is wrong; nothing is logged and silently skipped.

#include <stdexcept>
#include <string>

namespace covernet {

// Bad input: a file that is missing, malformed, of the wrong shape or holding values
// outside their domain; a flag outside its range. The message is complete and meant
// for the user, e.g. "candidates.npy: element [3, 7, 1] is NaN".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "<where>: <what>" — the one spelling of a located message.
inline std::string located(const std::string& where, const std::string& what) {
  return where.empty() ? what : where + ": " + what;
}

}  // namespace covernet
