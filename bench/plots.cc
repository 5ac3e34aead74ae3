#include "bench/plots.h"

#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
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
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "bench/sample_metrics.h"
#include "problems/core.h"
#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/internal/format.h"
#include "problems/problem_file.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "results/npy.h"
#include "results/record.h"
#include "results/table.h"

namespace nsfg {

void PlotOptions::Validate() const {
  if (suite_dir.empty()) throw std::invalid_argument("suite directory: must not be empty");
  if (width < 100 || width > 10000 || height < 100 || height > 10000)
    throw std::invalid_argument("--size: width and height must be in [100, 10000] pixels");
  if (max_points < 1) throw std::invalid_argument("--max-points: must be at least 1");
  if (max_sample_plots < 0) throw std::invalid_argument("--max-sample-plots: must be >= 0");
  if (max_steps < 1) throw std::invalid_argument("--max-steps: must be at least 1");
  if (corner_variables.size() > 3)
    throw std::invalid_argument("--corner-variables: at most 3 variables (6 coordinates)");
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

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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
  static const char* colours[] = {"#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00",
                                  "#F0E442", "#000000", "#8C564B", "#7F7F7F", "#BCBD22", "#17BECF"};
  return colours[i % 12];
}

// With alpha (ARGB, pngcairo): samples are drawn semi-transparent.
std::string Translucent(int i) { return std::string("#60") + (Colour(i) + 1); }

// The prefixes of the files MakePlots writes (stale ones are removed).
const char* kPlotPrefixes[] = {"samples_", "corner_", "association_", "runtime_vs_dimension",
                               "bars",     "nsrun_"};

struct Runner {
  std::string gnuplot;
  std::string dir;
  std::vector<PlotFile> files;
  std::set<std::string> written;  // file names written into dir by this run

  void Write(const std::string& file, const std::string& text) {
    WriteFileAtomically(dir + "/" + file, text);
    written.insert(file);
  }

  // Writes NAME.gp and runs it; the script writes NAME.png.tmp.
  void Run(const std::string& name, const std::string& body, const std::string& caption,
           const std::string& kind, const std::string& problem_id = "", int step = -1) {
    const std::string script = name + ".gp";
    Write(script, body);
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
    written.insert(name + ".png");
    files.push_back({name + ".png", caption, kind, problem_id, step});
  }

  // Removes the plot files (by prefix, .png/.gp/.dat) this run did not write.
  void RemoveStale() const {
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (!e.is_regular_file()) continue;
      const std::string file = e.path().filename().string();
      const std::string ext = e.path().extension().string();
      if (ext != ".png" && ext != ".gp" && ext != ".dat") continue;
      bool ours = false;
      for (const char* prefix : kPlotPrefixes) ours |= file.rfind(prefix, 0) == 0;
      if (ours && !written.count(file)) stale.push_back(e.path());
    }
    for (const fs::path& p : stale) {
      std::error_code ec;
      fs::remove(p, ec);
    }
  }
};

// `height` overrides o.height (the sample plots trim theirs to the panels).
std::string Header(const PlotOptions& o, const std::string& name, int height = 0) {
  std::ostringstream s;
  s << "# Written by `nsfg plot`; run `gnuplot " << name << ".gp` in this folder to redraw.\n"
    << "set terminal pngcairo size " << o.width << "," << (height > 0 ? height : o.height)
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
  return it == r.values.end() ? kNaN : it->second;
}

// Solver labels in the suite's order (records are sorted by job_index).
std::vector<std::string> SolverOrder(const std::vector<BenchRecord>& records) {
  std::vector<std::string> order;
  for (const BenchRecord& r : records)
    if (std::find(order.begin(), order.end(), r.solver) == order.end()) order.push_back(r.solver);
  return order;
}

// samples.npy of a result directory with its column names (result.json).
struct Samples {
  Eigen::MatrixXd rows;
  std::vector<std::string> columns;
  int Column(const std::string& c) const {
    const auto it = std::find(columns.begin(), columns.end(), c);
    return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
  }
};

Samples ReadSamples(const std::string& dir) {
  Samples s;
  s.rows = ReadNpy(dir + "/samples.npy");
  const nlohmann::json j = ReadJsonFile(dir + "/result.json");
  if (!j.contains("columns") || !j["columns"].is_array())
    throw InputError(dir + "/result.json: missing field /columns (the sample column names)");
  for (const auto& c : j["columns"]) s.columns.push_back(c.get<std::string>());
  if (static_cast<int>(s.columns.size()) != s.rows.cols())
    throw InputError(dir + "/samples.npy: " + std::to_string(s.rows.cols()) +
                     " columns, but result.json names " + std::to_string(s.columns.size()));
  return s;
}

// A seeded random subset of k of n row indices, in row order.
std::vector<int> Thin(int n, int k, std::uint64_t seed, std::uint64_t stream) {
  std::vector<int> rows(n);
  for (int i = 0; i < n; ++i) rows[i] = i;
  k = std::min(n, k);
  Rng rng(seed, stream);
  for (int i = 0; i < k; ++i) std::swap(rows[i], rows[i + static_cast<int>(rng.UniformInt(n - i))]);
  rows.resize(k);
  std::sort(rows.begin(), rows.end());
  return rows;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  const std::size_t i = static_cast<std::size_t>(q * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + i, v.end());
  return v[i];
}

