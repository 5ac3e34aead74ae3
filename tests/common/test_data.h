// Where tests find data: the authors' data sets in ../shared/data (CI has
// them; a fresh clone may not, and then those tests skip with a reason) and
// the repository's own fixtures in tests/data.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace nsfg::testing {

inline std::string SharedData(const std::string& relative) {
  return std::string(NSFG_SHARED_DATA) + "/" + relative;
}

inline std::string TestData(const std::string& relative) {
  return std::string(NSFG_TEST_DATA) + "/" + relative;
}

inline bool HaveSharedData() { return std::filesystem::is_directory(NSFG_SHARED_DATA); }

// Skips the current test when the shared data folder is absent.
#define NSFG_REQUIRE_SHARED_DATA()                                                   \
  do {                                                                               \
    if (!::nsfg::testing::HaveSharedData())                                          \
      GTEST_SKIP() << "needs the authors' data in " NSFG_SHARED_DATA " (not found)"; \
  } while (0)

}  // namespace nsfg::testing
