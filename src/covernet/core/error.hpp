#pragma once
// Errors that reach a user. Every failure caused by input names where it happened
// (file, record, field) and what is wrong; nothing is logged and silently skipped.

#include <stdexcept>
#include <string>

namespace covernet {

// Bad input: a file that is missing, malformed, of the wrong shape or holding values
// outside their domain; a flag outside its range. The message is complete and meant
// for the user, e.g. "candidates.npy: element [3, 7, 1] is NaN".
// Control bytes other than newline and tab are shown as \xNN (see printable_message).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what);
  explicit InputError(const char* what) : InputError(std::string(what)) {}
};

// `text` with control bytes (and DEL) other than '\n' and '\t' written as \xNN. Input
// quoted into a message may hold any byte: a NUL would end what() early (the config fuzz
// test found "file: " followed by nothing for a key "\u0000"), an escape sequence would
// reach the user's terminal.
inline std::string printable_message(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  static const char* hex = "0123456789abcdef";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7f) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += ch;
    }
  }
  return out;
}

inline InputError::InputError(const std::string& what) : std::runtime_error(printable_message(what)) {}

// A training run that failed on its own terms: the loss became NaN or infinite. Neither
// bad input nor a bug in covernet, so the CLI reports it apart from both (exit code 4),
// with where it happened.
class TrainingFailure : public std::runtime_error {
 public:
  TrainingFailure(const std::string& what, int epoch, long long step, double lr)
      : std::runtime_error(what), epoch_(epoch), step_(step), lr_(lr) {}
  int epoch() const { return epoch_; }       // 1-based
  long long step() const { return step_; }   // 1-based, counted over the whole run
  double lr() const { return lr_; }

 private:
  int epoch_;
  long long step_;
  double lr_;
};

// "<where>: <what>" — the one spelling of a located message.
inline std::string located(const std::string& where, const std::string& what) {
  return where.empty() ? what : where + ": " + what;
}

}  // namespace covernet
