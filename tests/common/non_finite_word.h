// The first word of a text that spells a non-finite number ("nan", "-nan",
// "inf", "-inf", "+inf", any case), or "" if none; words are runs of
// letters, digits, '-' and '+'. Shared by the record scans of the tests
// (no_non_finite.h) and the fuzz targets (tests/fuzz/fuzz_support.cc).
#pragma once

#include <cctype>
#include <string>

namespace nsfg::testing {

inline std::string FirstNonFiniteWord(const std::string& text) {
  std::string word;
  auto non_finite = [&] {
    std::string w;
    for (char c : word) w += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return w == "nan" || w == "-nan" || w == "inf" || w == "-inf" || w == "+inf";
  };
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '+') {
      word += c;
    } else {
      if (non_finite()) return word;
      word.clear();
    }
  }
  return non_finite() ? word : std::string();
}

}  // namespace nsfg::testing
