// PNG plots of a benchmark suite directory (`nsfg plot DIR`), drawn by
// gnuplot (Debian package gnuplot-nox, terminal pngcairo).
//
// For every plot, MakePlots writes the data files (*.dat) and one gnuplot
// script (*.gp) into the output folder, runs `gnuplot NAME.gp` there (the
// script writes NAME.png.tmp, renamed to NAME.png once gnuplot succeeded) and
// lists the PNG with a caption in index.md. The scripts are kept, so a plot
// can be restyled and re-run by hand. Files of the kinds below that this run
// did not write (plots of an older run) are removed from the folder, so it
// holds exactly the plots of index.md. Every plot is deterministic: the same
// records, samples and options give the same data files and scripts. Plots
// (width x height pixels; a sample plot trims its height to its panels):
//  * samples_<problem>_s<step>.png: the paper's Fig. 3-5. One panel per
//    solver (its lowest ok repetition): equal-weight posterior samples of
//    every variable's x, y (at most max_points per panel, a seeded random
//    subset), over the ground-truth poses (arrows) and landmarks (diamonds),
//    odometry (black), loop closures (blue), range measurements as circles
//    of the measured radius around the ground truth of the observing
//    variable (red; arcs of +-40 degrees around the observed variable's
//    direction when a step has more than 12 ranges) and ambiguous
//    associations (purple dashed circle around the observer, dotted lines to
//    every candidate landmark). All panels of a plot share one x and y range
//    (the truth and the central 99 % of every panel's samples) and equal
//    aspect, with tick steps chosen for the panel width. Made for the first
//    problem of every class and for every problem solved at several steps
//    (at most max_steps evenly spaced steps of a problem, always its last),
//    at most max_sample_plots in all.
//  * corner_<problem>_s<step>.png (same steps as the sample plots, when the
//    step's reference has samples): the paper's sensor-network figure, a
//    corner plot of the x, y coordinates of `corner_variables` (default: the
//    two position variables with the widest reference posterior):
//    1-D histograms of the reference with Gaussian KDEs of the reference
//    and of every solver on the diagonal, and below it the reference's
//    samples with the 50 % and 90 % highest-density contours of the
//    reference's and every solver's 2-D KDE.
//  * association_<problem>_s<step>.png (steps with data-association
//    factors): per factor and hypothesis the posterior weight of the
//    hypothesis under the reference and under every solver's samples
//    (bench/sample_metrics.h AssociationWeightsOfRows), as grouped bars.
//  * runtime_vs_dimension.png: mean solve time (log scale) against the
//    dimension over a shaded 95 % CI, one series per solver, over all
//    classes, plus optional anchor lines (anchors_file, below); and
//    runtime_vs_dimension_<class>.png for a class solved at several
//    dimensions (Plaza1 steps; the paper's Fig. 11b), one series per solver
//    and parameter set.
//  * bars.png: per problem group (at its last step) and solver, mean RMSE
//    and mean solve time (log scale) with 95 % CI error bars (Fig. 6).
//  * nsrun_<job_id>.png: a nested-sampling run from its weighted.npy, one
//    per problem, for the job other jobs were scored against
//    (metrics.reference.job_id) at the problem's last step, else its first
//    nested-sampling job: log L against log X, the importance weights and
//    the cumulative posterior mass, and the evidence accumulated so far
//    (log Z_i = log Z + log of the cumulative mass) with the final log Z and
//    its error; the log X axis runs in the run's direction and is clipped
//    to the informative part (from where the cumulative posterior mass
//    reaches 1e-4, with a margin), the log L axis to the values there.
// Runtime is statistics.solve_seconds, or wall_seconds where that is null.
//
// Anchor lines (anchors_file): measured times of another implementation,
//   {"anchors": [{"label": "authors' Python NSFG", "class": "range-only",
//                 "points": [[14, 35.0], [30, 210.0]]}, ...]}
// `points` are [dimension, seconds] pairs (seconds > 0); `class` is
// optional: given, the line goes on that class's plot (and the all-classes
// plot), else on the all-classes plot only. Drawn dashed in grey shades
// with open markers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nsfg {

struct PlotOptions {
  std::string suite_dir;  // the `nsfg bench --out` directory
  std::string out_dir;    // default suite_dir/plots
  int width = 1200;       // pixels of every PNG (sample plots: at most `height` tall)
  int height = 800;
  int max_points = 2000;  // samples drawn per panel
  int max_sample_plots = 40;
  int max_steps = 6;       // sample plots per problem
  std::uint64_t seed = 0;  // of the sample thinning
  // Variables of the corner plots (x, y of each; at most 3); empty: the two
  // position variables with the largest reference spread.
  std::vector<std::string> corner_variables;
  std::string anchors_file;  // optional runtime anchor lines (see above)
  std::string gnuplot;       // the program; default: `gnuplot` found on PATH

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct PlotFile {
  std::string png;         // file name inside out_dir
  std::string caption;     // one line
  std::string kind;        // samples, corner, association, runtime, bars, nsrun
  std::string problem_id;  // the problem it shows ("" for suite-wide plots)
  int step = -1;           // its step (-1: whole graph, or suite-wide)
};

// Throws InputError for an unreadable suite directory (see ReadBenchRecords),
// an anchors file that cannot be read (naming the file and field),
// gnuplot missing (naming `apt-get install gnuplot-nox`), a job directory or
// problem file that cannot be read, and gnuplot failing (with its stderr).
std::vector<PlotFile> MakePlots(const PlotOptions& options);

// The full path of `program` on PATH, or "" (a name with '/' is checked as is).
std::string FindProgram(const std::string& program);

}  // namespace nsfg
