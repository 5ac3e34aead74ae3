#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg plot DIR [--out DIR/plots] [--size W,H] ...`.
void AddPlotCommand(CLI::App& app);
}  // namespace nsfg::cli
