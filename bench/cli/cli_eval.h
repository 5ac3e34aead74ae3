#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg eval --problem FILE [--step K] --reference REF --candidate CAND [--json]`.
void AddEvalCommand(CLI::App& app);
}  // namespace nsfg::cli
