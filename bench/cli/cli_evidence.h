#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg evidence --problem FILE [--step K] --samples PATH
// [--proposal normal|student-t] [--dof 5] [--seed S] [--json] [--out FILE]`:
// the bridge-sampling log Z (solvers/bridge_sampling.h) of the problem's step
// from posterior samples read as `nsfg eval` reads a candidate, beside the
// solver's own log Z when PATH is an `nsfg solve` result directory.
// Exit status 0, 2 bad input, 3 bridge sampling failed or did not converge.
void AddEvidenceCommand(CLI::App& app);
}  // namespace nsfg::cli
