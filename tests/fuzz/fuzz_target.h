// The contract every reader fuzz target checks (issue 12), and the glue that
// builds one source file either as a libFuzzer target or into the replay
// program of the regression test.
//
// A target receives arbitrary bytes, writes them to a file (the readers
// take paths) and parses it. Allowed outcomes:
//  * the parse succeeds, and then the target checks what the reader
//    promises (the .fg round trip bit for bit, finite numbers, ...);
//  * the parse throws nsfg::InputError whose message starts with the path
//    of the file it names (the "path:line: ..." contract of STYLE.md).
// Anything else is a finding and aborts the process, so libFuzzer (and the
// replay test) report it: another exception type (a CheckError, a
// nlohmann::json::type_error, std::bad_alloc, std::length_error, ...), a
// crash, a sanitizer report (the fuzz build is ASan + UBSan with
// -fno-sanitize-recover=all), a leak (LeakSanitizer at exit of each input
// in libFuzzer) or a hang (libFuzzer's -timeout).
//
//   NSFG_FUZZ_TARGET(fg) { ... data, size ... }
//
// defines LLVMFuzzerTestOneInput when built with NSFG_LIBFUZZER, else
// registers the body under its name for tests/fuzz/replay_main.cc.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace nsfg::fuzz {

using Body = void (*)(const std::uint8_t* data, std::size_t size);

// Registers a target for the replay program (returns a dummy for static
// initialisation).
bool Register(const char* name, Body body);
// The registered body, or nullptr.
Body Find(const std::string& name);

// Prints "fuzz finding: <what>: <detail>" to stderr and aborts.
[[noreturn]] void Fail(const std::string& what, const std::string& detail = "");

// A scratch folder unique to this process (created once, removed at exit).
const std::string& ScratchDir();
// Writes `bytes` to ScratchDir()/name (replacing it) and returns the path.
std::string WriteScratch(const std::string& name, std::string_view bytes);
// Removes and recreates ScratchDir()/name as an empty folder; returns it.
std::string FreshScratchDir(const std::string& name);

// Runs `parse`; returns true if it returned, false if it threw an
// InputError whose message starts with `path` (the file it names). Any
// other outcome is a finding (Fail).
template <typename F>
bool ParseOrInputError(const std::string& path, F&& parse);

// Fails unless `text` (a table, a record) is free of the tokens "nan",
// "-nan", "inf", "-inf" (case-insensitive, as whole words).
void ExpectNoNonFiniteText(const std::string& what, const std::string& text);

}  // namespace nsfg::fuzz

#include <exception>
#include <new>
#include <typeinfo>

#include "problems/core.h"

template <typename F>
bool nsfg::fuzz::ParseOrInputError(const std::string& path, F&& parse) {
  try {
    parse();
    return true;
  } catch (const nsfg::InputError& e) {
    const std::string message = e.what();
    if (message.rfind(path, 0) != 0)
      Fail("InputError that does not start with the path " + path, message);
    return false;
  } catch (const std::exception& e) {
    Fail(std::string("unexpected exception (not InputError) ") + typeid(e).name(), e.what());
  } catch (...) {
    Fail("unexpected non-std exception");
  }
}

#ifdef NSFG_LIBFUZZER
#define NSFG_FUZZ_TARGET(name)                                                        \
  static void NsfgFuzzBody(const std::uint8_t* data, std::size_t size);               \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { \
    NsfgFuzzBody(data, size);                                                         \
    return 0;                                                                         \
  }                                                                                   \
  static void NsfgFuzzBody(const std::uint8_t* data, std::size_t size)
#else
#define NSFG_FUZZ_TARGET(name)                                                 \
  static void NsfgFuzzBody_##name(const std::uint8_t* data, std::size_t size); \
  [[maybe_unused]] static const bool kNsfgFuzzRegistered_##name =              \
      ::nsfg::fuzz::Register(#name, &NsfgFuzzBody_##name);                     \
  static void NsfgFuzzBody_##name(const std::uint8_t* data, std::size_t size)
#endif
