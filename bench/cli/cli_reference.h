#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg reference FILE [--step K | --all-steps] --out DIR [--runs R]
// [--threads T] [--time-limit S] ...` (bench/reference.h).
void AddReferenceCommand(CLI::App& app);
}  // namespace nsfg::cli
