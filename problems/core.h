// Errors and always-on checks shared by every nsfg library.
//
// * Bad input (files, command line, JSON) throws `InputError` whose message
//   names the place: "path:line: expected a number for sigma, got \"abc\"".
// * Bugs are caught by `NSFG_CHECK(cond) << "message"`, which is always on
//   (also in Release builds) and throws `CheckError` naming __FILE__:__LINE__.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace nsfg {

// Malformed user input. The message is complete and user-facing.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// A violated internal invariant (a bug in nsfg, not in the input).
class CheckError : public std::logic_error {
 public:
  explicit CheckError(const std::string& message) : std::logic_error(message) {}
};

namespace internal {

// Collects the streamed message and throws when destroyed. Only ever created
// by NSFG_CHECK when the condition is false.
class CheckThrower {
 public:
  CheckThrower(const char* file, int line, const char* condition) {
    stream_ << file << ":" << line << ": check failed: " << condition << " ";
  }
  CheckThrower(const CheckThrower&) = delete;
  CheckThrower& operator=(const CheckThrower&) = delete;
  [[noreturn]] ~CheckThrower() noexcept(false) { throw CheckError(stream_.str()); }
  template <typename T>
  CheckThrower& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  std::ostringstream stream_;
};

}  // namespace internal
}  // namespace nsfg

#define NSFG_CHECK(condition) \
  if (condition) {            \
  } else /* NOLINT */         \
    ::nsfg::internal::CheckThrower(__FILE__, __LINE__, #condition)
