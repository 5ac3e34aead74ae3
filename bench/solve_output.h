// Writes a solve's output directory:
//   result.json   context block, problem, options, statistics, diagnostics
//   samples.csv   equal-weight samples, header "X0.x X0.y X0.theta L0.x ..."
//                 (not written by `nsfg bench` jobs)
//   samples.npy   the same matrix (float64, rows = samples)
//   weighted.npy  weighted points (nested sampling only): the coordinates
//                 followed by log_weight, log_likelihood, log_volume columns
// Every file is written to a temporary name and renamed into place, and
// result.json last, so an interrupted write never replaces a good result.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "solvers/solver.h"

namespace nsfg::cli {

// The statistics block of a result (the keys every consumer reads).
nlohmann::json ResultStatistics(const SolverResult& result);

// `write_csv` false skips samples.csv (the suite runner: samples.npy holds
// the same numbers at a third of the size); `threads` format it.
void WriteSolveOutput(const std::string& dir, const SolverResult& result,
                      const nlohmann::json& problem, const nlohmann::json& options,
                      bool write_csv = true, int threads = 1);

// Equal-weight samples as CSV with a header line of column names, formatted
// on `threads` threads (the text does not depend on them).
std::string SamplesCsv(const SampleSet& samples, int threads = 1);

}  // namespace nsfg::cli
