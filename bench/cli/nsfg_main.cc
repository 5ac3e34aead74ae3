// The `nsfg` command: one program, one verb per task.
//
// Exit status: 0 success; 2 bad input (a malformed file, an impossible
// option), with one line on stderr naming the file, line and field; 3 the
// solver failed (`nsfg solve`, `nsfg reference`); 4 a nested-sampling run
// stopped by a budget (--max-calls, --max-iterations, --time-limit) before
// it converged (`nsfg solve`, `nsfg reference`); 5 a reference that ran but
// is not certified (`nsfg reference`); 130 interrupted (`nsfg bench`); 1 an
// internal error (a bug: please report it).
#include <CLI/CLI.hpp>
#include <iostream>

#include "bench/cli/cli_bench.h"
#include "bench/cli/cli_eval.h"
#include "bench/cli/cli_evidence.h"
#include "bench/cli/cli_export.h"
#include "bench/cli/cli_generate.h"
#include "bench/cli/cli_info.h"
#include "bench/cli/cli_plot.h"
#include "bench/cli/cli_reference.h"
#include "bench/cli/cli_report.h"
#include "bench/cli/cli_solve.h"
#include "bench/cli/cli_table.h"
#include "nsfg/build_info.h"
#include "problems/core.h"

int main(int argc, char** argv) {
  CLI::App app{
      "nsfg: reference posteriors for SLAM factor graphs by nested sampling (NSFG), "
      "and a harness to benchmark other estimators against them."};
  app.require_subcommand(0, 1);
  // The version is CMake's project(VERSION) (the generated build_info.h).
  app.set_version_flag("--version", std::string("nsfg ") + nsfg::build_info::kVersion);
  nsfg::cli::AddInfoCommand(app);
  nsfg::cli::AddGenerateCommand(app);
  nsfg::cli::AddSolveCommand(app);
  nsfg::cli::AddReferenceCommand(app);
  nsfg::cli::AddEvalCommand(app);
  nsfg::cli::AddEvidenceCommand(app);
  nsfg::cli::AddExportCommand(app);
  nsfg::cli::AddBenchCommand(app);
  nsfg::cli::AddTableCommand(app);
  nsfg::cli::AddPlotCommand(app);
  nsfg::cli::AddReportCommand(app);
  try {
    app.parse(argc, argv);
    if (app.get_subcommands().empty()) {
      std::cout << app.help();
      return 0;
    }
  } catch (const CLI::RuntimeError& e) {
    // A verb's own exit status (e.g. 3: the sampler failed; 130: interrupted).
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const nsfg::InputError& e) {
    std::cerr << "nsfg: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "nsfg: " << e.what() << "\n";
    return 2;
  } catch (const std::out_of_range& e) {
    std::cerr << "nsfg: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "nsfg: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
