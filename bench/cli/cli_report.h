#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `nsfg report DIR [--out DIR/report] ...` (results/report.h).
void AddReportCommand(CLI::App& app);
}  // namespace nsfg::cli
