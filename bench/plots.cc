#include "bench/plots.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "bench/cli_common.h"
#include "problems/core.h"
#include "problems/fg_io.h"
#include "problems/internal/format.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "results/npy.h"
#include "results/table.h"

namespace nsfg {

void PlotOptions::Validate() const {
  if (suite_dir.empty()) throw std::invalid_argument("suite directory: must not be empty");
  if (width < 100 || width > 10000 || height < 100 || height > 10000)
    throw std::invalid_argument("--size: width and height must be in [100, 10000] pixels");
  if (max_points < 1) throw std::invalid_argument("--max-points: must be at least 1");
  if (max_sample_plots < 0) throw std::invalid_argument("--max-sample-plots: must be >= 0");
  if (max_steps < 1) throw std::invalid_argument("--max-steps: must be at least 1");
}

std::string FindProgram(const std::string& program) {
  namespace fs = std::filesystem;
  auto executable = [](const std::string& p) {
    return fs::is_regular_file(p) && access(p.c_str(), X_OK) == 0;
  };
  if (program.find('/') != std::string::npos) return executable(program) ? program : "";
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const std::string candidate = dir + "/" + program;
    if (executable(candidate)) return candidate;
  }
  return "";
}

namespace {

namespace fs = std::filesystem;

std::string N(double v) { return internal::FormatDouble(v); }

// A gnuplot single-quoted string (no escapes; a quote is doubled).
std::string Q(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + "'";
}

// Ids are [A-Za-z0-9._-] by RECORDS.md; anything else becomes '_'.
std::string SafeName(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  return out;
}

std::string StepName(int step) { return step < 0 ? "all" : std::to_string(step); }

// Distinct colours (Okabe-Ito, then Tableau), cycled.
const char* Colour(int i) {
  static const char* colours[] = {"#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9",
                                  "#D55E00", "#F0E442", "#000000", "#8C564B", "#7F7F7F",
                                  "#BCBD22", "#17BECF"};
  return colours[i % 12];
}

// With alpha (ARGB, pngcairo): samples are drawn semi-transparent.
std::string Translucent(int i) { return std::string("#60") + (Colour(i) + 1); }

struct Runner {
  std::string gnuplot;
  std::string dir;
  std::vector<PlotFile> files;

