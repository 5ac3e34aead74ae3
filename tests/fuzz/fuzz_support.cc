#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "tests/common/non_finite_word.h"
#include "tests/fuzz/fuzz_target.h"

namespace nsfg::fuzz {
namespace fs = std::filesystem;

namespace {

std::map<std::string, Body>& Registry() {
  static std::map<std::string, Body> registry;
  return registry;
}

void RemoveScratch() {
  std::error_code ec;
  fs::remove_all(ScratchDir(), ec);
}

}  // namespace

bool Register(const char* name, Body body) {
  Registry()[name] = body;
  return true;
}

Body Find(const std::string& name) {
  auto it = Registry().find(name);
  return it == Registry().end() ? nullptr : it->second;
}

void Fail(const std::string& what, const std::string& detail) {
  std::cerr << "fuzz finding: " << what << (detail.empty() ? "" : ": ") << detail << std::endl;
  std::abort();
}

const std::string& ScratchDir() {
  // Never destroyed: the atexit handler that removes the folder runs after
  // the destructors of statics initialised before it was registered.
  static const std::string* const dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    auto* d = new std::string(std::string(tmp && *tmp ? tmp : "/tmp") + "/nsfg_fuzz_" +
                              std::to_string(getpid()));
    fs::create_directories(*d);
    std::atexit(RemoveScratch);
    return d;
  }();
  return *dir;
}

std::string WriteScratch(const std::string& name, std::string_view bytes) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) Fail("cannot write the scratch file " + path);
  return path;
}

std::string FreshScratchDir(const std::string& name) {
  const std::string dir = ScratchDir() + "/" + name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir;
}

void ExpectNoNonFiniteText(const std::string& what, const std::string& text) {
  const std::string word = testing::FirstNonFiniteWord(text);
  if (!word.empty())
    Fail(what + " contains the non-finite number \"" + word + "\"", text.substr(0, 2000));
}

}  // namespace nsfg::fuzz
