// Runs the nsfg program (NSFG_BINARY) and captures its exit status and
// merged output, for end-to-end tests.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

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

// Starts `nsfg args...` (NSFG_BINARY, no shell) as a child with stdout and
// stderr on /dev/null and returns its pid (-1 when fork fails), for tests
// that signal or kill a running program.
inline pid_t SpawnQuietNsfg(const std::vector<std::string>& args) {
  std::vector<std::string> argv_text{NSFG_BINARY};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open("/dev/null", O_WRONLY);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(NSFG_BINARY, argv.data());
    _exit(127);
  }
  return pid;
}

}  // namespace nsfg::testing
