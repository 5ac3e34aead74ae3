#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg table DIR... [--format md|csv|latex|all] [--out PATH]`.
void AddTableCommand(CLI::App& app);
}  // namespace nsfg::cli
