// Runs the nsfg program (NSFG_BINARY) and captures its exit status and
// merged output, for end-to-end tests.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace nsfg::testing {

struct CliRun {
  int status = -1;
  std::string out;  // stdout and stderr, merged
};

// Runs `command` with /bin/sh (stderr merged into the output).
inline CliRun RunShell(const std::string& shell_command) {
  const std::string command = shell_command + " 2>&1";
  CliRun run;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) run.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  run.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

inline CliRun Nsfg(const std::string& args) {
  return RunShell(std::string(NSFG_BINARY) + " " + args);
}

}  // namespace nsfg::testing
