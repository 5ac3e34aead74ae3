// Small file helpers shared by the tests: a fresh folder per test (ctest
// runs the tests as parallel processes, so names must not clash), reading a
// whole file, and checking that Options::Validate names the bad field.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace nsfg::testing {

namespace internal {

// Removes the folders FreshTestDir made for a test when the test has
// passed; a failed test keeps them for a look (so does every test with
// NSFG_KEEP_TEST_DIRS set). Without this every ctest run left ~100 folders,
// some with whole suites, in the temp directory.
class RemoveFoldersOfPassedTests : public ::testing::EmptyTestEventListener {
 public:
  void Add(const std::string& dir) { dirs_.push_back(dir); }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (info.result()->Passed() && std::getenv("NSFG_KEEP_TEST_DIRS") == nullptr) {
      for (const std::string& d : dirs_) {
        std::error_code ec;
        std::filesystem::remove_all(d, ec);
      }
    }
    dirs_.clear();
  }

 private:
  std::vector<std::string> dirs_;
};

inline RemoveFoldersOfPassedTests& FolderCleaner() {
  // Owned by GoogleTest's listener list once appended.
  static RemoveFoldersOfPassedTests* cleaner = [] {
    auto* c = new RemoveFoldersOfPassedTests;
    ::testing::UnitTest::GetInstance()->listeners().Append(c);
    return c;
  }();
  return *cleaner;
}

}  // namespace internal

// An empty folder <gtest temp>/<prefix>_<suite>_<test>_<pid>, removed when
// the test passes (see RemoveFoldersOfPassedTests).
inline std::string FreshTestDir(const std::string& prefix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = ::testing::TempDir() + "/" + prefix + "_" + info->test_suite_name() +
                          "_" + info->name() + "_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  internal::FolderCleaner().Add(dir);
  return dir;
}

// The file's bytes ("" if it cannot be read).
inline std::string ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Expects options.Validate() to throw std::invalid_argument naming `field`.
template <typename Options>
void ExpectInvalidField(const Options& options, const std::string& field) {
  try {
    options.Validate();
    ADD_FAILURE() << "Validate() accepted a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

}  // namespace nsfg::testing