  // Writes NAME.gp and runs it; the script writes NAME.png.tmp.
  void Run(const std::string& name, const std::string& body, const std::string& caption) {
    const std::string script = name + ".gp";
    WriteFileAtomically(dir + "/" + script, body);
    int pipe_fd[2];
    if (pipe(pipe_fd) != 0) throw InputError(dir + ": cannot create a pipe for gnuplot");
    const pid_t pid = fork();
    if (pid < 0) throw InputError(dir + ": cannot start gnuplot (fork failed)");
    if (pid == 0) {
      close(pipe_fd[0]);
      dup2(pipe_fd[1], 1);
      dup2(pipe_fd[1], 2);
      if (chdir(dir.c_str()) != 0) _exit(126);
      execl(gnuplot.c_str(), gnuplot.c_str(), script.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    close(pipe_fd[1]);
    std::string output;
    char buffer[4096];
    ssize_t n;
    while ((n = read(pipe_fd[0], buffer, sizeof(buffer))) > 0) output.append(buffer, n);
    close(pipe_fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    const std::string tmp = dir + "/" + name + ".png.tmp";
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (code != 0 || !fs::is_regular_file(tmp) || fs::file_size(tmp) == 0) {
      std::error_code ec;
      fs::remove(tmp, ec);
      while (!output.empty() && output.back() == '\n') output.pop_back();
      throw InputError(dir + "/" + script + ": gnuplot (" + gnuplot + ") failed with exit status " +
                       std::to_string(code) + (output.empty() ? "" : ": " + output));
    }
    fs::rename(tmp, dir + "/" + name + ".png");
    files.push_back({name + ".png", caption});
  }
};

std::string Header(const PlotOptions& o, const std::string& name) {
  std::ostringstream s;
  s << "# Written by `nsfg plot`; run `gnuplot " << name << ".gp` in this folder to redraw.\n"
    << "set terminal pngcairo size " << o.width << "," << o.height
    << " noenhanced font 'sans,10'\n"
    << "set output " << Q(name + ".png.tmp") << "\n"
    << "set datafile missing 'NaN'\n";
  return s.str();
}

std::string JobDir(const BenchRecord& r) {
  return r.suite_dir + "/" + (r.job_dir.empty() ? "jobs/" + r.job_id : r.job_dir);
}

double Runtime(const BenchRecord& r) {
  auto it = r.values.find("solve_seconds");
  if (it == r.values.end()) it = r.values.find("wall_seconds");
  return it == r.values.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
}

// Solver labels in the suite's order (records are sorted by job_index).
std::vector<std::string> SolverOrder(const std::vector<BenchRecord>& records) {
  std::vector<std::string> order;
  for (const BenchRecord& r : records)
    if (std::find(order.begin(), order.end(), r.solver) == order.end()) order.push_back(r.solver);
  return order;
}

// ---------------------------------------------------------------------------
// (a) Posterior samples over the ground truth.

struct ProblemCache {
  std::map<std::string, Problem> problems;
  const Problem& Get(const BenchRecord& r) {
    auto it = problems.find(r.problem_id);
    if (it != problems.end()) return it->second;
    const std::string path =
        r.suite_dir + "/" + (r.problem_file.empty() ? "problems/" + r.problem_id + ".fg"
                                                    : r.problem_file);
    return problems.emplace(r.problem_id, cli::LoadProblem(path)).first->second;
  }
};

struct Segment {
  Eigen::Vector2d a, b;
};

// Factor lines between ground-truth positions, by category.
enum EdgeKind { kOdometry, kLoop, kRange, kAmbiguous, kOther, kNumEdgeKinds };
const char* kEdgeStyle[kNumEdgeKinds] = {
    "lc rgb 'black' lw 1.5", "lc rgb '#1F4FD0' lw 1.2", "lc rgb '#D62728' lw 1",
    "lc rgb '#D62728' lw 1 dt 2", "lc rgb '#999999' lw 1"};
const char* kEdgeTitle[kNumEdgeKinds] = {"odometry", "loop closure", "range", "ambiguous range",
                                         "other factor"};

std::string SamplePlot(const PlotOptions& o, const std::string& name, const FactorGraph& graph,
                       const Values& truth, const std::vector<const BenchRecord*>& jobs,
                       int plot_index, Runner& runner, std::string* caption_detail) {
  // Variables with a position, their ground truth, and the pose order.
  std::vector<const Variable*> vars;
  std::map<Key, int> pose_order;
  for (const Variable& v : graph.variables()) {
    if (v.space != Space::kSE2 && v.space != Space::kR2) continue;
    if (v.kind == VariableKind::kPose) pose_order[v.key] = static_cast<int>(pose_order.size());
    vars.push_back(&v);
  }
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  auto extend = [&](double x, double y) {
    lo = lo.cwiseMin(Eigen::Vector2d(x, y));
    hi = hi.cwiseMax(Eigen::Vector2d(x, y));
  };
  for (const Variable* v : vars)
    if (truth.Has(v->key)) extend(truth.At(v->key)[0], truth.At(v->key)[1]);
  const Eigen::Vector2d truth_lo = lo, truth_hi = hi;
  const bool have_truth = std::isfinite(lo[0]);
  const double extent = have_truth ? std::max((hi - lo).maxCoeff(), 1e-3) : 1.0;

  // Truth and factor lines.
  std::ostringstream poses, landmarks;
  for (const Variable* v : vars) {
    if (!truth.Has(v->key)) continue;
    const Eigen::VectorXd& t = truth.At(v->key);
    if (v->space == Space::kSE2)
      poses << N(t[0]) << " " << N(t[1]) << " " << N(0.06 * extent * std::cos(t[2])) << " "
            << N(0.06 * extent * std::sin(t[2])) << " \"" << v->key << "\"\n";
    else
      landmarks << N(t[0]) << " " << N(t[1]) << " \"" << v->key << "\"\n";
  }
  std::vector<Segment> edges[kNumEdgeKinds];
  auto position = [&](const Key& k, Eigen::Vector2d* p) {
    if (!truth.Has(k) || !graph.HasVariable(k)) return false;
    const Space s = graph.variable(k).space;
    if (s != Space::kSE2 && s != Space::kR2) return false;
    *p = Eigen::Vector2d(truth.At(k)[0], truth.At(k)[1]);
    return true;
  };
  for (const FactorPtr& f : graph.factors()) {
    const std::vector<Key>& keys = f->keys();
    if (keys.size() < 2) continue;
    const std::string type = f->TypeName();
    Eigen::Vector2d a, b;
    if (type == "AmbiguousDataAssociationFactor") {
      for (std::size_t i = 1; i < keys.size(); ++i)
        if (position(keys[0], &a) && position(keys[i], &b)) edges[kAmbiguous].push_back({a, b});
      continue;
    }
    if (keys.size() != 2 || !position(keys[0], &a) || !position(keys[1], &b)) continue;
    EdgeKind kind = kOther;
    const bool poses_both = pose_order.count(keys[0]) && pose_order.count(keys[1]);
    if (type.find("Range") != std::string::npos) kind = kRange;
    else if (poses_both && type.find("Relative") != std::string::npos)
      kind = std::abs(pose_order[keys[0]] - pose_order[keys[1]]) == 1 ? kOdometry : kLoop;
    edges[kind].push_back({a, b});
  }
  const std::string truth_poses = name + "_truth_poses.dat";
  const std::string truth_landmarks = name + "_truth_landmarks.dat";
  const std::string edges_file = name + "_edges.dat";
  WriteFileAtomically(runner.dir + "/" + truth_poses, poses.str());
  WriteFileAtomically(runner.dir + "/" + truth_landmarks, landmarks.str());
  std::ostringstream edge_text;
  std::vector<int> edge_index(kNumEdgeKinds, -1);
  int blocks = 0;
  for (int k = 0; k < kNumEdgeKinds; ++k) {
    if (edges[k].empty()) continue;
    if (blocks > 0) edge_text << "\n\n";
    edge_index[k] = blocks++;
    for (const Segment& s : edges[k])
      edge_text << N(s.a[0]) << " " << N(s.a[1]) << "\n" << N(s.b[0]) << " " << N(s.b[1]) << "\n\n";
  }
  WriteFileAtomically(runner.dir + "/" + edges_file, edge_text.str());

  const int panels = static_cast<int>(jobs.size());
  const int cols = panels <= 3 ? panels : (panels == 4 ? 2 : 3);
  const int rows = (panels + cols - 1) / cols;
  std::ostringstream gp;
  gp << Header(o, name) << "set multiplot layout " << rows << "," << cols << " title "
     << Q("posterior samples: " + *caption_detail) << "\n"
     << "set size ratio -1\nset grid lc rgb '#DDDDDD'\n";
  const bool key = vars.size() <= 12;  // else the legend would crowd the panels
  std::string shown;
  for (int p = 0; p < panels; ++p) {
    const BenchRecord& r = *jobs[p];
    const std::string dir = JobDir(r);
    const Eigen::MatrixXd samples = ReadNpy(dir + "/samples.npy");
    std::vector<std::string> columns;
    {
      std::ifstream in(dir + "/result.json");
      if (!in) throw InputError(dir + "/result.json: cannot open");
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(in);
      } catch (const nlohmann::json::parse_error& e) {
        throw InputError(dir + "/result.json: not valid JSON: " + e.what());
      }
      if (!j.contains("columns") || !j["columns"].is_array())
        throw InputError(dir + "/result.json: missing field columns");
      for (const auto& c : j["columns"]) columns.push_back(c.get<std::string>());
    }
    if (static_cast<int>(columns.size()) != samples.cols())
      throw InputError(dir + "/samples.npy: " + std::to_string(samples.cols()) +
                       " columns, but result.json names " + std::to_string(columns.size()));
    auto column = [&](const std::string& c) {
      const auto it = std::find(columns.begin(), columns.end(), c);
      return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
    };
    // A seeded random subset of the rows, in row order.
    const int n = static_cast<int>(samples.rows());
    std::vector<int> rows_kept(n);
    for (int i = 0; i < n; ++i) rows_kept[i] = i;
    const int k = std::min(n, o.max_points);
    Rng rng(o.seed, static_cast<std::uint64_t>(plot_index) * 1024 + p);
    for (int i = 0; i < k; ++i)
      std::swap(rows_kept[i], rows_kept[i + static_cast<int>(rng.UniformInt(n - i))]);
    rows_kept.resize(k);
    std::sort(rows_kept.begin(), rows_kept.end());

    const std::string file = name + "_" + SafeName(r.solver) + ".dat";
    std::ostringstream data;
    std::vector<std::pair<int, const Variable*>> blocks_kept;  // (block, variable index)
    std::vector<double> xs, ys;
    int block = 0;
    for (std::size_t vi = 0; vi < vars.size(); ++vi) {
      const int cx = column(vars[vi]->key + ".x"), cy = column(vars[vi]->key + ".y");
      if (cx < 0 || cy < 0) continue;
      if (block > 0) data << "\n\n";
      data << "# " << vars[vi]->key << "\n";
      for (int i : rows_kept) {
        data << N(samples(i, cx)) << " " << N(samples(i, cy)) << "\n";
        xs.push_back(samples(i, cx));
        ys.push_back(samples(i, cy));
      }
      blocks_kept.push_back({static_cast<int>(vi), vars[vi]});
      ++block;
    }
    WriteFileAtomically(runner.dir + "/" + file, data.str());

    // Range: the truth and the central 99 % of the samples (a few far
    // outliers would otherwise shrink everything to a dot), padded 5 %.
    Eigen::Vector2d plo = truth_lo, phi = truth_hi;
    if (!xs.empty()) {
      auto quantile = [](std::vector<double> v, double q) {
        const std::size_t i = static_cast<std::size_t>(q * (v.size() - 1));
        std::nth_element(v.begin(), v.begin() + i, v.end());
        return v[i];
      };
      const Eigen::Vector2d slo(quantile(xs, 0.005), quantile(ys, 0.005));
      const Eigen::Vector2d shi(quantile(xs, 0.995), quantile(ys, 0.995));
      plo = have_truth ? plo.cwiseMin(slo) : slo;
      phi = have_truth ? phi.cwiseMax(shi) : shi;
    }
    const Eigen::Vector2d pad = ((phi - plo) * 0.05).cwiseMax(Eigen::Vector2d::Constant(0.08 * extent));
    // The same legend under every panel keeps the panels the same size.
    if (key)
      gp << "set key outside bottom center horizontal maxrows 3 samplen 1 font ',7'\n";
    else
      gp << "unset key\n";
    gp << "set title " << Q(r.solver + " (" + std::to_string(k) + " of " + std::to_string(n) +
                            " samples)")
       << "\nset xrange [" << N(plo[0] - pad[0]) << ":" << N(phi[0] + pad[0]) << "]\n"
       << "set yrange [" << N(plo[1] - pad[1]) << ":" << N(phi[1] + pad[1]) << "]\n"
       << "set xlabel 'x'\nset ylabel 'y'\nplot ";
    std::string sep;
    for (int e = 0; e < kNumEdgeKinds; ++e) {
      if (edge_index[e] < 0) continue;
      gp << sep << Q(edges_file) << " index " << edge_index[e] << " with lines " << kEdgeStyle[e]
         << " title " << Q(kEdgeTitle[e]);
      sep = ", \\\n     ";
    }
    for (std::size_t b = 0; b < blocks_kept.size(); ++b) {
      gp << sep << Q(file) << " index " << b << " with points pt 7 ps 0.35 lc rgb "
         << Q(Translucent(blocks_kept[b].first)) << " title " << Q(blocks_kept[b].second->key);
      sep = ", \\\n     ";
    }
    if (!poses.str().empty()) {
      gp << sep << Q(truth_poses)
         << " using 1:2:3:4 with vectors head filled size screen 0.008,25 lw 2 lc rgb 'red' "
            "title 'true pose', \\\n     "
         << Q(truth_poses) << " using 1:2:5 with labels offset 0.8,0.8 font ',8' notitle";
      sep = ", \\\n     ";
    }
    if (!landmarks.str().empty()) {
      gp << sep << Q(truth_landmarks)
         << " using 1:2 with points pt 9 ps 1.8 lc rgb 'black' title 'true landmark', \\\n     "
         << Q(truth_landmarks) << " using 1:2:3 with labels offset 0.8,0.8 font ',8' notitle";
      sep = ", \\\n     ";
    }
    if (sep.empty()) gp << "NaN notitle";
    gp << "\n";
    shown += (shown.empty() ? "" : ", ") + r.solver;
  }
  gp << "unset multiplot\n";
  runner.Run(name, gp.str(), "");
  return shown;
}

void SamplePlots(const PlotOptions& o, const std::vector<BenchRecord>& records, Runner& runner) {
  if (o.max_sample_plots == 0) return;
  ProblemCache cache;
  // Problems in suite order, their steps, and which get plots.
  std::vector<std::string> problems;
  std::map<std::string, std::set<int>> steps;
  std::map<std::string, std::string> problem_class;
  for (const BenchRecord& r : records) {
    if (r.status != "ok") continue;
    if (!steps.count(r.problem_id)) problems.push_back(r.problem_id);
    steps[r.problem_id].insert(r.step);
    problem_class[r.problem_id] = r.problem_class;
  }
  const std::vector<std::string> solvers = SolverOrder(records);
  std::set<std::string> classes_done;
  int made = 0, missing = 0;
  // Reports the jobs left out beyond the first five named ones.
  struct MissingReport {
    const int* missing;
    ~MissingReport() {
      if (*missing > 5)
        std::cerr << "nsfg plot: " << *missing - 5 << " more jobs without samples.npy left out\n";
    }
  } report{&missing};
  for (const std::string& pid : problems) {
    const bool first_of_class = classes_done.insert(problem_class[pid]).second;
    const std::vector<int> all(steps[pid].begin(), steps[pid].end());
    if (!first_of_class && all.size() < 2) continue;
    std::vector<int> chosen;
    const int m = static_cast<int>(all.size());
    if (m <= o.max_steps) {
      chosen = all;
    } else {
      for (int i = 0; i < o.max_steps; ++i) {
        const int idx = o.max_steps == 1 ? m - 1
                                          : static_cast<int>(std::lround(double(i) * (m - 1) /
                                                                         (o.max_steps - 1)));
        if (chosen.empty() || chosen.back() != all[idx]) chosen.push_back(all[idx]);
      }
    }
    for (int step : chosen) {
      if (made >= o.max_sample_plots) return;
      // One job per solver: its lowest repetition with samples.
      std::vector<const BenchRecord*> jobs;
      for (const std::string& solver : solvers) {
        const BenchRecord* best = nullptr;
        for (const BenchRecord& r : records)
          if (r.status == "ok" && r.problem_id == pid && r.step == step && r.solver == solver &&
              (!best || r.repetition < best->repetition))
            best = &r;
        if (!best) continue;
        if (!fs::is_regular_file(JobDir(*best) + "/samples.npy")) {
          if (++missing <= 5)
            std::cerr << "nsfg plot: " << JobDir(*best) << "/samples.npy: missing, "
                      << best->job_id << " left out of the sample plot\n";
          continue;
        }
        jobs.push_back(best);
      }
      if (jobs.empty()) continue;
      const BenchRecord& first = *jobs.front();
      const Problem& problem = cache.Get(first);
      FactorGraph graph = problem.graph;
      if (step >= 0) {
        const StepPlan plan = PlanSteps(problem.graph);
        if (step >= plan.num_steps())
          throw InputError(first.path + ": step " + std::to_string(step) + " is out of range: " +
                           first.problem_file + " has " + std::to_string(plan.num_steps()) +
                           " step(s)");
        graph = StepGraph(problem.graph, plan, step);
      }
      const std::string name = "samples_" + SafeName(pid) + "_s" + StepName(step);
      const std::string where = step < 0 ? "the whole graph" : "step " + StepName(step);
      std::string detail = pid + ", " + where + " (" + std::to_string(graph.dimension()) + "-D)";
      const std::string shown =
          SamplePlot(o, name, graph, problem.ground_truth, jobs, made, runner, &detail);
      runner.files.back().caption = "Posterior samples of " + pid + ", " + where + " (" +
                                    std::to_string(graph.dimension()) +
                                    "-D) over the ground truth and the measurements; panels: " +
                                    shown + ".";
      // Hybrid NSFG (statistics.hybrid_prior): say which variables were not
      // on the tree prior, since their samples follow the box/Gaussian.
      for (const BenchRecord* j : jobs)
        if (j->json.contains("statistics") && j->json["statistics"].contains("hybrid_prior") &&
            j->json["statistics"]["hybrid_prior"].is_object())
          runner.files.back().caption +=
              " " + j->solver + ": hybrid prior, variable(s) " +
              j->json["statistics"]["hybrid_prior"].value("unreached_variables", nlohmann::json()).dump() +
              " not reached by the spanning tree are on the " +
              j->json["statistics"]["hybrid_prior"]["unreached_prior"].value("kind", std::string("?")) +
              " prior.";
      ++made;
    }
  }
}

// ---------------------------------------------------------------------------
// (b) Runtime against dimension.

struct Series {
  std::string title;
  std::map<int, std::vector<double>> by_dimension;
};

void RuntimePlot(const PlotOptions& o, const std::string& name, const std::string& title,
                 const std::vector<Series>& series, const std::string& caption, Runner& runner) {
  std::ostringstream data, gp;
  gp << Header(o, name) << "set title " << Q(title) << "\n"
     << "set logscale y\nset xlabel 'dimension'\nset ylabel 'solve time (s)'\n"
     << "set grid lc rgb '#DDDDDD'\nset key left top\nset offsets graph 0.03, graph 0.03, 0, 0\n"
     << "set style fill transparent solid 0.2 noborder\n"
     << "plot ";
  int block = 0;
  for (const Series& s : series) {
    if (s.by_dimension.empty()) continue;
    if (block > 0) data << "\n\n";
    data << "# " << s.title << ": dimension mean low high (95 % CI, clipped for the log axis)\n";
    for (const auto& [dim, xs] : s.by_dimension) {
      const MetricSummary m = SummarizeValues(xs);
      const double h = m.ci95.value_or(0.0);
      data << dim << " " << N(m.mean) << " " << N(std::max(m.mean - h, 0.1 * m.mean)) << " "
           << N(m.mean + h) << "\n";
    }
    // The paper's Fig. 11b: a line through the means over a shaded 95 % CI.
    gp << (block ? ", \\\n     " : "") << Q(name + ".dat") << " index " << block
       << " using 1:3:4 with filledcurves fc rgb " << Q(Colour(block)) << " notitle, \\\n     "
       << Q(name + ".dat") << " index " << block
       << " using 1:2 with linespoints pt 7 ps 1 lw 1.5 lc rgb " << Q(Colour(block))
       << " title " << Q(s.title);
    ++block;
  }
  gp << "\n";
  if (block == 0) return;
  WriteFileAtomically(runner.dir + "/" + name + ".dat", data.str());
  runner.Run(name, gp.str(), caption);
}

void RuntimePlots(const PlotOptions& o, const std::vector<BenchRecord>& records, Runner& runner) {
  const std::vector<std::string> solvers = SolverOrder(records);
  const std::vector<std::string> params = ParamsLabels(records);
  std::vector<Series> overall(solvers.size());
  for (std::size_t s = 0; s < solvers.size(); ++s) overall[s].title = solvers[s];
  std::vector<std::string> classes;
  std::map<std::string, std::map<std::string, Series>> per_class;  // class -> series key
  std::map<std::string, std::vector<std::string>> per_class_order;
  std::map<std::string, std::set<int>> class_dims;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const BenchRecord& r = records[i];
    const double t = Runtime(r);
    if (r.status != "ok" || r.dimension < 0 || !(t > 0.0)) continue;
    const std::size_t s = std::find(solvers.begin(), solvers.end(), r.solver) - solvers.begin();
    overall[s].by_dimension[r.dimension].push_back(t);
    if (!per_class.count(r.problem_class)) classes.push_back(r.problem_class);
    const std::string key = params[i].empty() ? r.solver : r.solver + ", " + params[i];
    Series& series = per_class[r.problem_class][key];
    if (series.title.empty()) {
      series.title = key;
      per_class_order[r.problem_class].push_back(key);
    }
    series.by_dimension[r.dimension].push_back(t);
    class_dims[r.problem_class].insert(r.dimension);
  }
  RuntimePlot(o, "runtime_vs_dimension", "solve time against dimension, all classes", overall,
              "Mean solve time (log scale, 95 % CI) against the problem dimension, one line per "
              "solver, over all classes.",
              runner);
  for (const std::string& c : classes) {
    if (class_dims[c].size() < 2) continue;
    std::vector<Series> series;
    for (const std::string& key : per_class_order[c]) series.push_back(per_class[c][key]);
    RuntimePlot(o, "runtime_vs_dimension_" + SafeName(c), "solve time against dimension: " + c,
                series,
                "Mean solve time (log scale, 95 % CI) against the dimension for class " + c +
                    ", one line per solver and parameter set.",
                runner);
  }
}

// ---------------------------------------------------------------------------
// (c) RMSE and runtime bars.

void BarPlot(const PlotOptions& o, const std::vector<BenchRecord>& records, Runner& runner) {
  const SummaryTable table = Summarize(records);
  // Each problem group at its last step.
  std::map<std::pair<std::string, std::string>, int> last_step;
  for (const TableRow& r : table.rows) {
    auto [it, inserted] = last_step.emplace(std::make_pair(r.problem_class, r.params), r.step);
    if (!inserted) it->second = std::max(it->second, r.step);
  }
  std::vector<std::string> categories;
  std::map<std::string, std::map<std::string, const TableRow*>> cells;  // category -> solver
  for (const TableRow& r : table.rows) {
    if (r.step != last_step[{r.problem_class, r.params}]) continue;
    std::string label = r.params.empty() ? r.problem_class : r.problem_class + " " + r.params;
    if (r.step >= 0) label += " s" + std::to_string(r.step);
    if (!cells.count(label)) categories.push_back(label);
    cells[label][r.solver] = &r;
  }
  const std::vector<std::string> solvers = SolverOrder(records);
  struct Panel {
    const char* title;
    const char* ylabel;
    bool log;
    std::vector<const char*> keys;  // first present metric wins
  };
  const std::vector<Panel> panels = {
      {"RMSE against ground truth", "RMSE", false, {"rmse"}},
      {"solve time", "seconds", true, {"solve_seconds", "wall_seconds"}}};
  std::ostringstream gp;
  gp << Header(o, "bars") << "set multiplot layout 1,2 title " << Q("suite " + table.suite + ": mean and 95 % CI over the ok jobs") << "\n"
     << "set style data histograms\nset style histogram errorbars gap 1 lw 1\n"
     << "set style fill solid 0.85 border -1\nset boxwidth 0.9\n"
     << "set xtics rotate by 25 right nomirror\nset grid ytics lc rgb '#DDDDDD'\nset key top right\n";
  int drawn = 0;
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    std::ostringstream data;
    data << "# category";  // a comment: a header row would count as a histogram row
    for (const std::string& s : solvers) data << " " << s << ":mean " << s << ":ci95";
    data << "\n";
    bool any = false;
    double min_positive = std::numeric_limits<double>::infinity();
    for (const std::string& c : categories) {
      data << "\"" << c << "\"";
      for (const std::string& s : solvers) {
        const MetricSummary* m = nullptr;
        const auto row = cells[c].find(s);
        if (row != cells[c].end())
          for (const char* key : panel.keys)
            if (!m && row->second->metrics.count(key)) m = &row->second->metrics.at(key);
        if (m) {
          any = true;
          if (m->mean > 0) min_positive = std::min(min_positive, m->mean);
          data << " " << N(m->mean) << " " << N(m->ci95.value_or(0.0));
        } else {
          data << " NaN NaN";
        }
      }
      data << "\n";
    }
    if (!any) continue;
    const std::string file = std::string("bars_") + (p == 0 ? "rmse" : "runtime") + ".dat";
    WriteFileAtomically(runner.dir + "/" + file, data.str());
    gp << "set title " << Q(panel.title) << "\nset ylabel " << Q(panel.ylabel) << "\n";
    if (panel.log && std::isfinite(min_positive))
      gp << "set logscale y\nset yrange [" << N(min_positive / 3) << ":*]\n";
    else
      gp << "unset logscale y\nset yrange [0:*]\n";
    gp << "plot ";
    for (std::size_t s = 0; s < solvers.size(); ++s)
      gp << (s ? ", \\\n     " : "") << Q(file) << " using " << 2 + 2 * s << ":" << 3 + 2 * s
         << (s == 0 ? ":xtic(1)" : "") << " lc rgb " << Q(Colour(static_cast<int>(s)))
         << " title " << Q(solvers[s]);
    gp << "\n";
    ++drawn;
  }
  gp << "unset multiplot\n";
  if (drawn == 0) return;
  runner.Run("bars", gp.str(),
             "Mean RMSE and solve time (log scale) with 95 % CI error bars per problem group (at "
             "its last step) and solver.");
}

// ---------------------------------------------------------------------------
// (d) Nested-sampling run plots.

void NsRunPlots(const PlotOptions& o, const std::vector<BenchRecord>& records, Runner& runner) {
  std::map<std::string, const BenchRecord*> by_job;
  for (const BenchRecord& r : records) by_job[r.job_id] = &r;
  std::vector<std::string> problems;
  std::map<std::string, std::vector<const BenchRecord*>> of_problem;
  for (const BenchRecord& r : records) {
    if (!of_problem.count(r.problem_id)) problems.push_back(r.problem_id);
    of_problem[r.problem_id].push_back(&r);
  }
  auto has_weighted = [](const BenchRecord* r) {
    return r && r->status == "ok" && fs::is_regular_file(JobDir(*r) + "/weighted.npy");
  };
  for (const std::string& pid : problems) {
    const BenchRecord* chosen = nullptr;
    // The reference job of the problem's highest step, else the first NS job
    // (suite order) of the highest step that has one.
    for (const BenchRecord* r : of_problem[pid]) {
      const auto it = by_job.find(r->reference_job_id);
      if (it == by_job.end() || !has_weighted(it->second)) continue;
      if (!chosen || it->second->step > chosen->step) chosen = it->second;
    }
    if (!chosen)
      for (const BenchRecord* r : of_problem[pid])
        if (has_weighted(r) && (!chosen || r->step > chosen->step)) chosen = r;
    if (!chosen) continue;
    const std::string path = JobDir(*chosen) + "/weighted.npy";
    const Eigen::MatrixXd w = ReadNpy(path);
    if (w.cols() < 4)
      throw InputError(path + ": expected the coordinates then log_weight, log_likelihood, "
                       "log_volume columns, got " + std::to_string(w.cols()) + " columns");
    const int d = static_cast<int>(w.cols()) - 3;
    std::vector<int> order;
    for (int i = 0; i < w.rows(); ++i)
      if (std::isfinite(w(i, d)) && std::isfinite(w(i, d + 1)) && std::isfinite(w(i, d + 2)))
        order.push_back(i);
    if (order.size() < 2) continue;
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return w(a, d + 2) > w(b, d + 2); });
    double max_log_weight = -std::numeric_limits<double>::infinity();
    for (int i : order) max_log_weight = std::max(max_log_weight, w(i, d));
    double total = 0.0;
    for (int i : order) total += std::exp(w(i, d) - max_log_weight);
    const int stride = std::max<int>(1, static_cast<int>(order.size()) / 4000);
    std::ostringstream data;
    data << "# log_volume log_likelihood weight/max cumulative_posterior_mass\n";
    double cumulative = 0.0;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const int i = order[k];
      const double wi = std::exp(w(i, d) - max_log_weight);
      cumulative += wi / total;
      if (k % stride == 0 || k + 1 == order.size())
        data << N(w(i, d + 2)) << " " << N(w(i, d + 1)) << " " << N(wi) << " " << N(cumulative)
             << "\n";
    }
    const std::string name = "nsrun_" + SafeName(chosen->job_id);
    WriteFileAtomically(runner.dir + "/" + name + ".dat", data.str());
    std::string evidence;
    if (chosen->values.count("log_evidence")) {
      evidence = ", log Z = " + FormatSignificant(chosen->values.at("log_evidence"), 6);
      const nlohmann::json* e = nullptr;
      const nlohmann::json::json_pointer p("/statistics/log_evidence_error");
      if (chosen->json.contains(p)) e = &chosen->json.at(p);
      if (e && e->is_number()) evidence += " +- " + FormatSignificant(e->get<double>(), 2);
    }
    std::ostringstream gp;
    gp << Header(o, name) << "set multiplot layout 2,1 title "
       << Q("nested sampling run: " + chosen->job_id + " (" + std::to_string(w.rows()) +
            " points" + evidence + ")")
       << "\nset grid lc rgb '#DDDDDD'\nset xlabel 'log X (prior volume)'\n"
       << "set ylabel 'log L'\nunset key\n"
       << "plot " << Q(name + ".dat") << " using 1:2 with lines lw 1.5 lc rgb " << Q(Colour(0))
       << "\nset ylabel 'posterior mass'\nset yrange [0:1.05]\nset key left center\n"
       << "plot " << Q(name + ".dat") << " using 1:3 with lines lw 1.2 lc rgb " << Q(Colour(1))
       << " title 'importance weight / max', \\\n     " << Q(name + ".dat")
       << " using 1:4 with lines lw 1.5 lc rgb " << Q(Colour(2))
       << " title 'cumulative posterior mass'\nunset multiplot\n";
    runner.Run(name, gp.str(),
               "Nested-sampling run of " + chosen->job_id + ": log-likelihood and posterior mass "
               "against the log prior volume (from weighted.npy).");
  }
}

}  // namespace

