#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg solve FILE --solver ... --out DIR`.
void AddSolveCommand(CLI::App& app);
}  // namespace nsfg::cli