// A "nice" tick step (1, 2, 2.5 or 5 times a power of ten) giving at most
// `max_ticks` intervals over `range`.
double NiceStep(double range, int max_ticks) {
  const double raw = range / std::max(1, max_ticks);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

// The reference directory of a record's step (metrics.reference_status or
// metrics.reference address), "" if none has samples.
std::string ReferenceDirOf(const BenchRecord& r) {
  for (const char* pointer : {"/metrics/reference_status/address", "/metrics/reference/address"}) {
    const nlohmann::json::json_pointer p(pointer);
    if (!r.json.contains(p) || !r.json.at(p).is_string()) continue;
    const std::string dir = r.suite_dir + "/references/" + r.json.at(p).get<std::string>();
    if (fs::is_regular_file(dir + "/samples.npy") && fs::is_regular_file(dir + "/result.json"))
      return dir;
  }
  return "";
}

bool ReferenceCertified(const std::string& rdir) {
  if (!fs::is_regular_file(rdir + "/certificate.json")) return false;
  const nlohmann::json c = ReadJsonFile(rdir + "/certificate.json");
  return c.value("certified", false);
}

// ---------------------------------------------------------------------------
// (a) Posterior samples over the ground truth.

struct ProblemCache {
  std::map<std::string, Problem> problems;
  const Problem& Get(const BenchRecord& r) {
    auto it = problems.find(r.problem_id);
    if (it != problems.end()) return it->second;
    const std::string path =
        r.suite_dir + "/" +
        (r.problem_file.empty() ? "problems/" + r.problem_id + ".fg" : r.problem_file);
    return problems.emplace(r.problem_id, ReadProblemFile(path)).first->second;
  }
};

using Polyline = std::vector<Eigen::Vector2d>;

// Factor drawings on the ground truth, by category.
enum EdgeKind { kOdometry, kLoop, kRange, kAmbiguous, kAmbiguousLink, kOther, kNumEdgeKinds };
const char* kEdgeStyle[kNumEdgeKinds] = {
    "lc rgb 'black' lw 1.5",        "lc rgb '#1F4FD0' lw 1.2",      "lc rgb '#D62728' lw 1",
    "lc rgb '#7B2FA8' lw 1.6 dt 2", "lc rgb '#7B2FA8' lw 1.2 dt 3", "lc rgb '#999999' lw 1"};
const char* kEdgeTitle[kNumEdgeKinds] = {
    "odometry",        "loop closure",          "range: circle of the measured radius",
    "ambiguous range", "candidate association", "other factor"};

// A circle of `radius` around `center`, or (arc) +-40 degrees of it around
// the direction of `toward`.
Polyline Circle(const Eigen::Vector2d& center, double radius, bool arc,
                const Eigen::Vector2d& toward) {
  Polyline line;
  const double mid = std::atan2(toward[1] - center[1], toward[0] - center[0]);
  const int n = arc ? 16 : 72;
  const double from = arc ? mid - 40.0 * kPi / 180.0 : 0.0;
  const double span = arc ? 80.0 * kPi / 180.0 : 2 * kPi;
  for (int i = 0; i <= n; ++i) {
    const double a = from + span * i / n;
    line.push_back(center + radius * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  return line;
}

// One solver's panel: its kept sample rows per variable.
struct Panel {
  const BenchRecord* record = nullptr;
  std::string file;  // data file
  int kept = 0, total = 0;
  std::vector<std::pair<int, const Variable*>> blocks;  // (variable index, variable)
  std::vector<double> xs, ys;
};

std::string SamplePlot(const PlotOptions& o, const std::string& name, const FactorGraph& graph,
                       const Values& truth, const std::vector<const BenchRecord*>& jobs,
                       int plot_index, Runner& runner, const std::string& title) {
  // Variables with a position, their ground truth, and the pose order.
  // Poses are ordered by name (prefix, then the trailing number: X2 < X10),
  // not by the step graph's variable order, to tell odometry (consecutive
  // poses) from loop closures.
  std::vector<const Variable*> vars;
  std::vector<Key> pose_keys;
  for (const Variable& v : graph.variables()) {
    if (v.space != Space::kSE2 && v.space != Space::kR2) continue;
    if (v.kind == VariableKind::kPose) pose_keys.push_back(v.key);
    vars.push_back(&v);
  }
  auto natural = [](const Key& k) {
    std::size_t i = k.size();
    while (i > 0 && std::isdigit(static_cast<unsigned char>(k[i - 1]))) --i;
    const long long number = i < k.size() && k.size() - i < 18 ? std::stoll(k.substr(i)) : -1;
    return std::make_pair(k.substr(0, i), number);
  };
  std::stable_sort(pose_keys.begin(), pose_keys.end(),
                   [&](const Key& a, const Key& b) { return natural(a) < natural(b); });
  std::map<Key, int> pose_order;
  for (const Key& k : pose_keys) pose_order[k] = static_cast<int>(pose_order.size());
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (const Variable* v : vars)
    if (truth.Has(v->key)) {
      const Eigen::Vector2d p(truth.At(v->key)[0], truth.At(v->key)[1]);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  const bool have_truth = std::isfinite(lo[0]);
  const double extent = have_truth ? std::max((hi - lo).maxCoeff(), 1e-3) : 1.0;

  // Truth.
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
  // Factor drawings.
  auto position = [&](const Key& k, Eigen::Vector2d* p) {
    if (!truth.Has(k) || !graph.HasVariable(k)) return false;
    const Space s = graph.variable(k).space;
    if (s != Space::kSE2 && s != Space::kR2) return false;
    *p = Eigen::Vector2d(truth.At(k)[0], truth.At(k)[1]);
    return true;
  };
  int num_ranges = 0;
  for (const FactorPtr& f : graph.factors()) {
    const Factor* raw = f.get();
    if (dynamic_cast<const RangeFactor*>(raw) || dynamic_cast<const R2RangePriorFactor*>(raw) ||
        dynamic_cast<const DataAssociationFactor*>(raw))
      ++num_ranges;
    if (const auto* s = dynamic_cast<const SensorRangeFactor*>(raw)) num_ranges += s->observed();
  }
  const bool arcs = num_ranges > 12;
  std::vector<Polyline> edges[kNumEdgeKinds];
  for (const FactorPtr& f : graph.factors()) {
    const std::vector<Key>& keys = f->keys();
    const Factor* raw = f.get();
    Eigen::Vector2d a, b;
    if (const auto* da = dynamic_cast<const DataAssociationFactor*>(raw)) {
      if (!position(keys[0], &a)) continue;
      std::vector<double> radii;
      for (int k = 0; k < da->num_components(); ++k) {
        if (!position(keys[da->component_slot(k)], &b)) continue;
        edges[kAmbiguousLink].push_back({a, b});
        if (const auto* r = dynamic_cast<const RangeFactor*>(&da->component(k))) {
          if (std::find(radii.begin(), radii.end(), r->range()) == radii.end()) {
            radii.push_back(r->range());
            edges[kAmbiguous].push_back(Circle(a, r->range(), arcs, b));
          }
        }
      }
      continue;
    }
    if (const auto* r = dynamic_cast<const RangeFactor*>(raw)) {
      if (position(keys[0], &a) && position(keys[1], &b))
        edges[kRange].push_back(Circle(a, r->range(), arcs, b));
      continue;
    }
    if (const auto* r = dynamic_cast<const R2RangePriorFactor*>(raw)) {
      if (position(keys[0], &b)) edges[kRange].push_back(Circle(r->center(), r->range(), arcs, b));
      continue;
    }
    if (const auto* r = dynamic_cast<const SensorRangeFactor*>(raw)) {
      if (!r->observed()) continue;
      if (r->unary()) {
        if (position(keys[0], &b))
          edges[kRange].push_back(Circle(r->anchor(), r->measured_range(), arcs, b));
      } else if (position(keys[0], &a) && position(keys[1], &b)) {
        edges[kRange].push_back(Circle(a, r->measured_range(), arcs, b));
      }
      continue;
    }
    if (keys.size() != 2 || !position(keys[0], &a) || !position(keys[1], &b)) continue;
    EdgeKind kind = kOther;
    const bool poses_both = pose_order.count(keys[0]) && pose_order.count(keys[1]);
    if (poses_both && std::string(f->TypeName()).find("Relative") != std::string::npos)
      kind = std::abs(pose_order[keys[0]] - pose_order[keys[1]]) == 1 ? kOdometry : kLoop;
    edges[kind].push_back({a, b});
  }
  const std::string truth_poses = name + "_truth_poses.dat";
  const std::string truth_landmarks = name + "_truth_landmarks.dat";
  const std::string edges_file = name + "_edges.dat";
  runner.Write(truth_poses, poses.str());
  runner.Write(truth_landmarks, landmarks.str());
  std::ostringstream edge_text;
  std::vector<int> edge_index(kNumEdgeKinds, -1);
  int blocks = 0;
  for (int k = 0; k < kNumEdgeKinds; ++k) {
    if (edges[k].empty()) continue;
    if (blocks > 0) edge_text << "\n\n";
    edge_text << "# " << kEdgeTitle[k] << "\n";
    edge_index[k] = blocks++;
    for (const Polyline& line : edges[k]) {
      for (const Eigen::Vector2d& p : line) edge_text << N(p[0]) << " " << N(p[1]) << "\n";
      edge_text << "\n";
    }
  }
  runner.Write(edges_file, edge_text.str());

  // The panels' samples; one shared range: the truth and the central 99 %
  // of every panel's samples (a few far outliers would otherwise shrink
  // everything to a dot), but at most 1.5 truth extents beyond the truth's
  // bounding box, so that one diverging solver (an improper Laplace
  // direction) does not shrink the others' panels; its title then says how
  // many of its samples lie outside.
  std::vector<Panel> panels;
  Eigen::Vector2d plo = lo, phi = hi;
  for (std::size_t p = 0; p < jobs.size(); ++p) {
    Panel panel;
    panel.record = jobs[p];
    const Samples s = ReadSamples(JobDir(*jobs[p]));
    panel.total = static_cast<int>(s.rows.rows());
    const std::vector<int> rows =
        Thin(panel.total, o.max_points, o.seed, static_cast<std::uint64_t>(plot_index) * 1024 + p);
    panel.kept = static_cast<int>(rows.size());
    panel.file = name + "_" + SafeName(jobs[p]->solver) + ".dat";
    std::ostringstream data;
    for (std::size_t vi = 0; vi < vars.size(); ++vi) {
      const int cx = s.Column(vars[vi]->key + ".x"), cy = s.Column(vars[vi]->key + ".y");
      if (cx < 0 || cy < 0) continue;
      if (!panel.blocks.empty()) data << "\n\n";
      data << "# " << vars[vi]->key << "\n";
      for (int i : rows) {
        data << N(s.rows(i, cx)) << " " << N(s.rows(i, cy)) << "\n";
        panel.xs.push_back(s.rows(i, cx));
        panel.ys.push_back(s.rows(i, cy));
      }
      panel.blocks.push_back({static_cast<int>(vi), vars[vi]});
    }
    runner.Write(panel.file, data.str());
    if (!panel.xs.empty()) {
      const Eigen::Vector2d slo(Quantile(panel.xs, 0.005), Quantile(panel.ys, 0.005));
      const Eigen::Vector2d shi(Quantile(panel.xs, 0.995), Quantile(panel.ys, 0.995));
      const bool first = !std::isfinite(plo[0]);
      plo = first ? slo : plo.cwiseMin(slo);
      phi = first ? shi : phi.cwiseMax(shi);
    }
    panels.push_back(std::move(panel));
  }
  if (!std::isfinite(plo[0])) plo = Eigen::Vector2d(-1, -1), phi = Eigen::Vector2d(1, 1);
  if (have_truth) {
    plo = plo.cwiseMax(lo - Eigen::Vector2d::Constant(1.5 * extent));
    phi = phi.cwiseMin(hi + Eigen::Vector2d::Constant(1.5 * extent));
  }
  const Eigen::Vector2d pad =
      ((phi - plo) * 0.05).cwiseMax(Eigen::Vector2d::Constant(0.08 * extent));
  plo -= pad;
  phi += pad;
  const Eigen::Vector2d range = phi - plo;

  // Layout: the columns that give equal-aspect panels the largest scale;
  // one legend under all panels (the same for every panel).
  const int n = static_cast<int>(panels.size());
  const bool per_variable_key = vars.size() <= 12;  // else the legend would crowd
  const double title_h = 0.05, legend_h = per_variable_key ? 0.10 : 0.07;
  const double area_h = 1.0 - title_h - legend_h;
  int cols = 1;
  double best_scale = 0;
  for (int c = 1; c <= n; ++c) {
    const int r = (n + c - 1) / c;
    const double pw = o.width / double(c) - 85.0, ph = o.height * area_h / r - 60.0;
    const double scale = std::min(pw / range[0], ph / range[1]);
    if (scale > best_scale * 1.0001) best_scale = scale, cols = c;
  }
  const int rows = (n + cols - 1) / cols;
  // The panels' height as drawn (equal aspect): the legend goes right below.
  double used_h = std::min(area_h, rows * (range[1] * best_scale + 60.0) / o.height + 0.01);
  // The canvas is trimmed to title, panels and legend (at most o.height);
  // the fractions below are of the trimmed canvas.
  const int canvas_h = std::min(
      o.height,
      std::max(100, static_cast<int>(std::lround(o.height * (title_h + used_h + legend_h)))));
  const double stretch = double(o.height) / canvas_h;
  const double t_h = title_h * stretch, l_h = legend_h * stretch;
  used_h = 1.0 - t_h - l_h;
  // Ticks at least ~75 px apart on x and ~45 px on y at the drawn size.
  const double x_step =
      NiceStep(range[0], std::max(3, static_cast<int>(range[0] * best_scale / 75.0)));
  const double y_step =
      NiceStep(range[1], std::max(3, static_cast<int>(range[1] * best_scale / 45.0)));
  std::ostringstream gp;
  gp << Header(o, name, canvas_h) << "set multiplot title " << Q(title) << "\n"
     << "set grid lc rgb '#DDDDDD'\nunset key\n"
     << "set xtics " << N(x_step) << " format '%g'\nset ytics " << N(y_step) << " format '%g'\n"
     << "set xrange [" << N(plo[0]) << ":" << N(phi[0]) << "]\n"
     << "set yrange [" << N(plo[1]) << ":" << N(phi[1]) << "]\n"
     << "set xlabel 'x'\nset ylabel 'y'\n";
  bool any_landmark = false;
  for (const Variable* v : vars)
    any_landmark |= v->space == Space::kR2 && v->kind == VariableKind::kLandmark;
  const std::string point_title = any_landmark ? "true landmark" : "true position";
  std::string shown;
  for (int p = 0; p < n; ++p) {
    const Panel& panel = panels[p];
    const BenchRecord& r = *panel.record;
    int outside = 0;
    for (std::size_t i = 0; i < panel.xs.size(); ++i)
      outside += panel.xs[i] < plo[0] || panel.xs[i] > phi[0] || panel.ys[i] < plo[1] ||
                 panel.ys[i] > phi[1];
    // Two lines (solver, then counts) so that narrow panels' titles do not
    // run into each other; a double-quoted gnuplot string for the "\n" (the
    // label is a safe path component: no quotes or backslashes).
    std::string panel_title = r.solver + "\\n" + std::to_string(panel.kept) + " of " +
                              std::to_string(panel.total) + " samples";
    if (outside > 0) panel_title += ", " + std::to_string(outside) + " off the axes";
    const int col = p % cols, row = p / cols;
    gp << "set title \"" << panel_title << "\" font ',9'\nset origin " << N(double(col) / cols)
       << "," << N(1.0 - t_h - used_h * (row + 1) / rows) << "\nset size ratio -1 " << N(1.0 / cols)
       << "," << N(used_h / rows) << "\nplot ";
    std::string sep;
    // Odometry last, on top of the loop closures that span several poses.
    for (int e : {kLoop, kOther, kRange, kAmbiguous, kAmbiguousLink, kOdometry}) {
      if (edge_index[e] < 0) continue;
      gp << sep << Q(edges_file) << " index " << edge_index[e] << " with lines " << kEdgeStyle[e];
      sep = ", \\\n     ";
    }
    for (std::size_t b = 0; b < panel.blocks.size(); ++b) {
      gp << sep << Q(panel.file) << " index " << b << " with points pt 7 ps 0.35 lc rgb "
         << Q(Translucent(panel.blocks[b].first));
      sep = ", \\\n     ";
    }
    if (!poses.str().empty()) {
      gp << sep << Q(truth_poses)
         << " using 1:2:3:4 with vectors head filled size screen 0.008,25 lw 2 lc rgb 'red', \\\n  "
            "   "
         << Q(truth_poses) << " using 1:2:5 with labels offset 0.8,0.8 font ',8'";
      sep = ", \\\n     ";
    }
    if (!landmarks.str().empty()) {
      gp << sep << Q(truth_landmarks)
         << " using 1:2 with points pt 13 ps 1.6 lc rgb 'black', \\\n     " << Q(truth_landmarks)
         << " using 1:2:3 with labels offset 0.8,0.8 font ',8'";
      sep = ", \\\n     ";
    }
    if (sep.empty()) gp << "NaN";
    gp << "\n";
    shown += (shown.empty() ? "" : ", ") + r.solver;
  }
  // The legend: an invisible plot across the bottom strip.
  gp << "unset title\nunset border\nunset tics\nunset xlabel\nunset ylabel\nunset grid\n"
     << "set origin 0,0\nset size noratio 1," << N(l_h) << "\nset xrange [0:1]\nset yrange [0:1]\n"
     << "set key inside center center horizontal maxrows 2 samplen 2 width 1 font ',9'\nplot ";
  std::string sep;
  for (int e = 0; e < kNumEdgeKinds; ++e) {
    if (edge_index[e] < 0) continue;
    gp << sep << "NaN with lines " << kEdgeStyle[e] << " title " << Q(kEdgeTitle[e]);
    sep = ", \\\n     ";
  }
  if (!poses.str().empty())
    gp << sep << "NaN with lines lw 2 lc rgb 'red' title 'true pose (arrow: heading)'",
        sep = ", \\\n     ";
  if (!landmarks.str().empty())
    gp << sep << "NaN with points pt 13 ps 1.6 lc rgb 'black' title " << Q(point_title),
        sep = ", \\\n     ";
  if (per_variable_key && !panels.empty())
    for (const auto& [vi, v] : panels.front().blocks)
      gp << sep << "NaN with points pt 7 ps 1 lc rgb " << Q(Colour(vi)) << " title " << Q(v->key),
          sep = ", \\\n     ";
  if (sep.empty()) gp << "NaN notitle";
  gp << "\nunset multiplot\n";
  runner.Run(name, gp.str(), "", "samples");
  return shown;
}

// ---------------------------------------------------------------------------
// (a2) Corner plot of the reference and the solvers.

// Gaussian KDE bandwidth (Silverman's rule, robust spread).
double Bandwidth(const std::vector<double>& x, double exponent) {
  const double n = static_cast<double>(x.size());
  double mean = 0;
  for (double v : x) mean += v;
  mean /= n;
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / std::max(1.0, n - 1));
  const double iqr = Quantile(x, 0.75) - Quantile(x, 0.25);
  double spread = sd;
  if (iqr > 0) spread = std::min(sd, iqr / 1.349);
  if (!(spread > 0)) spread = std::max(sd, 1e-9);
  return (exponent == 0.2 ? 1.06 : 1.0) * spread * std::pow(n, -exponent);
}

// Marching squares of `grid` (nx x ny values at x0 + i dx, y0 + j dy) at
// `level`: line segments, two points each.
std::vector<Polyline> Contour(const Eigen::MatrixXd& grid, double x0, double dx, double y0,
                              double dy, double level) {
  std::vector<Polyline> segments;
  auto interp = [&](int i0, int j0, int i1, int j1) {
    const double a = grid(i0, j0), b = grid(i1, j1);
    const double t = (a == b) ? 0.5 : (level - a) / (b - a);
    return Eigen::Vector2d(x0 + dx * (i0 + t * (i1 - i0)), y0 + dy * (j0 + t * (j1 - j0)));
  };
  for (int i = 0; i + 1 < grid.rows(); ++i)
    for (int j = 0; j + 1 < grid.cols(); ++j) {
      // Corners 0 (i,j) 1 (i+1,j) 2 (i+1,j+1) 3 (i,j+1); edges e0 = 0-1,
      // e1 = 1-2, e2 = 2-3, e3 = 3-0.
      const int c = (grid(i, j) > level) | (grid(i + 1, j) > level) << 1 |
                    (grid(i + 1, j + 1) > level) << 2 | (grid(i, j + 1) > level) << 3;
      if (c == 0 || c == 15) continue;
      const Eigen::Vector2d e[4] = {interp(i, j, i + 1, j), interp(i + 1, j, i + 1, j + 1),
                                    interp(i + 1, j + 1, i, j + 1), interp(i, j + 1, i, j)};
      static const int table[16][4] = {
          {-1, -1, -1, -1}, {3, 0, -1, -1}, {0, 1, -1, -1}, {3, 1, -1, -1},
          {1, 2, -1, -1},   {3, 0, 1, 2},   {0, 2, -1, -1}, {3, 2, -1, -1},
          {2, 3, -1, -1},   {0, 2, -1, -1}, {0, 1, 2, 3},   {1, 2, -1, -1},
          {1, 3, -1, -1},   {0, 1, -1, -1}, {3, 0, -1, -1}, {-1, -1, -1, -1}};
      for (int s = 0; s < 4 && table[c][s] >= 0; s += 2)
        segments.push_back({e[table[c][s]], e[table[c][s + 1]]});
    }
  return segments;
}

struct CornerSet {
  std::string label;
  std::string colour;
  Eigen::MatrixXd coords;  // rows x chosen coordinates
};

void CornerPlot(const PlotOptions& o, const std::string& name, const std::string& title,
                const std::vector<std::string>& coord_names, const std::vector<CornerSet>& sets,
                Runner& runner, const std::string& caption, const std::string& problem_id,
                int step) {
  const int k = static_cast<int>(coord_names.size());
  // Ranges: the central 98 % of every set, but at most one reference span
  // beyond the reference's (a diverging solver must not squash the
  // reference to a line), padded.
  std::vector<double> lo(k), hi(k);
  for (int c = 0; c < k; ++c) {
    const Eigen::VectorXd& r = sets.front().coords.col(c);
    const std::vector<double> v(r.data(), r.data() + r.size());
    const double ref_lo = Quantile(v, 0.01), ref_hi = Quantile(v, 0.99);
    const double span = std::max(ref_hi - ref_lo, 1e-9);
    lo[c] = ref_lo;
    hi[c] = ref_hi;
    for (const CornerSet& s : sets) {
      const std::vector<double> w(s.coords.col(c).data(), s.coords.col(c).data() + s.coords.rows());
      lo[c] = std::min(lo[c], std::max(Quantile(w, 0.01), ref_lo - span));
      hi[c] = std::max(hi[c], std::min(Quantile(w, 0.99), ref_hi + span));
    }
  }
  for (int c = 0; c < k; ++c) {
    const double pad = std::max(0.08 * (hi[c] - lo[c]), 1e-6);
    lo[c] -= pad;
    hi[c] += pad;
  }
  const int kGrid = 48, kCurve = 160, kBins = 30;
  std::ostringstream gp;
  gp << Header(o, name) << "set multiplot title " << Q(title) << "\n"
     << "unset key\nset grid lc rgb '#E4E4E4'\nset tics font ',8'\n";
  const double left = 0.08, right = 0.98, bottom = 0.08, top = 0.93;
  const double w = (right - left) / k, h = (top - bottom) / k;
  // Diagonal: histograms of the reference and KDEs of every set.
  for (int c = 0; c < k; ++c) {
    std::ostringstream data;
    const CornerSet& ref = sets.front();
    std::vector<double> counts(kBins, 0.0);
    const double bin = (hi[c] - lo[c]) / kBins;
    for (int i = 0; i < ref.coords.rows(); ++i) {
      const int b = static_cast<int>(std::floor((ref.coords(i, c) - lo[c]) / bin));
      if (b >= 0 && b < kBins) counts[b] += 1.0;
    }
    data << "# histogram of " << ref.label << ": centre density\n";
    for (int b = 0; b < kBins; ++b)
      data << N(lo[c] + (b + 0.5) * bin) << " " << N(counts[b] / (ref.coords.rows() * bin)) << "\n";
    for (const CornerSet& s : sets) {
      std::vector<double> v(s.coords.col(c).data(), s.coords.col(c).data() + s.coords.rows());
      // Silverman's rule oversmooths multimodal marginals (its spread spans
      // the modes): at most one histogram bin.
      const double bw = std::min(Bandwidth(v, 0.2), bin);
      data << "\n\n# KDE of " << s.label << " (bandwidth " << N(bw) << ")\n";
      for (int g = 0; g <= kCurve; ++g) {
        const double x = lo[c] + (hi[c] - lo[c]) * g / kCurve;
        double d = 0;
        for (double xi : v) d += std::exp(-0.5 * ((x - xi) / bw) * ((x - xi) / bw));
        data << N(x) << " " << N(d / (v.size() * bw * std::sqrt(2 * kPi))) << "\n";
      }
    }
    const std::string file = name + "_d" + std::to_string(c) + ".dat";
    runner.Write(file, data.str());
    gp << "set origin " << N(left + c * w) << "," << N(top - (c + 1) * h) << "\nset size " << N(w)
       << "," << N(h) << "\nset lmargin 0; set rmargin 0; set tmargin 0; set bmargin 0\n"
       << "set xrange [" << N(lo[c]) << ":" << N(hi[c]) << "]\nset yrange [0:*]\n"
       << "set xtics " << N(NiceStep(hi[c] - lo[c], 4)) << " format "
       << (c == k - 1 ? "'%g'" : "''") << "\nunset ytics\nset xlabel "
       << Q(c == k - 1 ? coord_names[c] : "") << "\nunset ylabel\n"
       << "set style fill solid 0.35 noborder\nset boxwidth " << N(bin * 0.95) << "\n"
       << "plot " << Q(file) << " index 0 using 1:2 with boxes lc rgb '#B0B0B0'";
    for (std::size_t s = 0; s < sets.size(); ++s)
      gp << ", \\\n     " << Q(file) << " index " << s + 1 << " using 1:2 with lines lw "
         << (s == 0 ? "2.2" : "1.6") << " lc rgb " << Q(sets[s].colour);
    gp << "\n";
  }
  // Below the diagonal: reference points and the 50 % / 90 % HPD contours
  // of every set's 2-D KDE.
  for (int r = 1; r < k; ++r)
    for (int c = 0; c < r; ++c) {
      std::ostringstream points, lines;
      const CornerSet& ref = sets.front();
      for (int i = 0; i < ref.coords.rows(); ++i)
        points << N(ref.coords(i, c)) << " " << N(ref.coords(i, r)) << "\n";
      const double dx = (hi[c] - lo[c]) / (kGrid - 1), dy = (hi[r] - lo[r]) / (kGrid - 1);
      for (std::size_t s = 0; s < sets.size(); ++s) {
        const CornerSet& set = sets[s];
        std::vector<double> vx(set.coords.col(c).data(),
                               set.coords.col(c).data() + set.coords.rows());
        std::vector<double> vy(set.coords.col(r).data(),
                               set.coords.col(r).data() + set.coords.rows());
        // Scott's rule, capped as on the diagonal (one of 30 bins).
        const double bx = std::min(Bandwidth(vx, 1.0 / 6.0), (hi[c] - lo[c]) / 30);
        const double by = std::min(Bandwidth(vy, 1.0 / 6.0), (hi[r] - lo[r]) / 30);
        Eigen::MatrixXd grid = Eigen::MatrixXd::Zero(kGrid, kGrid);
        for (std::size_t i = 0; i < vx.size(); ++i) {
          // Only cells within 4 bandwidths contribute.
          const int i0 = std::max(0, static_cast<int>(std::floor((vx[i] - 4 * bx - lo[c]) / dx)));
          const int i1 =
              std::min(kGrid - 1, static_cast<int>(std::ceil((vx[i] + 4 * bx - lo[c]) / dx)));
          const int j0 = std::max(0, static_cast<int>(std::floor((vy[i] - 4 * by - lo[r]) / dy)));
          const int j1 =
              std::min(kGrid - 1, static_cast<int>(std::ceil((vy[i] + 4 * by - lo[r]) / dy)));
          for (int a = i0; a <= i1; ++a) {
            const double ux = (lo[c] + a * dx - vx[i]) / bx;
            for (int b = j0; b <= j1; ++b) {
              const double uy = (lo[r] + b * dy - vy[i]) / by;
              grid(a, b) += std::exp(-0.5 * (ux * ux + uy * uy));
            }
          }
        }
        // HPD levels: the density above which 50 % / 90 % of the grid mass lies.
        std::vector<double> cells(grid.data(), grid.data() + grid.size());
        std::sort(cells.begin(), cells.end(), std::greater<double>());
        double total = 0;
        for (double v : cells) total += v;
        if (s > 0) lines << "\n\n";
        // A NaN row first: gnuplot does not count an index without data, so
        // a set without contours here would shift the others' colours.
        lines << "# " << set.label << ": 50 % and 90 % highest-density contours\nNaN NaN\n";
        for (double mass : {0.5, 0.9}) {
          double cumulative = 0, level = cells.front();
          for (double v : cells) {
            cumulative += v;
            level = v;
            if (cumulative >= mass * total) break;
          }
          if (!(total > 0)) continue;
          for (const Polyline& seg : Contour(grid, lo[c], dx, lo[r], dy, level))
            lines << N(seg[0][0]) << " " << N(seg[0][1]) << "\n"
                  << N(seg[1][0]) << " " << N(seg[1][1]) << "\n\n";
        }
      }
      const std::string pfile = name + "_p" + std::to_string(r) + std::to_string(c) + ".dat";
      const std::string cfile = name + "_c" + std::to_string(r) + std::to_string(c) + ".dat";
      runner.Write(pfile, points.str());
      runner.Write(cfile, lines.str());
      gp << "set origin " << N(left + c * w) << "," << N(top - (r + 1) * h) << "\nset size " << N(w)
         << "," << N(h) << "\n"
         << "set xrange [" << N(lo[c]) << ":" << N(hi[c]) << "]\nset yrange [" << N(lo[r]) << ":"
         << N(hi[r]) << "]\n"
         << "set xtics " << N(NiceStep(hi[c] - lo[c], 4)) << " format "
         << (r == k - 1 ? "'%g'" : "''") << "\nset ytics " << N(NiceStep(hi[r] - lo[r], 4))
         << " format " << (c == 0 ? "'%g'" : "''") << "\nset xlabel "
         << Q(r == k - 1 ? coord_names[c] : "") << "\nset ylabel "
         << Q(c == 0 ? coord_names[r] : "") << "\n"
         << "plot " << Q(pfile) << " using 1:2 with dots lc rgb '#A0A0A0'";
      for (std::size_t s = 0; s < sets.size(); ++s)
        gp << ", \\\n     " << Q(cfile) << " index " << s << " using 1:2 with lines lw "
           << (s == 0 ? "2.2" : "1.5") << " lc rgb " << Q(sets[s].colour);
      gp << "\n";
    }
  // The legend, as labels in the empty upper-right triangle, on a last,
  // invisible full-canvas plot (a key would shrink one panel).
  std::ostringstream legend;
  legend << "set origin 0,0\nset size 1,1\nunset border\nunset tics\nunset xlabel\nunset ylabel\n"
         << "unset grid\nset xrange [0:1]\nset yrange [0:1]\n";
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const double y = top - 0.035 * (s + 1);
    legend << "set arrow from screen 0.70," << N(y) << " to screen 0.74," << N(y)
           << " nohead lw 2.5 lc rgb " << Q(sets[s].colour) << "\n"
           << "set label " << Q(sets[s].label) << " at screen 0.75," << N(y)
           << " left font ',10'\n";
  }
  const char* notes[] = {"diagonal: KDE of each set,", "grey bars: reference histogram;",
                         "below: reference samples (grey dots),",
                         "50 % and 90 % highest-density contours"};
  for (int i = 0; i < 4; ++i)
    legend << "set label " << Q(notes[i]) << " at screen 0.70,"
           << N(top - 0.035 * (sets.size() + 1) - 0.025 * i) << " left font ',9'\n";
  legend << "plot NaN notitle\nunset multiplot\n";
  runner.Run(name, gp.str() + legend.str(), caption, "corner", problem_id, step);
}

// Picks the corner coordinates and draws the corner plot of one step.
void CornerForStep(const PlotOptions& o, const std::string& name, const std::string& pid, int step,
                   const FactorGraph& graph, const std::string& rdir,
                   const std::vector<const BenchRecord*>& jobs, int plot_index, Runner& runner,
                   const std::string& where) {
  const Samples ref = ReadSamples(rdir);
  // Variables: the requested ones present in the step, else the two
  // position variables with the widest reference posterior.
  std::vector<std::string> chosen;
  for (const std::string& v : o.corner_variables)
    if (ref.Column(v + ".x") >= 0 && ref.Column(v + ".y") >= 0) chosen.push_back(v);
  if (chosen.empty()) {
    std::vector<std::pair<double, int>> spread;
    const std::vector<Variable>& vars = graph.variables();
    for (int i = 0; i < static_cast<int>(vars.size()); ++i) {
      if (vars[i].space != Space::kSE2 && vars[i].space != Space::kR2) continue;
      const int cx = ref.Column(vars[i].key + ".x"), cy = ref.Column(vars[i].key + ".y");
      if (cx < 0 || cy < 0) continue;
      auto var = [&](int col) {
        const double mean = ref.rows.col(col).mean();
        return (ref.rows.col(col).array() - mean).square().mean();
      };
      spread.push_back({-(var(cx) + var(cy)), i});
    }
    std::sort(spread.begin(), spread.end());
    for (std::size_t i = 0; i < spread.size() && i < 2; ++i)
      chosen.push_back(vars[spread[i].second].key);
    std::sort(chosen.begin(), chosen.end(), [&](const std::string& a, const std::string& b) {
      return ref.Column(a + ".x") < ref.Column(b + ".x");
    });
  }
  if (chosen.empty()) return;
  std::vector<std::string> coords;
  for (const std::string& v : chosen) coords.push_back(v + ".x"), coords.push_back(v + ".y");
  const int kMaxRows = 800;
  auto extract = [&](const Samples& s, std::uint64_t stream, Eigen::MatrixXd* out) {
    std::vector<int> cols;
    for (const std::string& c : coords) {
      cols.push_back(s.Column(c));
      if (cols.back() < 0) return false;
    }
    const std::vector<int> rows = Thin(static_cast<int>(s.rows.rows()), kMaxRows, o.seed, stream);
    if (rows.size() < 5) return false;
    out->resize(rows.size(), cols.size());
    for (std::size_t i = 0; i < rows.size(); ++i)
      for (std::size_t c = 0; c < cols.size(); ++c) (*out)(i, c) = s.rows(rows[i], cols[c]);
    return true;
  };
  std::vector<CornerSet> sets;
  const bool certified = ReferenceCertified(rdir);
  sets.push_back({certified ? "reference" : "reference (not certified)", "#000000", {}});
  if (!extract(ref, static_cast<std::uint64_t>(plot_index) * 1024 + 1000, &sets.back().coords))
    return;
  std::string shown;
  for (std::size_t p = 0; p < jobs.size(); ++p) {
    CornerSet set{jobs[p]->solver, Colour(static_cast<int>(sets.size()) - 1), {}};
    if (!extract(ReadSamples(JobDir(*jobs[p])), static_cast<std::uint64_t>(plot_index) * 1024 + p,
                 &set.coords))
      continue;
    shown += (shown.empty() ? "" : ", ") + set.label;
    sets.push_back(std::move(set));
  }
  std::string vars_text;
  for (const std::string& v : chosen) vars_text += (vars_text.empty() ? "" : ", ") + v;
  CornerPlot(o, name, "corner plot of " + vars_text + ": " + pid + ", " + where, coords, sets,
             runner,
             "Corner plot of " + vars_text + " (" + pid + ", " + where + "): the " +
                 sets.front().label + " against " + (shown.empty() ? "no solver" : shown) +
                 "; 1-D KDEs on the diagonal, 50 % and 90 % highest-density contours below.",
             pid, step);
}

// ---------------------------------------------------------------------------
// (a3) Data-association hypothesis weights.

void AssociationForStep(const PlotOptions& o, const std::string& name, const std::string& pid,
                        int step, const FactorGraph& graph, const std::string& rdir,
                        const std::vector<const BenchRecord*>& jobs, Runner& runner,
                        const std::string& where) {
  bool any = false;
  for (const FactorPtr& f : graph.factors())
    any |= dynamic_cast<const DataAssociationFactor*>(f.get()) != nullptr;
  if (!any) return;
  const Layout layout = graph.MakeLayout();
  const std::vector<std::string> names = layout.ColumnNames();
  // Rows in layout order (columns matched by name).
  auto aligned = [&](const std::string& dir, Eigen::MatrixXd* out) {
    const Samples s = ReadSamples(dir);
    out->resize(s.rows.rows(), names.size());
    for (std::size_t c = 0; c < names.size(); ++c) {
      const int col = s.Column(names[c]);
      if (col < 0) return false;
      out->col(c) = s.rows.col(col);
    }
    return true;
  };
  struct Source {
    std::string label;
    std::vector<HypothesisWeights> weights;
  };
  std::vector<Source> sources;
  Eigen::MatrixXd rows;
  if (!rdir.empty() && aligned(rdir, &rows))
    sources.push_back({ReferenceCertified(rdir) ? "reference" : "reference (not certified)",
                       AssociationWeightsOfRows(graph, layout, rows)});
  for (const BenchRecord* r : jobs)
    if (aligned(JobDir(*r), &rows))
      sources.push_back({r->solver, AssociationWeightsOfRows(graph, layout, rows)});
  if (sources.empty() || sources.front().weights.empty()) return;
  const std::vector<HypothesisWeights>& factors = sources.front().weights;
  std::ostringstream data;
  data << "# factor:hypothesis";
  for (const Source& s : sources) data << " " << s.label;
  data << "\n";
  int categories = 0;
  for (std::size_t f = 0; f < factors.size(); ++f) {
    for (std::size_t h = 0; h < factors[f].observed.size(); ++h) {
      data << "\"" << factors[f].observer << "-" << factors[f].observed[h] << "\"";
      for (const Source& s : sources) {
        double w = kNaN;
        if (f < s.weights.size() && h < s.weights[f].weights.size()) w = s.weights[f].weights[h];
        data << " " << N(w);
      }
      data << "\n";
      ++categories;
    }
    if (f + 1 < factors.size()) {  // an empty category separates the factors
      data << "\"\"";
      for (std::size_t s = 0; s < sources.size(); ++s) data << " NaN";
      data << "\n";
    }
  }
  runner.Write(name + ".dat", data.str());
  std::ostringstream gp;
  gp << Header(o, name) << "set title "
     << Q("data-association hypothesis weights: " + pid + ", " + where) << "\n"
     << "set style data histograms\nset style histogram clustered gap 1\n"
     << "set style fill solid 0.85 border -1\nset boxwidth 0.9\nset yrange [0:1.05]\n"
     << "set ylabel 'posterior weight of the hypothesis'\nset xlabel 'observer - candidate "
        "landmark'\n"
     << "set xtics rotate by 30 right nomirror font '," << (categories > 24 ? 7 : 9) << "'\n"
     << "set grid ytics lc rgb '#DDDDDD'\nset key top right\nplot ";
  for (std::size_t s = 0; s < sources.size(); ++s)
    gp << (s ? ", \\\n     " : "") << Q(name + ".dat") << " using " << s + 2
       << (s == 0 ? ":xtic(1)" : "") << " lc rgb "
       << Q(s == 0 ? "#404040" : Colour(static_cast<int>(s) - 1)) << " title "
       << Q(sources[s].label);
  gp << "\n";
  std::string shown;
  for (std::size_t s = 1; s < sources.size(); ++s) shown += (s > 1 ? ", " : "") + sources[s].label;
  runner.Run(name, gp.str(),
             "Posterior weight of every data-association hypothesis (" + pid + ", " + where +
                 "), per factor (observer - candidate): " + sources.front().label + " and " +
                 (shown.empty() ? "no solver" : shown) + ", from each one's samples.",
             "association", pid, step);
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
        const int idx =
            o.max_steps == 1
                ? m - 1
                : static_cast<int>(std::lround(double(i) * (m - 1) / (o.max_steps - 1)));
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
            std::cerr << "nsfg plot: " << JobDir(*best) << "/samples.npy: missing, " << best->job_id
                      << " left out of the sample plot\n";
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
          throw InputError(first.path + ": step " + std::to_string(step) +
                           " is out of range: " + first.problem_file + " has " +
                           std::to_string(plan.num_steps()) + " step(s)");
        graph = StepGraph(problem.graph, plan, step);
      }
      const std::string suffix = SafeName(pid) + "_s" + StepName(step);
      const std::string where = step < 0 ? "the whole graph" : "step " + StepName(step);
      const std::string detail =
          pid + ", " + where + " (" + std::to_string(graph.dimension()) + "-D)";
      const std::string shown = SamplePlot(o, "samples_" + suffix, graph, problem.ground_truth,
                                           jobs, made, runner, "posterior samples: " + detail);
      PlotFile& file = runner.files.back();
      file.caption = "Posterior samples of " + detail +
                     " over the ground truth and the measurements (shared axes); panels: " + shown +
                     ".";
      file.problem_id = pid;
      file.step = step;
      // Hybrid NSFG (statistics.hybrid_prior): say which variables were not
      // on the tree prior, since their samples follow the box/Gaussian.
      for (const BenchRecord* j : jobs)
        if (j->json.contains("statistics") && j->json["statistics"].contains("hybrid_prior") &&
            j->json["statistics"]["hybrid_prior"].is_object())
          file.caption += " " + j->solver + ": hybrid prior, variable(s) " +
                          j->json["statistics"]["hybrid_prior"]
                              .value("unreached_variables", nlohmann::json())
                              .dump() +
                          " not reached by the spanning tree are on the " +
                          j->json["statistics"]["hybrid_prior"]["unreached_prior"].value(
                              "kind", std::string("?")) +
                          " prior.";
      std::string rdir;
      for (const BenchRecord* r : jobs)
        if (rdir.empty()) rdir = ReferenceDirOf(*r);
      if (!rdir.empty())
        CornerForStep(o, "corner_" + suffix, pid, step, graph, rdir, jobs, made, runner, where);
      AssociationForStep(o, "association_" + suffix, pid, step, graph, rdir, jobs, runner, where);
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

struct Anchor {
  std::string label;
  std::string problem_class;                      // "" = the all-classes plot only
  std::vector<std::pair<double, double>> points;  // (dimension, seconds)
};

std::vector<Anchor> ReadAnchors(const std::string& path) {
  std::vector<Anchor> anchors;
  if (path.empty()) return anchors;
  const nlohmann::json j = ReadJsonFile(path);
  if (!j.is_object() || !j.contains("anchors") || !j["anchors"].is_array())
    throw InputError(path + ": expected an object with an \"anchors\" array");
  for (std::size_t i = 0; i < j["anchors"].size(); ++i) {
    const nlohmann::json& a = j["anchors"][i];
    const std::string where = path + ": anchors[" + std::to_string(i) + "]";
    if (!a.is_object()) throw InputError(where + ": expected an object");
    for (const auto& [key, value] : a.items())
      if (key != "label" && key != "class" && key != "points")
        throw InputError(where + ": unknown field \"" + key + "\"");
    Anchor anchor;
    if (!a.contains("label") || !a["label"].is_string() || a["label"].get<std::string>().empty())
      throw InputError(where + ".label: expected a non-empty string");
    anchor.label = a["label"];
    if (a.contains("class")) {
      if (!a["class"].is_string()) throw InputError(where + ".class: expected a string");
      anchor.problem_class = a["class"];
    }
    if (!a.contains("points") || !a["points"].is_array() || a["points"].empty())
      throw InputError(where + ".points: expected a non-empty array of [dimension, seconds]");
    for (std::size_t k = 0; k < a["points"].size(); ++k) {
      const nlohmann::json& p = a["points"][k];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
          !(p[0].get<double>() > 0) || !(p[1].get<double>() > 0))
        throw InputError(where + ".points[" + std::to_string(k) +
                         "]: expected [dimension, seconds] with both > 0, got " + p.dump());
      anchor.points.push_back({p[0].get<double>(), p[1].get<double>()});
    }
    std::sort(anchor.points.begin(), anchor.points.end());
    anchors.push_back(std::move(anchor));
  }
  return anchors;
}

void RuntimePlot(const PlotOptions& o, const std::string& name, const std::string& title,
                 const std::vector<Series>& series, const std::vector<const Anchor*>& anchors,
                 const std::string& caption, Runner& runner) {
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
       << " using 1:2 with linespoints pt 7 ps 1 lw 1.5 lc rgb " << Q(Colour(block)) << " title "
       << Q(s.title);
    ++block;
  }
  if (block == 0) return;
  static const char* kGreys[] = {"#333333", "#777777", "#555555", "#999999"};
  for (std::size_t a = 0; a < anchors.size(); ++a) {
    data << "\n\n# anchor: " << anchors[a]->label << ": dimension seconds\n";
    for (const auto& [d, t] : anchors[a]->points) data << N(d) << " " << N(t) << "\n";
    gp << ", \\\n     " << Q(name + ".dat") << " index " << block + a
       << " using 1:2 with linespoints dt 2 lw 1.5 pt 6 ps 1.2 lc rgb " << Q(kGreys[a % 4])
       << " title " << Q(anchors[a]->label);
  }
  gp << "\n";
  runner.Write(name + ".dat", data.str());
  runner.Run(name, gp.str(), caption, "runtime");
}

