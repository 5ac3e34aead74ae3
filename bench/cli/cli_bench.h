// `nsfg bench`: run a benchmark suite (bench/bench_runner.h).
#pragma once

#include <CLI/CLI.hpp>

namespace nsfg::cli {

void AddBenchCommand(CLI::App& app);

}  // namespace nsfg::cli