std::vector<PlotFile> MakePlots(const PlotOptions& o) {
  o.Validate();
  const std::vector<BenchRecord> records = ReadBenchRecords({o.suite_dir});
  Runner runner;
  runner.gnuplot = FindProgram(o.gnuplot.empty() ? "gnuplot" : o.gnuplot);
  if (runner.gnuplot.empty())
    throw InputError((o.gnuplot.empty() ? std::string("gnuplot") : o.gnuplot) +
                     ": not found on PATH; `nsfg plot` draws with gnuplot: install it with "
                     "`apt-get install gnuplot-nox`");
  runner.dir = o.out_dir.empty() ? o.suite_dir + "/plots" : o.out_dir;
  std::error_code ec;
  fs::create_directories(runner.dir, ec);
  if (ec) throw InputError(runner.dir + ": cannot create the plot directory: " + ec.message());

  SamplePlots(o, records, runner);
  RuntimePlots(o, records, runner);
  BarPlot(o, records, runner);
  NsRunPlots(o, records, runner);

  std::ostringstream index;
  index << "# Plots of suite `" << records.front().suite << "`\n\n"
        << "Written by `nsfg plot` from " << records.size()
        << " records; every PNG has its gnuplot script (NAME.gp) and data (NAME*.dat) beside "
           "it.\n\n";
  for (const PlotFile& f : runner.files) index << "- [" << f.png << "](" << f.png << "): " << f.caption << "\n";
  WriteFileAtomically(runner.dir + "/index.md", index.str());
  return runner.files;
}

}  // namespace nsfg