void RuntimePlots(const PlotOptions& o, const std::vector<BenchRecord>& records,
                  const std::vector<Anchor>& anchors, Runner& runner) {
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
  std::vector<const Anchor*> all;
  for (const Anchor& a : anchors) all.push_back(&a);
  RuntimePlot(
      o, "runtime_vs_dimension", "solve time against dimension, all classes", overall, all,
      "Mean solve time (log scale, 95 % CI) against the problem dimension, one line per "
      "solver, over all classes" +
          std::string(anchors.empty() ? "."
                                      : "; dashed grey: anchor lines (" + o.anchors_file + ")."),
      runner);
  for (const std::string& c : classes) {
    if (class_dims[c].size() < 2) continue;
    std::vector<Series> series;
    for (const std::string& key : per_class_order[c]) series.push_back(per_class[c][key]);
    std::vector<const Anchor*> mine;
    for (const Anchor& a : anchors)
      if (a.problem_class == c) mine.push_back(&a);
    RuntimePlot(o, "runtime_vs_dimension_" + SafeName(c), "solve time against dimension: " + c,
                series, mine,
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
  struct BarPanel {
    const char* title;
    const char* ylabel;
    bool log;
    std::vector<const char*> keys;  // first present metric wins
  };
  const std::vector<BarPanel> panels = {
      {"RMSE against ground truth", "RMSE", false, {"rmse"}},
      {"solve time", "seconds", true, {"solve_seconds", "wall_seconds"}}};
  std::ostringstream gp;
  gp << Header(o, "bars") << "set multiplot layout 1,2 title "
     << Q("suite " + table.suite + ": mean and 95 % CI over the ok jobs") << "\n"
     << "set style data histograms\nset style histogram errorbars gap 1 lw 1\n"
     << "set style fill solid 0.85 border -1\nset boxwidth 0.9\n"
     << "set xtics rotate by 25 right nomirror\nset grid ytics lc rgb '#DDDDDD'\nset key top "
        "right\n";
  int drawn = 0;
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const BarPanel& panel = panels[p];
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
    runner.Write(file, data.str());
    gp << "set title " << Q(panel.title) << "\nset ylabel " << Q(panel.ylabel) << "\n";
    if (panel.log && std::isfinite(min_positive))
      gp << "set logscale y\nset yrange [" << N(min_positive / 3) << ":*]\n";
    else
      gp << "unset logscale y\nset yrange [0:*]\n";
    gp << "plot ";
    for (std::size_t s = 0; s < solvers.size(); ++s)
      gp << (s ? ", \\\n     " : "") << Q(file) << " using " << 2 + 2 * s << ":" << 3 + 2 * s
         << (s == 0 ? ":xtic(1)" : "") << " lc rgb " << Q(Colour(static_cast<int>(s))) << " title "
         << Q(solvers[s]);
    gp << "\n";
    ++drawn;
  }
  gp << "unset multiplot\n";
  if (drawn == 0) return;
  runner.Run("bars", gp.str(),
             "Mean RMSE and solve time (log scale) with 95 % CI error bars per problem group (at "
             "its last step) and solver.",
             "bars");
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
      throw InputError(path +
                       ": expected the coordinates then log_weight, log_likelihood, "
                       "log_volume columns, got " +
                       std::to_string(w.cols()) + " columns");
    const int d = static_cast<int>(w.cols()) - 3;
    std::vector<int> order;
    for (int i = 0; i < w.rows(); ++i)
      if (std::isfinite(w(i, d)) && std::isfinite(w(i, d + 1)) && std::isfinite(w(i, d + 2)))
        order.push_back(i);
    if (order.size() < 2) continue;
    // In run order: the prior volume shrinks.
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return w(a, d + 2) > w(b, d + 2); });
    double max_log_weight = -std::numeric_limits<double>::infinity();
    for (int i : order) max_log_weight = std::max(max_log_weight, w(i, d));
    double total = 0.0;
    for (int i : order) total += std::exp(w(i, d) - max_log_weight);
    std::vector<double> cumulative(order.size());
    double sum = 0.0;
    for (std::size_t k = 0; k < order.size(); ++k) {
      sum += std::exp(w(order[k], d) - max_log_weight) / total;
      cumulative[k] = sum;
    }
    // The informative part: from where the cumulative posterior mass
    // reaches 1e-4 to the end, with a margin of 10 % of that log X span.
    std::size_t first = 0;
    while (first + 1 < order.size() && cumulative[first] < 1e-4) ++first;
    const double x_start = w(order[first], d + 2), x_end = w(order.back(), d + 2);
    const double margin = std::max(0.1 * (x_start - x_end), 1e-3);
    const double x_left = x_start + margin, x_right = x_end - margin;
    std::size_t shown_from = 0;
    while (shown_from + 1 < order.size() && w(order[shown_from], d + 2) > x_left) ++shown_from;
    // log L: from its value where the informative part starts (the points
    // left of that run off the bottom) to its maximum.
    double l_lo = std::numeric_limits<double>::infinity(), l_hi = -l_lo;
    for (std::size_t k = first; k < order.size(); ++k) {
      l_lo = std::min(l_lo, w(order[k], d + 1));
      l_hi = std::max(l_hi, w(order[k], d + 1));
    }
    const double l_pad = std::max(0.05 * (l_hi - l_lo), 1e-3);
    const double log_z =
        chosen->values.count("log_evidence") ? chosen->values.at("log_evidence") : kNaN;
    double log_z_error = kNaN;
    {
      const nlohmann::json::json_pointer p("/statistics/log_evidence_error");
      if (chosen->json.contains(p) && chosen->json.at(p).is_number())
        log_z_error = chosen->json.at(p).get<double>();
    }
    const std::size_t count = order.size() - shown_from;
    const int stride = std::max<int>(1, static_cast<int>(count / 4000));
    std::ostringstream data;
    data << "# the informative part of the run (" << count << " of " << order.size()
         << " points)\n# log_volume log_likelihood weight/max cumulative_posterior_mass "
            "log_evidence_so_far\n";
    for (std::size_t k = shown_from; k < order.size(); ++k) {
      if ((k - shown_from) % stride != 0 && k + 1 != order.size()) continue;
      const int i = order[k];
      const double so_far =
          std::isfinite(log_z) ? log_z + std::log(cumulative[k]) : std::log(cumulative[k]);
      data << N(w(i, d + 2)) << " " << N(w(i, d + 1)) << " "
           << N(std::exp(w(i, d) - max_log_weight)) << " " << N(cumulative[k]) << " " << N(so_far)
           << "\n";
    }
    const std::string name = "nsrun_" + SafeName(chosen->job_id);
    runner.Write(name + ".dat", data.str());
    std::string evidence;
    if (std::isfinite(log_z)) {
      evidence = ", log Z = " + FormatSignificant(log_z, 6);
      if (std::isfinite(log_z_error)) evidence += " +- " + FormatSignificant(log_z_error, 2);
    }
    const std::string dat = Q(name + ".dat");
    std::ostringstream gp;
    gp << Header(o, name) << "set multiplot layout 3,1 title "
       << Q("nested sampling run: " + chosen->job_id + " (" + std::to_string(w.rows()) + " points" +
            evidence + "); the first " + std::to_string(shown_from) +
            " points, before the posterior bulk, are left of the axis")
       << "\nset grid lc rgb '#DDDDDD'\nset lmargin 12\nset rmargin 4\n"
       << "set xrange [" << N(x_left) << ":" << N(x_right) << "]\n"
       << "set xlabel 'log X (prior volume; the run proceeds to the right)'\n"
       << "set ylabel 'log L'\nset yrange [" << N(l_lo - l_pad) << ":" << N(l_hi + l_pad) << "]\n"
       << "unset key\n"
       << "plot " << dat << " using 1:2 with lines lw 1.5 lc rgb " << Q(Colour(0))
       << "\nset ylabel 'posterior mass'\nset yrange [0:1.05]\nset key left center\n"
       << "plot " << dat << " using 1:3 with lines lw 1.2 lc rgb " << Q(Colour(1))
       << " title 'importance weight / max', \\\n     " << dat
       << " using 1:4 with lines lw 1.5 lc rgb " << Q(Colour(2))
       << " title 'cumulative posterior mass'\n";
    if (std::isfinite(log_z)) {
      const double e = std::isfinite(log_z_error) ? log_z_error : 0.0;
      gp << "set ylabel 'log Z so far'\nset yrange [" << N(log_z - std::max(8.0, 6 * e)) << ":"
         << N(log_z + std::max(1.0, 3 * e)) << "]\nset key right bottom\n"
         << "set style fill transparent solid 0.25 noborder\n"
         << "plot " << dat << " using 1:(" << N(log_z - e) << "):(" << N(log_z + e)
         << ") with filledcurves lc rgb " << Q(Colour(3))
         << " title 'final log Z +- error', \\\n     " << N(log_z) << " with lines dt 2 lc rgb "
         << Q(Colour(3)) << " notitle, \\\n     " << dat << " using 1:5 with lines lw 1.5 lc rgb "
         << Q(Colour(5)) << " title 'evidence accumulated: log Z + log(cumulative mass)'\n";
    } else {
      gp << "set ylabel 'log evidence fraction'\nset yrange [-8:0.5]\nunset key\n"
         << "plot " << dat << " using 1:5 with lines lw 1.5 lc rgb " << Q(Colour(5)) << "\n";
    }
    gp << "unset multiplot\n";
    runner.Run(name, gp.str(),
               "Nested-sampling run of " + chosen->job_id +
                   " (from weighted.npy), clipped to its "
                   "informative part: log-likelihood, importance weights and cumulative posterior "
                   "mass, and the evidence accumulated, against the log prior volume.",
               "nsrun", chosen->problem_id, chosen->step);
  }
}

}  // namespace

std::vector<PlotFile> MakePlots(const PlotOptions& o) {
  o.Validate();
  const std::vector<BenchRecord> records = ReadBenchRecords({o.suite_dir});
  const std::vector<Anchor> anchors = ReadAnchors(o.anchors_file);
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
  RuntimePlots(o, records, anchors, runner);
  BarPlot(o, records, runner);
  NsRunPlots(o, records, runner);
  runner.RemoveStale();

  std::ostringstream index;
  index << "# Plots of suite `" << records.front().suite << "`\n\n"
        << "Written by `nsfg plot` from " << records.size()
        << " records; every PNG has its gnuplot script (NAME.gp) and data (NAME*.dat) beside "
           "it.\n\n";
  for (const PlotFile& f : runner.files)
    index << "- [" << f.png << "](" << f.png << "): " << f.caption << "\n";
  WriteFileAtomically(runner.dir + "/index.md", index.str());
  return runner.files;
}

}  // namespace nsfg
