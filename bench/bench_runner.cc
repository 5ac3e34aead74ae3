#include "bench/bench_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "bench/sample_metrics.h"
#include "bench/solve_output.h"
#include "bench/suite.h"
#include "metrics/distances.h"
#include "metrics/gaussian.h"
#include "metrics/rmse.h"
#include "problems/fg_io.h"
#include "problems/steps.h"
#include "results/context.h"
#include "results/npy.h"
#include "results/record.h"

namespace nsfg {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The last non-empty line of a log (the error a crashed job printed).
std::string LastLine(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  if (last.size() > 300) last = last.substr(last.size() - 300);
  return last;
}

const json& FindJob(const json& suite, const std::string& job_id) {
  for (const json& j : suite.at("jobs"))
    if (j.at("id") == job_id) return j;
  throw InputError("suite.json: no job \"" + job_id + "\"");
}

const json& FindProblem(const json& suite, const std::string& problem_id) {
  for (const json& p : suite.at("problems"))
    if (p.at("id") == problem_id) return p;
  throw InputError("suite.json: no problem \"" + problem_id + "\"");
}

json NullTruth() {
  return {{"rmse", nullptr}, {"heading_error", nullptr}, {"per_variable", nullptr}, {"nees", nullptr}};
}

json NullStatistics() {
  return {{"solver_status", nullptr}, {"solve_seconds", nullptr}, {"log_evidence", nullptr},
          {"log_evidence_error", nullptr}, {"num_samples", nullptr}, {"num_calls", nullptr},
          {"num_iterations", nullptr}, {"efficiency", nullptr}, {"ess", nullptr},
          {"rhat_max", nullptr}, {"divergences", nullptr}};
}

// Everything known about a job before it runs, with the statistics and
// metrics blocks present and null (RECORDS.md).
json BaseRecord(const json& suite, const std::string& job_id, int threads) {
  const json& job = FindJob(suite, job_id);
  const json& p = FindProblem(suite, job.at("problem"));
  const int step = job.at("step");
  const json& facts = p.at("steps").at(step);
  const std::string label = job.at("solver");
  json problem = {{"id", p.at("id")},
                  {"class", p.at("class")},
                  {"source", p.at("source")},
                  {"generator", p.at("generator")},
                  {"file", p.at("file")},
                  {"step", step},
                  {"num_steps", p.at("num_steps")},
                  {"dimension", facts.at("dimension")},
                  {"num_variables", facts.at("num_variables")},
                  {"num_factors", facts.at("num_factors")}};
  if (!p.at("source_file").is_null()) problem["source_file"] = p.at("source_file");
  return {{"schema", kRecordSchema},
          {"context", json::object()},
          {"suite", suite.at("name")},
          {"job_id", job_id},
          {"job_index", job.at("index")},
          {"problem", problem},
          {"solver",
           {{"label", label},
            {"name", suite.at("solvers").at(label).at("name")},
            {"options", job.at("options")}}},
          {"repetition", job.at("repetition")},
          {"seed", job.at("seed")},
          {"threads", threads},
          {"status", kStatusFailed},
          {"error", ""},
          {"time_limit_seconds", job.at("time_limit_seconds")},
          {"wall_seconds", nullptr},
          {"statistics", NullStatistics()},
          {"metrics", {{"truth", NullTruth()}, {"reference", nullptr}}},
          {"artifacts", {{"job_dir", "jobs/" + job_id}, {"log", "jobs/" + job_id + "/log.txt"}}}};
}

// diagnostics[a][b] as a number, or null.
json DiagnosticNumber(const json& d, std::initializer_list<const char*> path) {
  const json* at = &d;
  for (const char* k : path) {
    if (!at->is_object() || !at->contains(k)) return nullptr;
    at = &(*at)[k];
  }
  if (!at->is_number()) return nullptr;
  return NumberOrNull(at->get<double>());
}

json FirstNumber(const json& d, std::initializer_list<std::initializer_list<const char*>> paths) {
  for (const auto& p : paths) {
    json v = DiagnosticNumber(d, p);
    if (!v.is_null()) return v;
  }
  return nullptr;
}

json TruthMetrics(const SolverResult& result, const Values& truth) {
  json t = NullTruth();
  const Layout& layout = result.samples.layout;
  RmseReport rep;
  bool have = false;
  const json& d = result.diagnostics;
  if (d.contains("map") && d["map"].is_array()) {
    // MAP + Laplace: the paper's RMSE is that of the MAP point (REFERENCE.md
    // §9.1 step 4); the Laplace samples' mean is recorded beside it.
    const std::vector<double> map = d["map"].get<std::vector<double>>();
    if (static_cast<int>(map.size()) == layout.dimension()) {
      const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(map.data(), map.size());
      rep = RmseOfPoint(x, layout, truth);
      have = true;
      t["point"] = "map";
      if (d.contains("covariance_xyt")) {
        const std::vector<double> c = d["covariance_xyt"].get<std::vector<double>>();
        const int n = layout.dimension();
        if (static_cast<int>(c.size()) == n * n) {
          const Eigen::MatrixXd cov = Eigen::Map<const Eigen::MatrixXd>(c.data(), n, n).transpose();
          try {
            t["nees"] = NumberOrNull(Nees(x, cov, layout, truth).nees);
          } catch (const InputError& e) {
            t["nees_error"] = e.what();
          }
        }
      }
      if (result.samples.size() > 0) t["rmse_of_samples"] = NumberOrNull(Rmse(result.samples, truth).rmse);
    }
  }
  if (!have) {
    if (result.samples.size() == 0) return t;
    rep = Rmse(result.samples, truth);
    t["point"] = "sample-mean";
  }
  t["rmse"] = NumberOrNull(rep.rmse);
  t["heading_error"] = NumberOrNull(rep.heading_rmse_radians);
  json per = json::object();
  for (const VariableError& v : rep.variables) per[v.key] = NumberOrNull(v.translation_error);
  t["per_variable"] = per;
  return t;
}

// Reads the reference job's equal-weight samples, columns checked against
// the layout (same problem and step, so the same order).
Eigen::MatrixXd ReadReferenceSamples(const std::string& dir, const std::string& ref,
                                     const Layout& layout) {
  const std::string rdir = dir + "/jobs/" + ref;
  const json r = ReadJsonFile(rdir + "/result.json");
  const std::vector<std::string> columns = r.at("columns").get<std::vector<std::string>>();
  if (columns != layout.ColumnNames())
    throw InputError(rdir + "/result.json: its columns differ from this job's layout");
  return ReadNpy(rdir + "/samples.npy");
}

volatile sig_atomic_t g_interrupted = 0;
void OnSignal(int) { g_interrupted = 1; }

std::string Hms(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const long s = std::lround(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

struct Running {
  std::string id;
  pid_t pid = 0;
  Clock::time_point start;
  double limit = 0;
  bool killed = false;
};

}  // namespace

json RecordStatistics(const SolverResult& r) {
  const json& d = r.diagnostics;
  const bool nested = d.contains("nested_sampling");
  json s = NullStatistics();
  s["solver_status"] = ToString(r.status);
  s["message"] = r.message;
  s["solve_seconds"] = NumberOrNull(r.wall_seconds);
  s["likelihood_seconds"] = NumberOrNull(r.likelihood_seconds);
  s["log_evidence"] = r.has_evidence ? NumberOrNull(r.log_evidence) : json(nullptr);
  s["log_evidence_error"] = r.has_evidence ? NumberOrNull(r.log_evidence_error) : json(nullptr);
  s["num_samples"] = r.samples.size();
  s["num_calls"] = r.num_calls;
  s["num_iterations"] = r.num_iterations;
  s["efficiency"] = nested ? NumberOrNull(r.efficiency) : json(nullptr);
  // ESS, R-hat and divergences: nested sampling's Kish ESS of the weighted
  // points; MCMC solvers report theirs in diagnostics (MERGE: the names the
  // nuts solver uses are looked up here, first match wins).
  s["ess"] = FirstNumber(d, {{"nested_sampling", "effective_sample_size"},
                             {"nuts", "convergence", "min_bulk_ess"}, {"ess_min"}, {"ess"}});
  s["rhat_max"] = FirstNumber(d, {{"nuts", "convergence", "max_split_rhat"}, {"rhat_max"}});
  s["divergences"] = FirstNumber(d, {{"nuts", "divergences"}, {"divergences"}});
  return s;
}

json ReferenceMetrics(const FactorGraph& graph, const Eigen::MatrixXd& candidate,
                      const Eigen::MatrixXd& reference, const Layout& layout, std::uint64_t seed,
                      const std::string& reference_job) {
  json m = {{"job_id", reference_job}, {"mmd2", nullptr},   {"mmd2_floor", nullptr},
            {"energy", nullptr},       {"sliced_w2", nullptr}, {"ks_max", nullptr},
            {"c2st", nullptr},         {"c2st_floor", nullptr},
            {"association_weight_error", nullptr}, {"association_weight_error_floor", nullptr},
            {"ksd2", nullptr},         {"ksd2_reference", nullptr},
            {"candidate_num_samples", candidate.rows()},
            {"reference_num_samples", reference.rows()}};
  if (candidate.rows() < 2 || reference.rows() < 4) return m;
  DistanceOptions o;
  o.seed = seed;
  // 1000 rows per side for the O(n^2) MMD and energy sums (the library's
  // default is 2000): 4x cheaper, so the metrics stay a small part of a
  // cheap job; the noise floor is computed with the same setting.
  o.max_points = 1000;
  m["max_points"] = o.max_points;
  const SampleMetric mmd = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return Mmd(a, b, layout, o).mmd2;
  };
  m["mmd2"] = NumberOrNull(mmd(candidate, reference));
  m["mmd2_floor"] = NumberOrNull(NoiseFloor(reference, mmd, seed));
  m["energy"] = NumberOrNull(EnergyDistance(candidate, reference, layout, o));
  // sliced_w2 is the sliced Wasserstein-2 distance itself (the square root
  // of SlicedWasserstein2Squared), in embedded length units.
  m["sliced_w2"] = NumberOrNull(std::sqrt(std::max(0.0, SlicedWasserstein2Squared(candidate, reference, layout, o))));
  double ks = 0.0;
  for (const KsResult& k : MarginalKs(candidate, reference, layout)) ks = std::max(ks, k.statistic);
  m["ks_max"] = ks;
  // C2ST with 1000 rows per class (~1 s for 14-D), its floor from two
  // halves of the reference; the hidden width is capped at 256 so that
  // high-dimensional steps (Plaza1: up to 95-D) cost seconds, not minutes.
  C2stOptions c;
  c.seed = seed;
  c.max_hidden_width = 256;
  const json c2st = C2stWithFloor(candidate, reference, layout, c);
  m["c2st"] = NumberOrNull(c2st.at("accuracy").get<double>());
  m["c2st_floor"] = NumberOrNull(c2st.at("noise_floor").get<double>());
  const json weights = AssociationWeightErrorWithFloor(graph, layout, candidate, reference, seed);
  if (!weights.is_null()) {
    m["association_weight_error"] = NumberOrNull(weights.at("max_total_variation").get<double>());
    m["association_weight_error_floor"] =
        NumberOrNull(weights.at("noise_floor_max_total_variation").get<double>());
  }
  const json ksd = KsdWithFloor(graph, layout, candidate, reference, seed, o.max_points);
  if (ksd.contains("ksd2_u")) {
    m["ksd2"] = NumberOrNull(ksd.at("ksd2_u").get<double>());
    m["ksd2_reference"] = NumberOrNull(ksd.at("reference_ksd2_u").get<double>());
  }
  return m;
}

int RunBenchJob(const std::string& dir, const std::string& job_id, int threads) {
  const json suite = ReadJsonFile(dir + "/suite.json");
  json record = BaseRecord(suite, job_id, threads);
  const json& job = FindJob(suite, job_id);
  const std::string jdir = dir + "/jobs/" + job_id;
  try {
    const json& p = FindProblem(suite, job.at("problem"));
    const Problem problem = ReadFgFile(dir + "/" + p.at("file").get<std::string>());
    const StepPlan plan = PlanSteps(problem.graph);
    const int step = job.at("step");
    const FactorGraph graph = StepGraph(problem.graph, plan, step);
    const std::string name = record["solver"]["name"];
    SolverOptions o = SolverOptionsFromJson(name, job.at("options"), job_id + ": options");
    o.seed = job.at("seed").get<std::uint64_t>();
    o.threads = threads;
    record["solver"]["effective_options"] = o.ToJson();
    const SolverResult result = Solve(graph, o);
    json problem_json = {{"file", p.at("file")}, {"step", step},
                         {"num_steps", plan.num_steps()}, {"dimension", graph.dimension()},
                         {"num_variables", graph.num_variables()},
                         {"num_factors", graph.num_factors()}};
    if (problem.metadata.contains("generator")) problem_json["generator"] = problem.metadata;
    cli::WriteSolveOutput(jdir, result, problem_json, o.ToJson(), /*write_csv=*/false);
    record["statistics"] = RecordStatistics(result);
    if (result.status == SolverStatus::kFailed) {
      record["status"] = kStatusFailed;
      record["error"] = result.message.empty() ? "the solver failed" : result.message;
    } else {
      record["status"] = kStatusOk;
    }
    record["metrics"]["truth"] = TruthMetrics(result, problem.ground_truth);
    const json& ref = job.at("reference_job");
    if (ref.is_string() && result.samples.size() > 0) {
      const std::string ref_id = ref.get<std::string>();
      const std::string ref_record = RecordPath(dir, ref_id);
      if (fs::exists(ref_record) && ReadJsonFile(ref_record).value("status", "") == kStatusOk) {
        const Layout& layout = result.samples.layout;
        const Eigen::MatrixXd ref_rows = ReadReferenceSamples(dir, ref_id, layout);
        record["metrics"]["reference"] =
            ReferenceMetrics(graph, result.samples.samples, ref_rows, layout, o.seed, ref_id);
      }
    }
  } catch (const std::exception& e) {
    record["status"] = kStatusFailed;
    record["error"] = e.what();
  }
  std::error_code ec;
  fs::create_directories(jdir, ec);
  WriteFileAtomicallyUnique(jdir + "/job_record.json", record.dump(2) + "\n");
  std::cerr << job_id << ": " << record["status"].get<std::string>()
            << (record["error"].get<std::string>().empty() ? "" : " (" + record["error"].get<std::string>() + ")")
            << "\n";
  return 0;
}

int RunBench(const BenchOptions& opt) {
  if (opt.threads < 1) throw InputError("--threads: must be >= 1");
  if (opt.job_threads < 1) throw InputError("--job-threads: must be >= 1");
  if (opt.out.empty() && !opt.list) throw InputError("--out: the suite directory is required");
  int shard = opt.shard, num_shards = opt.num_shards;
  std::string shard_source = "--shard";
  if (num_shards == 0) {
    const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
    const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
    const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
    if (id && count) {
      try {
        shard = std::stoi(id) - (min ? std::stoi(min) : 0) + 1;
        num_shards = std::stoi(count);
      } catch (const std::logic_error&) {
        throw InputError("SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT: not integers");
      }
      shard_source = "SLURM_ARRAY_TASK_ID/COUNT";
      if (num_shards < 1 || shard < 1 || shard > num_shards)
        throw InputError(shard_source + ": give shard " + std::to_string(shard) + "/" +
                         std::to_string(num_shards) + ", expected 1 <= I <= N");
    } else {
      shard = num_shards = 1;
    }
  }

  const Suite suite = LoadSuite(opt.suite);
  std::vector<Problem> problems;
  std::vector<ProblemFacts> facts;
  for (const SuiteProblem& p : suite.problems) {
    problems.push_back(BuildSuiteProblem(p, opt.data_dir));
    facts.push_back(FactsOf(problems.back()));
  }
  const std::vector<Job> jobs = ExpandJobs(suite, facts);
  const json expanded = ExpandedSuiteJson(suite, facts, jobs);
  std::vector<const Job*> mine;
  for (const Job& j : jobs)
    if (ShardOf(j.problem, num_shards) == shard) mine.push_back(&j);
  if (opt.list) {
    for (const Job* j : mine) std::cout << j->id << "\n";
    return 0;
  }

  // The directory: refuse before writing anything over good results.
  const std::string dir = opt.out;
  std::error_code ec;
  for (const char* sub : {"", "/records", "/jobs", "/problems"}) {
    fs::create_directories(dir + sub, ec);
    if (ec) throw InputError(dir + sub + ": cannot create the suite directory: " + ec.message());
  }
  if (access(dir.c_str(), W_OK) != 0 || access((dir + "/records").c_str(), W_OK) != 0)
    throw InputError(dir + ": the suite directory is not writable");
  const std::string suite_path = dir + "/suite.json";
  if (fs::exists(suite_path)) {
    json existing;
    try {
      existing = ReadJsonFile(suite_path);
    } catch (const InputError& e) {
      throw InputError(std::string(e.what()) + " (refusing to write into this directory)");
    }
    if (existing != expanded)
      throw InputError(suite_path + ": written by a different suite definition (\"" +
                       existing.value("name", std::string("?")) +
                       "\"); use another --out, or remove the directory to start over");
  }
  std::map<std::string, std::string> status_before;  // job id -> record status
  for (const Job* j : mine) {
    const std::string path = RecordPath(dir, j->id);
    if (!fs::exists(path)) continue;
    try {
      status_before[j->id] = ReadJsonFile(path).value("status", std::string("?"));
    } catch (const InputError&) {
      status_before[j->id] = "unreadable";
    }
  }
  if (!opt.resume && !status_before.empty())
    throw InputError(dir + ": already holds " + std::to_string(status_before.size()) +
                     " record(s) of this suite's jobs; pass --resume to skip the finished ones "
                     "and re-run the others, or choose another --out");
  if (!fs::exists(suite_path)) WriteFileAtomicallyUnique(suite_path, expanded.dump(2) + "\n");
  for (std::size_t i = 0; i < problems.size(); ++i) {
    if (ShardOf(static_cast<int>(i), num_shards) != shard) continue;
    std::ostringstream fg;
    WriteFg(problems[i], fg);
    const std::string path = dir + "/problems/" + suite.problems[i].id + ".fg";
    if (!fs::exists(path) || ReadText(path) != fg.str()) WriteFileAtomicallyUnique(path, fg.str());
  }

  // What to run.
  std::vector<const Job*> todo;
  int skipped = 0;
  std::set<std::string> pending;
  for (const Job* j : mine) {
    auto it = status_before.find(j->id);
    if (it != status_before.end() && it->second == kStatusOk) {
      ++skipped;
      continue;
    }
    todo.push_back(j);
    pending.insert(j->id);
  }
  const std::string exe = opt.executable.empty() ? "/proc/self/exe" : opt.executable;
  const int slots = std::max(1, opt.threads / opt.job_threads);
  const bool tty = !opt.quiet && isatty(fileno(stderr));
  if (!opt.quiet)
    std::fprintf(stderr, "nsfg bench %s: %zu job(s) in shard %d/%d (%zu in the suite), %d already ok, "
                 "%zu to run, %d at a time -> %s\n",
                 suite.name.c_str(), mine.size(), shard, num_shards, jobs.size(), skipped,
                 todo.size(), slots, dir.c_str());

  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {}, old_term {};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  g_interrupted = 0;

  const json context = ContextBlock();
  const Clock::time_point t0 = Clock::now();
  std::vector<Running> running;
  std::vector<bool> started(todo.size(), false);
  int done = 0;
  std::map<std::string, int> counts;
  std::string last_line;

  auto progress = [&](const std::string& finished) {
    if (opt.quiet) return;
    const double elapsed = SecondsSince(t0);
    const double eta = done > 0 ? elapsed / done * (todo.size() - done) : NAN;
    std::string current;
    for (const Running& r : running) current += (current.empty() ? "" : ", ") + r.id;
    if (tty) {
      std::string line = "[" + std::to_string(done) + "/" + std::to_string(todo.size()) + "] " +
                         Hms(elapsed) + " elapsed, ETA " + Hms(eta) + "  " + current;
      if (line.size() > 150) line = line.substr(0, 147) + "...";
      std::fprintf(stderr, "\r%-*s", static_cast<int>(std::max<std::size_t>(line.size(), last_line.size())),
                   line.c_str());
      last_line = line;
    } else if (!finished.empty()) {
      std::fprintf(stderr, "[%d/%zu] %s  (%s elapsed, ETA %s)\n", done, todo.size(),
                   finished.c_str(), Hms(elapsed).c_str(), Hms(eta).c_str());
    }
    std::fflush(stderr);
  };

  auto finish = [&](const Running& r, int wstatus) {
    const double wall = SecondsSince(r.start);
    const std::string jdir = dir + "/jobs/" + r.id;
    json record;
    const std::string partial = jdir + "/job_record.json";
    bool have = false;
    if (!r.killed && WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0 && fs::exists(partial)) {
      try {
        record = ReadJsonFile(partial);
        have = true;
      } catch (const InputError&) {
      }
    }
    if (!have) {
      record = BaseRecord(expanded, r.id, opt.job_threads);
      if (r.killed) {
        record["status"] = kStatusTimeout;
        char limit[64];
        std::snprintf(limit, sizeof limit, "%g", r.limit);
        record["error"] = std::string("exceeded the time limit of ") + limit +
                          " s and was killed (SIGKILL)";
      } else if (WIFSIGNALED(wstatus)) {
        record["error"] = std::string("the job was killed by signal ") +
                          std::to_string(WTERMSIG(wstatus)) + " (" + strsignal(WTERMSIG(wstatus)) +
                          "); last log line: " + LastLine(jdir + "/log.txt");
      } else {
        record["error"] = "the job exited with status " +
                          std::to_string(WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1) +
                          ": " + LastLine(jdir + "/log.txt");
      }
    }
    record["context"] = context;
    record["wall_seconds"] = wall;
    // Remove what a killed job left half-written (temporary files).
    for (const auto& e : fs::directory_iterator(jdir, ec))
      if (e.path().extension() == ".tmp") fs::remove(e.path(), ec);
    WriteFileAtomicallyUnique(RecordPath(dir, r.id), record.dump(2) + "\n");
    pending.erase(r.id);
    ++done;
    const std::string status = record["status"];
    ++counts[status];
    char buf[64];
    std::snprintf(buf, sizeof buf, " %.1f s", wall);
    progress(r.id + " " + status + buf);
  };

  while (done < static_cast<int>(todo.size())) {
    if (g_interrupted) break;
    // Start ready jobs, in job order.
    for (std::size_t i = 0; i < todo.size() && static_cast<int>(running.size()) < slots; ++i) {
      if (started[i]) continue;
      const Job& j = *todo[i];
      if (!j.reference_job.empty() && pending.count(j.reference_job)) continue;
      const std::string jdir = dir + "/jobs/" + j.id;
      fs::remove_all(jdir, ec);
      for (const auto& e : fs::directory_iterator(dir + "/records", ec)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("." + j.id + ".json.", 0) == 0 && e.path().extension() == ".tmp")
          fs::remove(e.path(), ec);
      }
      fs::create_directories(jdir, ec);
      if (ec) throw InputError(jdir + ": cannot create: " + ec.message());
      const std::string log = jdir + "/log.txt";
      const std::string threads = std::to_string(opt.job_threads);
      std::fflush(nullptr);
      const pid_t parent = getpid();
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
      if (pid == 0) {
        setpgid(0, 0);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(125);
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
          dup2(fd, 1);
          dup2(fd, 2);
          close(fd);
        }
        execl(exe.c_str(), exe.c_str(), "bench-job", dir.c_str(), j.id.c_str(), "--threads",
              threads.c_str(), static_cast<char*>(nullptr));
        std::fprintf(stderr, "exec %s: %s\n", exe.c_str(), std::strerror(errno));
        _exit(127);
      }
      setpgid(pid, pid);
      running.push_back({j.id, pid, Clock::now(), j.time_limit_seconds, false});
      started[i] = true;
      progress("");
    }
    // Reap finished children, kill the ones over their limit.
    bool any = false;
    for (std::size_t k = 0; k < running.size();) {
      Running& r = running[k];
      int wstatus = 0;
      const pid_t got = waitpid(r.pid, &wstatus, WNOHANG);
      if (got == r.pid) {
        const Running copy = r;
        running.erase(running.begin() + static_cast<long>(k));
        finish(copy, wstatus);
        any = true;
        continue;
      }
      if (!r.killed && SecondsSince(r.start) > r.limit) {
        kill(-r.pid, SIGKILL);
        r.killed = true;
      }
      ++k;
    }
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(tty ? 100 : 50));
    if (tty) {
      static Clock::time_point last = Clock::now();
      if (SecondsSince(last) > 1.0) {
        progress("");
        last = Clock::now();
      }
    }
  }
  if (g_interrupted) {
    for (Running& r : running) kill(-r.pid, SIGKILL);
    for (Running& r : running) waitpid(r.pid, nullptr, 0);
    if (tty) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "nsfg bench: interrupted; %d job(s) recorded, run again with --resume\n", done);
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    return 130;
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (tty) std::fprintf(stderr, "\n");
  if (!opt.quiet)
    std::fprintf(stderr, "nsfg bench %s: %d job(s) in %s: %d ok, %d failed, %d timeout; %d skipped\n",
                 suite.name.c_str(), done, Hms(SecondsSince(t0)).c_str(), counts[kStatusOk],
                 counts[kStatusFailed], counts[kStatusTimeout], skipped);
  std::cout << "wrote " << dir << "/records (" << done << " new record(s))\n";
  return 0;
}

}  // namespace nsfg
