#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg export FILE [--step K] --format fg|g2o|toro|json --out PATH
// [--initial [--seed S]]` (bench/problem_export.h).
void AddExportCommand(CLI::App& app);
}  // namespace nsfg::cli
