// Issue 12: no NaN or infinity ever reaches a record or a table. Scans the
// records of a suite directory (every number of every DIR/records/*.json
// finite; a record file that does not parse, e.g. one holding a bare NaN,
// fails) and a table's text (no "nan", "inf", "-nan", "-inf" token).
#pragma once

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/common/non_finite_word.h"

namespace nsfg::testing {

inline void ExpectFiniteNumbers(const nlohmann::json& j, const std::string& where) {
  if (j.is_number_float()) {
    EXPECT_TRUE(std::isfinite(j.get<double>())) << where;
  }
  if (j.is_object())
    for (const auto& [k, v] : j.items()) ExpectFiniteNumbers(v, where + "/" + k);
  if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i)
      ExpectFiniteNumbers(j[i], where + "/" + std::to_string(i));
}

// Returns the number of records scanned.
inline int ExpectNoNonFiniteRecords(const std::string& suite_dir) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(suite_dir + "/records")) {
    if (e.path().extension() != ".json") continue;
    std::ifstream in(e.path());
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const std::exception& ex) {
      ADD_FAILURE() << e.path() << " does not parse: " << ex.what();
      continue;
    }
    ExpectFiniteNumbers(j, e.path().string() + ":");
    ++n;
  }
  return n;
}

inline void ExpectNoNonFiniteText(const std::string& text, const std::string& what) {
  const std::string word = FirstNonFiniteWord(text);
  EXPECT_TRUE(word.empty()) << what << " contains \"" << word << "\"";
}

}  // namespace nsfg::testing
