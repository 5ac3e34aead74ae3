// Shared pieces of the `nsfg` command line: the exit statuses.
#pragma once

#include <string>

#include "problems/problem_file.h"

namespace nsfg::cli {

// Exit statuses of the verbs (bench/cli/nsfg_main.cc lists them all).
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitSolverFailed = 3;
// A nested-sampling run stopped by --max-calls, --max-iterations or
// --time-limit before its stopping rule (`nsfg solve`, `nsfg reference`).
inline constexpr int kExitUnconverged = 4;
// `nsfg reference` ran but its certificate failed (the failing checks are
// on stderr and in certificate.json).
inline constexpr int kExitNotCertified = 5;

// Problems are read with ReadProblemFile (problems/problem_file.h).

}  // namespace nsfg::cli
