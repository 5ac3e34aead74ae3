// `nsfg plot`: PNG plots of a benchmark suite directory (bench/plots.h).
#include "bench/cli/cli_plot.h"

#include <iostream>
#include <memory>

#include "bench/plots.h"

namespace nsfg::cli {
namespace {

struct PlotCli {
  PlotOptions options;
  std::vector<int> size;
};

int RunPlot(PlotCli& cli) {
  if (!cli.size.empty()) {
    if (cli.size.size() != 2) throw std::invalid_argument("--size: expected WIDTH,HEIGHT");
    cli.options.width = cli.size[0];
    cli.options.height = cli.size[1];
  }
  const std::vector<PlotFile> files = MakePlots(cli.options);
  const std::string dir =
      cli.options.out_dir.empty() ? cli.options.suite_dir + "/plots" : cli.options.out_dir;
  for (const PlotFile& f : files) std::cout << "wrote " << dir << "/" << f.png << "\n";
  std::cout << "wrote " << dir << "/index.md (" << files.size() << " plots)\n";
  return 0;
}

}  // namespace

void AddPlotCommand(CLI::App& app) {
  auto cli = std::make_shared<PlotCli>();
  PlotOptions& o = cli->options;
  CLI::App* plot = app.add_subcommand(
      "plot",
      "Draw PNG plots of a benchmark suite directory with gnuplot: posterior samples over the "
      "ground truth, corner plots, association weights, runtime vs dimension, RMSE/runtime "
      "bars, nested-sampling runs");
  plot->add_option("dir", o.suite_dir, "Suite directory written by `nsfg bench --out`")->required();
  plot->add_option("--out", o.out_dir,
                   "Folder for the PNGs, scripts, data and index.md "
                   "(default DIR/plots)");
  plot->add_option("--size", cli->size, "WIDTH,HEIGHT of every PNG in pixels (default 1200,800)")
      ->delimiter(',')
      ->expected(2);
  plot->add_option("--max-points", o.max_points,
                   "Samples drawn per solver panel (a seeded random subset; default 2000)");
  plot->add_option("--max-sample-plots", o.max_sample_plots,
                   "At most this many posterior-sample plots (default 40)");
  plot->add_option("--max-steps", o.max_steps,
                   "Sample plots per problem solved at several steps (default 6, evenly spaced)");
  plot->add_option("--corner-variables", o.corner_variables,
                   "Variables of the corner plots, e.g. L0,X3 (default: the two with the widest "
                   "reference posterior)")
      ->delimiter(',');
  plot->add_option("--anchors", o.anchors_file,
                   "JSON file of anchor lines for runtime_vs_dimension.png: {\"anchors\": "
                   "[{\"label\": ..., \"class\": ... (optional), \"points\": [[dimension, "
                   "seconds], ...]}]}");
  plot->add_option("--seed", o.seed, "Seed of the sample thinning (default 0)");
  plot->add_option("--gnuplot", o.gnuplot, "The gnuplot program (default: gnuplot on PATH)");
  plot->callback([cli]() {
    const int code = RunPlot(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
