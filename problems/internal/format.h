// Shortest round-trip formatting of doubles (std::to_chars), so that files
// written by nsfg read back to the same bits.
#pragma once

#include <charconv>
#include <string>
#include <vector>

namespace nsfg::internal {

inline std::string FormatDouble(double value) {
  char buffer[64];
  auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

// Space-separated shortest forms.
template <typename Range>
std::string FormatDoubles(const Range& values) {
  std::string out;
  for (double v : values) {
    if (!out.empty()) out += ' ';
    out += FormatDouble(v);
  }
  return out;
}

}  // namespace nsfg::internal
