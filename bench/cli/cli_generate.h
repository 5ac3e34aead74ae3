// `nsfg generate <kind> --seed S --out FILE [options]`: writes a generated
// problem (problems/generators.h, problems/plaza1.h) as an .fg file.
#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {
// Registers `generate` with one subcommand per kind: pose-graph, range-only,
// multi-robot-range, sensor-network, ambiguous-range, plaza1. Bad options
// throw std::invalid_argument and unreadable raw data nsfg::InputError (the
// caller prints them and exits 2). On success prints one line
// "wrote FILE (<D>-D, <n> variables, <m> factors)".
void AddGenerateCommand(CLI::App& app);
}  // namespace nsfg::cli
