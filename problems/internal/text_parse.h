// Token parsing shared by the text readers (.fg, g2o/TORO, Plaza1 raw
// files), so that every reader words its errors the same way.
#pragma once

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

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

}  // namespace nsfg::internal
