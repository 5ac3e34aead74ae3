// Small file helpers shared by the tests: a fresh folder per test (ctest
// runs the tests as parallel processes, so names must not clash), reading a
// whole file, and checking that Options::Validate names the bad field.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace nsfg::testing {

// An empty folder <gtest temp>/<prefix>_<suite>_<test>_<pid>.
inline std::string FreshTestDir(const std::string& prefix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = ::testing::TempDir() + "/" + prefix + "_" + info->test_suite_name() +
                          "_" + info->name() + "_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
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
