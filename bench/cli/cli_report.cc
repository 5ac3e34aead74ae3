// `nsfg report`: the HTML report of a benchmark suite directory
// (results/report.h), with its figures drawn by bench/plots.h into
// OUT/figures.
#include "bench/cli/cli_report.h"

#include <filesystem>
#include <iostream>
#include <memory>

#include "bench/plots.h"
#include "problems/core.h"
#include "problems/fg_io.h"
#include "results/context.h"
#include "results/report.h"

namespace nsfg::cli {
namespace {

struct ReportCli {
  PlotOptions plots;
  std::string out;
  std::vector<int> size;
  bool no_figures = false;
};

int RunReport(ReportCli& cli) {
  if (!cli.size.empty()) {
    if (cli.size.size() != 2) throw std::invalid_argument("--size: expected WIDTH,HEIGHT");
    cli.plots.width = cli.size[0];
    cli.plots.height = cli.size[1];
  }
  const std::string out = cli.out.empty() ? cli.plots.suite_dir + "/report" : cli.out;
  // Read (and so validate) everything before drawing or writing anything.
  ReportInput input = ReadReportInput(cli.plots.suite_dir);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw InputError(out + ": cannot create the report directory: " + ec.message());
  if (!cli.no_figures) {
    cli.plots.out_dir = out + "/figures";
    for (const PlotFile& f : MakePlots(cli.plots))
      input.figures.push_back({"figures/" + f.png, f.caption, f.kind, f.problem_id, f.step});
  }
  input.report_context = ContextBlock();
  const std::string index = out + "/index.html";
  WriteFileAtomically(index, RenderReportHtml(input));
  std::cout << "wrote " << index << " (" << input.records.size() << " records, "
            << input.references.size() << " references, " << input.figures.size() << " figures)\n";
  return 0;
}

}  // namespace

void AddReportCommand(CLI::App& app) {
  auto cli = std::make_shared<ReportCli>();
  PlotOptions& o = cli->plots;
  CLI::App* report = app.add_subcommand(
      "report",
      "Write one offline HTML page of a benchmark suite directory: summary, per-class tables "
      "with each distance beside its noise floor, failed jobs, reference certificates, "
      "per-problem sections with figures, run context");
  report->add_option("dir", o.suite_dir, "Suite directory written by `nsfg bench --out`")
      ->required();
  report->add_option("--out", cli->out,
                     "Report folder: index.html and figures/ (default DIR/report)");
  report
      ->add_option("--size", cli->size, "WIDTH,HEIGHT of the figures in pixels (default 1200,800)")
      ->delimiter(',')
      ->expected(2);
  report->add_option("--max-points", o.max_points, "Samples drawn per solver panel (default 2000)");
  report->add_option("--max-sample-plots", o.max_sample_plots,
                     "At most this many posterior-sample plots (default 40)");
  report->add_option("--max-steps", o.max_steps,
                     "Sample plots per problem solved at several steps (default 6)");
  report
      ->add_option("--corner-variables", o.corner_variables,
                   "Variables of the corner plots, e.g. L0,X3 (default: the two with the widest "
                   "reference posterior)")
      ->delimiter(',');
  report->add_option("--anchors", o.anchors_file,
                     "JSON file of anchor lines for the runtime plot (see `nsfg plot --help`)");
  report->add_option("--seed", o.seed, "Seed of the sample thinning (default 0)");
  report->add_option("--gnuplot", o.gnuplot, "The gnuplot program (default: gnuplot on PATH)");
  report->add_flag("--no-figures", cli->no_figures, "Tables only: do not draw figures");
  report->callback([cli]() {
    const int code = RunReport(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
