#include "bench/solve_output.h"

#include <algorithm>
#include <filesystem>

#include "bench/parallel_tasks.h"
#include "problems/fg_io.h"
#include "problems/internal/format.h"
#include "results/context.h"
#include "results/npy.h"

namespace nsfg::cli {

nlohmann::json ResultStatistics(const SolverResult& r) {
  auto number = [](double v) -> nlohmann::json {
    if (std::isfinite(v)) return v;
    return nullptr;
  };
  return {
      {"status", ToString(r.status)},
      {"message", r.message},
      {"log_evidence", r.has_evidence ? number(r.log_evidence) : nullptr},
      {"log_evidence_error", r.has_evidence ? number(r.log_evidence_error) : nullptr},
      {"log_evidence_error_simulated",
       r.has_evidence ? number(r.log_evidence_error_simulated) : nullptr},
      {"information", number(r.information)},
      {"num_iterations", r.num_iterations},
      {"num_calls", r.num_calls},
      {"efficiency", number(r.efficiency)},
      {"wall_seconds", r.wall_seconds},
      {"likelihood_seconds", r.likelihood_seconds},
      {"dimension", r.samples.layout.dimension()},
      {"num_samples", r.samples.size()},
      {"num_weighted_points", r.weighted.size()},
      {"seed", r.seed},
  };
}

std::string SamplesCsv(const SampleSet& samples, int threads) {
  std::string out;
  const std::vector<std::string> names = samples.layout.ColumnNames();
  for (std::size_t j = 0; j < names.size(); ++j) out += (j ? "," : "") + names[j];
  out += '\n';
  // Rows in fixed chunks, formatted in parallel and joined in order: the
  // text does not depend on `threads` (formatting is ~5 % of a 54-D solve).
  constexpr int kRowsPerChunk = 4096;
  const int rows = samples.size();
  const int chunks = (rows + kRowsPerChunk - 1) / kRowsPerChunk;
  std::vector<std::string> text(chunks);
  ParallelTasks(chunks, threads, [&](int c) {
    std::string& t = text[c];
    for (int i = c * kRowsPerChunk; i < std::min(rows, (c + 1) * kRowsPerChunk); ++i) {
      for (int j = 0; j < samples.samples.cols(); ++j) {
        if (j) t += ',';
        t += internal::FormatDouble(samples.samples(i, j));
      }
      t += '\n';
    }
  });
  std::size_t size = out.size();
  for (const std::string& t : text) size += t.size();
  out.reserve(size);
  for (const std::string& t : text) out += t;
  return out;
}

void WriteSolveOutput(const std::string& dir, const SolverResult& result,
                      const nlohmann::json& problem, const nlohmann::json& options, bool write_csv,
                      int threads) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create the output directory: " + ec.message());
  if (write_csv) WriteFileAtomically(dir + "/samples.csv", SamplesCsv(result.samples, threads));
  WriteFileAtomically(dir + "/samples.npy", NpyBytes(result.samples.samples));
  nlohmann::json files = {{"samples_npy", "samples.npy"}};
  if (write_csv) files["samples_csv"] = "samples.csv";
  if (result.weighted.size() > 0) {
    const int d = result.weighted.layout.dimension();
    Eigen::MatrixXd w(result.weighted.size(), d + 3);
    w.leftCols(d) = result.weighted.samples;
    for (int i = 0; i < result.weighted.size(); ++i) {
      w(i, d) = result.weighted.log_weights[i];
      w(i, d + 1) = result.weighted_log_likelihood[i];
      w(i, d + 2) = result.weighted_log_volume[i];
    }
    WriteFileAtomically(dir + "/weighted.npy", NpyBytes(w));
    std::vector<std::string> columns = result.weighted.layout.ColumnNames();
    columns.insert(columns.end(), {"log_weight", "log_likelihood", "log_volume"});
    files["weighted_npy"] = "weighted.npy";
    files["weighted_columns"] = columns;
  } else {
    std::filesystem::remove(dir + "/weighted.npy", ec);
  }
  nlohmann::json j;
  j["context"] = ContextBlock();
  j["solver"] = result.solver;
  j["problem"] = problem;
  j["options"] = options;
  j["statistics"] = ResultStatistics(result);
  j["columns"] = result.samples.layout.ColumnNames();
  j["files"] = files;
  j["diagnostics"] = result.diagnostics;
  WriteFileAtomically(dir + "/result.json", j.dump(2) + "\n");
}

}  // namespace nsfg::cli
