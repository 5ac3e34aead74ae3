// `nsfg export`: a problem (or one time step of it) in the .fg, g2o, TORO
// or JSON form, for other programs (bench/problem_export.h,
// docs/FORMATS.md §7).
#include "bench/cli/cli_export.h"

#include <iostream>
#include <memory>
#include <stdexcept>

#include "bench/cli/cli_common.h"
#include "bench/problem_export.h"
#include "problems/steps.h"

namespace nsfg::cli {
namespace {

struct ExportCli {
  std::string path;
  int step = -1;
  std::string format;
  std::string out;
  bool initial = false;
  std::uint64_t seed = 0;
};

int RunExport(const ExportCli& cli) {
  ExportFormat format;
  try {
    format = ParseExportFormat(cli.format);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--format: ") + e.what());
  }
  const Problem problem = ReadProblemFile(cli.path);
  Problem out = problem;
  if (cli.step >= 0) {
    const StepPlan plan = PlanSteps(problem.graph);
    if (cli.step >= plan.num_steps())
      throw InputError(cli.path + ": --step " + std::to_string(cli.step) +
                       " is out of range: the file has " + std::to_string(plan.num_steps()) +
                       " step(s), 0.." + std::to_string(plan.num_steps() - 1));
    out.graph = StepGraph(problem.graph, plan, cli.step);
  }
  if (cli.initial) {
    // As an external estimator of a suite gets it: no truth, and no
    // generator metadata (its seed would regenerate the truth).
    out.ground_truth = InitialValues(out.graph, cli.seed);
    out.metadata = nlohmann::json::object();
  }
  try {
    WriteProblemExport(out, format, cli.initial ? ExportValues::kInitial : ExportValues::kTruth,
                       cli.step, cli.out);
  } catch (const InputError& e) {
    throw InputError(cli.path + ": cannot export to " + ExportFormatName(format) + ": " + e.what());
  }
  std::cerr << "wrote " << cli.out << " (" << ExportFormatName(format) << ", "
            << out.graph.num_variables() << " variables, " << out.graph.num_factors()
            << " factors, " << (cli.initial ? "initial values" : "ground-truth values") << ")\n";
  return 0;
}

}  // namespace

void AddExportCommand(CLI::App& app) {
  auto cli = std::make_shared<ExportCli>();
  CLI::App* e = app.add_subcommand(
      "export", "Write a problem (or one time step) as .fg, g2o, TORO or JSON for other programs");
  e->add_option("file", cli->path, "Problem file (.fg, g2o, TORO; recognised by content)")
      ->required();
  e->add_option("--step", cli->step, "Export the graph of time step K (0-based)")
      ->check(CLI::NonNegativeNumber);
  e->add_option("--format", cli->format, "fg, g2o, toro or json (docs/FORMATS.md §7)")->required();
  e->add_option("--out", cli->out, "Output file (written atomically)")->required();
  e->add_flag("--initial", cli->initial,
              "Write the dead-reckoning initial values instead of the ground truth (what an "
              "external estimator of a suite gets)");
  e->add_option("--seed", cli->seed,
                "Seed of --initial (a new landmark's point on its first range circle)")
      ->capture_default_str();
  e->callback([cli]() {
    const int code = RunExport(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
