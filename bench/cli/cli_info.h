#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg info FILE [--step K] [--json]`.
void AddInfoCommand(CLI::App& app);
}  // namespace nsfg::cli
