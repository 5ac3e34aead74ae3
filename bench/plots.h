// PNG plots of a benchmark suite directory (`nsfg plot DIR`), drawn by
// gnuplot (Debian package gnuplot-nox, terminal pngcairo).
//
// For every plot, MakePlots writes the data files (*.dat) and one gnuplot
// script (*.gp) into the output folder, runs `gnuplot NAME.gp` there (the
// script writes NAME.png.tmp, renamed to NAME.png once gnuplot succeeded) and
// lists the PNG with a caption in index.md. The scripts are kept, so a plot
// can be restyled and re-run by hand. Plots (all of size width x height):
//  * samples_<problem>_s<step>.png: the paper's Fig. 3-5. One panel per
//    solver (its lowest ok repetition): equal-weight posterior samples of
//    every variable's x, y (at most max_points per panel, a seeded random
//    subset), over the ground-truth poses (arrows) and landmarks (triangles),
//    odometry (black), loop closures (blue), range measurements (red) and
//    ambiguous associations (red dashed, one line per candidate landmark),
//    drawn between ground-truth positions. Made for the first problem of
//    every class and for every problem solved at several steps (at most
//    max_steps evenly spaced steps of a problem, always its last), at most
//    max_sample_plots in all.
//  * runtime_vs_dimension.png: mean solve time (log scale) against the
//    dimension over a shaded 95 % CI, one series per solver, over all
//    classes; and
//    runtime_vs_dimension_<class>.png for a class solved at several
//    dimensions (Plaza1 steps; the paper's Fig. 11b), one series per solver
//    and parameter set.
//  * bars.png: per problem group (at its last step) and solver, mean RMSE
//    and mean solve time (log scale) with 95 % CI error bars (Fig. 6).
//  * nsrun_<job_id>.png: a nested-sampling run from its weighted.npy: log L
//    against log X, and the posterior mass (importance weight / max and
//    cumulative) against log X; one per problem, for the job other jobs were
//    scored against (metrics.reference.job_id) at the problem's last step,
//    else its first nested-sampling job.
// Runtime is statistics.solve_seconds, or wall_seconds where that is null.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nsfg {

struct PlotOptions {
  std::string suite_dir;    // the `nsfg bench --out` directory
  std::string out_dir;      // default suite_dir/plots
  int width = 1200;         // pixels of every PNG
  int height = 800;
  int max_points = 2000;    // samples drawn per panel
  int max_sample_plots = 40;
  int max_steps = 6;        // sample plots per problem
  std::uint64_t seed = 0;   // of the sample thinning
  std::string gnuplot;      // the program; default: `gnuplot` found on PATH

  void Validate() const;    // throws std::invalid_argument naming the field
};

struct PlotFile {
  std::string png;      // file name inside out_dir
  std::string caption;  // one line
};

// Throws InputError for an unreadable suite directory (see ReadBenchRecords),
// gnuplot missing (naming `apt-get install gnuplot-nox`), a job directory or
// problem file that cannot be read, and gnuplot failing (with its stderr).
std::vector<PlotFile> MakePlots(const PlotOptions& options);

// The full path of `program` on PATH, or "" (a name with '/' is checked as is).
std::string FindProgram(const std::string& program);

}  // namespace nsfg
