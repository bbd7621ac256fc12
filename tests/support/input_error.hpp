#pragma once
// The message of the InputError a call throws. Every parser's tests check that bad input
// is refused with a message naming the file, the field and what is wrong; this is the one
// way they catch it.

#include <string>
#include <utility>

#include "covernet/core/error.hpp"

namespace covernet::testing {

// What `f()` throws as InputError, or `none` when it returns. Other exceptions escape, so
// that a test sees a wrong kind of error as a failure.
template <class F>
std::string input_error_of(F&& f, const std::string& none = "") {
  try {
    std::forward<F>(f)();
  } catch (const InputError& e) {
    return e.what();
  }
  return none;
}

}  // namespace covernet::testing
