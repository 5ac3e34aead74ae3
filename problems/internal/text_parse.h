// Token parsing shared by the text readers (.fg, g2o/TORO, Plaza1 raw
// files), so that every reader words its errors the same way.
#pragma once

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "problems/core.h"

namespace nsfg::internal {

// Whitespace-separated tokens of a line.
inline std::vector<std::string> Tokenize(const std::string& text) {
  std::vector<std::string> tokens;
  std::istringstream in(text);
  std::string t;
  while (in >> t) tokens.push_back(t);
  return tokens;
}

// Parses `token` as a finite double into *value. On failure returns the
// message (without a location): `expected a number for FIELD, got "abc"`,
// `FIELD must be finite, got "nan"`, `FIELD is out of range: "1e999"`;
// returns "" on success. A leading '+' is accepted.
inline std::string ParseFiniteDouble(const std::string& token, const std::string& field,
                                     double* value) {
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (!token.empty() && *begin == '+') ++begin;
  auto [ptr, ec] = std::from_chars(begin, end, *value);
  if (ec == std::errc::result_out_of_range) return field + " is out of range: \"" + token + "\"";
  if (ec != std::errc() || ptr != end)
    return "expected a number for " + field + ", got \"" + token + "\"";
  if (!std::isfinite(*value)) return field + " must be finite, got \"" + token + "\"";
  return "";
}

// One tokenised line of a text file, with the helpers every reader uses to
// report errors against it as "path:line: message" (InputError).
class TokenLine {
 public:
  TokenLine(const std::string& path, int line, std::vector<std::string> tokens)
      : path_(path), line_(line), tokens_(std::move(tokens)) {}

  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(path_ + ":" + std::to_string(line_) + ": " + message);
  }

  int line() const { return line_; }
  int size() const { return static_cast<int>(tokens_.size()); }
  const std::string& operator[](int i) const { return tokens_[i]; }

  // Token i as a finite double; `field` names it in the error.
  double Number(int i, const std::string& field) const {
    if (i >= size()) Fail("missing " + field);
    double value = 0.0;
    const std::string error = ParseFiniteDouble(tokens_[i], field, &value);
    if (!error.empty()) Fail(error);
    return value;
  }

 private:
  std::string path_;
  int line_;
  std::vector<std::string> tokens_;
};

}  // namespace nsfg::internal
