#include "bench/bench_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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

#include "bench/external_solver.h"
#include "bench/problem_export.h"
#include "bench/reference.h"
#include "bench/reference_store.h"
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
#include "results/table.h"

namespace nsfg {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

// Rows per side of the O(n^2) MMD, energy and KSD sums (the library's
// default is 2000): 4x cheaper, so the metrics stay a small part of a cheap
// job; the reference's noise floors use the same setting.
constexpr int kReferenceMaxPoints = 1000;

// C2ST with 1000 rows per class (~1 s for 14-D); the hidden width is
// capped at 256 so that high-dimensional steps (Plaza1: up to 95-D) cost
// seconds, not minutes. The floor (floors.json) uses the same options.
C2stOptions ReferenceC2stOptions() {
  C2stOptions c;
  c.max_hidden_width = 256;
  return c;
}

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
  return {
      {"rmse", nullptr}, {"heading_error", nullptr}, {"per_variable", nullptr}, {"nees", nullptr}};
}

json NullStatistics() {
  return {{"solver_status", nullptr},      {"solve_seconds", nullptr}, {"log_evidence", nullptr},
          {"log_evidence_error", nullptr}, {"num_samples", nullptr},   {"num_calls", nullptr},
          {"num_iterations", nullptr},     {"efficiency", nullptr},    {"ess", nullptr},
          {"rhat_max", nullptr},           {"divergences", nullptr},   {"hybrid_prior", nullptr}};
}

json ReferenceStatus(const std::string& rdir, const std::string& address);
std::string ReferenceDir(const std::string& dir, const std::string& address);

// Everything known about a job before it runs, with the statistics and
// metrics blocks present and null (RECORDS.md), and the job's reference
// status as DIR holds it now (metrics.reference_status).
json BaseRecord(const std::string& dir, const json& suite, const std::string& job_id, int threads) {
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
  json metrics = {{"truth", NullTruth()}, {"reference", nullptr}};
  if (job.at("reference").is_string()) {
    const std::string address = job.at("reference");
    metrics["reference_status"] = ReferenceStatus(ReferenceDir(dir, address), address);
  }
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
          {"metrics", metrics},
          {"artifacts", {{"job_dir", "jobs/" + job_id}, {"log", "jobs/" + job_id + "/log.txt"}}}};
}

json TruthMetrics(const SolverResult& result, const Values& truth) {
  json t = NullTruth();
  const Layout& layout = result.samples.layout;
  RmseReport rep;
  bool have = false;
  const json& d = result.diagnostics;
  if (d.contains("map") && d["map"].is_array()) {
    // MAP + Laplace: the paper's RMSE is that of the MAP point (docs/MODEL.md
    // §9.1); the Laplace samples' mean is recorded beside it.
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
      if (result.samples.size() > 0)
        t["rmse_of_samples"] = NumberOrNull(Rmse(result.samples, truth).rmse);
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

// Reads a reference directory's equal-weight samples, columns checked
// against the layout (same problem and step, so the same order).
Eigen::MatrixXd ReadReferenceSamples(const std::string& rdir, const Layout& layout) {
  const json r = ReadJsonFile(rdir + "/result.json");
  const std::vector<std::string> columns = r.at("columns").get<std::vector<std::string>>();
  if (columns != layout.ColumnNames())
    throw InputError(rdir + "/result.json: its columns differ from this job's layout");
  return ReadNpy(rdir + "/samples.npy");
}

const json& FindReference(const json& suite, const std::string& address) {
  for (const json& r : suite.at("references"))
    if (r.at("address") == address) return r;
  throw InputError("suite.json: no reference \"" + address + "\"");
}

std::string ReferenceDir(const std::string& dir, const std::string& address) {
  return dir + "/references/" + address;
}

// True if DIR/references/<address> is a complete reference (its
// certificate reads back and agrees with result.json) with its floors.
bool ReferenceComplete(const std::string& rdir) {
  if (!IsReferenceDirectory(rdir) || !fs::is_regular_file(rdir + "/floors.json")) return false;
  try {
    ReadCertificate(rdir);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

// metrics.reference_status of a reference directory (RECORDS.md):
// {"address", "certified", "status", "failed_checks", "error"}; status is
// "certified", "not-certified", "unconverged" (a run stopped by a budget),
// "failed" or "timeout" (the build did not finish), or "missing".
json ReferenceStatus(const std::string& rdir, const std::string& address) {
  json s = {{"address", address},
            {"certified", false},
            {"status", "missing"},
            {"failed_checks", json::array()},
            {"error", ""}};
  if (ReferenceComplete(rdir)) {
    const json cert = ReadCertificate(rdir);
    s["certified"] = cert.at("certified").get<bool>();
    s["failed_checks"] = cert.value("failed_checks", json::array());
    bool unconverged = false;
    for (const json& c : s["failed_checks"]) unconverged |= c == "converged";
    s["status"] = s["certified"].get<bool>() ? "certified"
                  : unconverged              ? "unconverged"
                                             : "not-certified";
    return s;
  }
  if (fs::is_regular_file(rdir + "/failure.json")) {
    try {
      const json f = ReadJsonFile(rdir + "/failure.json");
      s["status"] = f.value("status", std::string(kStatusFailed));
      s["error"] = f.value("error", std::string());
    } catch (const InputError& e) {
      s["status"] = kStatusFailed;
      s["error"] = e.what();
    }
    return s;
  }
  s["error"] = "the reference was not built (" + rdir + " is incomplete)";
  return s;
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
  std::string id;       // job id, or "reference <problem>.<step>"
  std::string address;  // a reference build: its address ("" for a job)
  pid_t pid = 0;
  Clock::time_point start;
  double limit = 0;
  bool killed = false;
  int lock_fd = -1;  // the task's lock (TryLockTask), released when finished
};

// Per-task lock files DIR/locks/<job id>.lock and
// DIR/locks/reference-<address>.lock, held (flock, exclusive) by the runner
// that runs the task from before it clears the task's folder until its
// record or reference is complete. Two runners on the same DIR (a
// re-submitted Slurm array, a second --resume by hand) therefore never run
// one task at the same time. flock locks belong to the open file, so the
// kernel releases them when the runner dies, however it dies: a lock file
// left by a crashed or killed runner does not block anyone. O_CLOEXEC keeps
// the lock out of the child processes (a task's child is killed with its
// runner anyway, PR_SET_PDEATHSIG). Returns the locked descriptor, or -1 if
// another process holds the lock. Throws InputError if the lock file cannot
// be created.
int TryLockTask(const std::string& dir, const std::string& name) {
  const std::string path = dir + "/locks/" + name + ".lock";
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(path + ": cannot create the lock file: " + std::strerror(errno));
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    close(fd);
    if (err == EWOULDBLOCK) return -1;
    throw InputError(path + ": cannot lock: " + std::strerror(err));
  }
  return fd;
}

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
  // ESS, R-hat and divergences: the solvers' typed convergence fields
  // (solvers/solver.h; NaN / -1 = not measured, null here).
  s["ess"] = NumberOrNull(r.effective_sample_size);
  s["rhat_max"] = NumberOrNull(r.max_rhat);
  s["divergences"] =
      r.divergences >= 0 ? NumberOrNull(static_cast<double>(r.divergences)) : json(nullptr);
  // Hybrid NSFG: the variables the spanning tree cannot reach and their prior
  // (null otherwise; nsfg table prints a footnote).
  if (d.contains("prior") && d["prior"].value("hybrid", false))
    s["hybrid_prior"] = {{"unreached_variables", d["prior"]["unreached_variables"]},
                         {"unreached_prior", d["prior"]["unreached_prior"]}};
  return s;
}

namespace {

// What a reference metric is computed from.
struct ReferenceMetricInput {
  const FactorGraph& graph;
  const Eigen::MatrixXd& candidate;
  const Eigen::MatrixXd& reference;
  const json& floors;  // the reference's floors.json
  const Layout& layout;
  std::uint64_t seed;
  DistanceOptions distance;  // seed and max_points set
};

// The computation of every reference metric of TableMetrics()
// (results/table.h), by key; a value is a number or null.
const std::map<std::string, json (*)(const ReferenceMetricInput&)>& ReferenceMetricComputations() {
  static const std::map<std::string, json (*)(const ReferenceMetricInput&)> computations = {
      {"mmd2",
       [](const ReferenceMetricInput& in) {
         return NumberOrNull(Mmd(in.candidate, in.reference, in.layout, in.distance).mmd2);
       }},
      {"energy",
       [](const ReferenceMetricInput& in) {
         return NumberOrNull(EnergyDistance(in.candidate, in.reference, in.layout, in.distance));
       }},
      // The sliced Wasserstein-2 distance itself (the square root of
      // SlicedWasserstein2Squared), in embedded length units.
      {"sliced_w2",
       [](const ReferenceMetricInput& in) {
         return NumberOrNull(std::sqrt(std::max(
             0.0, SlicedWasserstein2Squared(in.candidate, in.reference, in.layout, in.distance))));
       }},
      {"ks_max",
       [](const ReferenceMetricInput& in) {
         double ks = 0.0;
         for (const KsResult& k : MarginalKs(in.candidate, in.reference, in.layout))
           ks = std::max(ks, k.statistic);
         return json(ks);
       }},
      {"c2st",
       [](const ReferenceMetricInput& in) {
         C2stOptions c = ReferenceC2stOptions();
         c.seed = in.seed;
         return NumberOrNull(C2st(in.candidate, in.reference, in.layout, c).accuracy);
       }},
      {"association_weight_error",
       [](const ReferenceMetricInput& in) {
         return json(MaxAssociationTotalVariation(in.graph, in.layout, in.candidate, in.reference));
       }},
      // Needs the kernel's length scale of the reference's floors.
      {"ksd2",
       [](const ReferenceMetricInput& in) {
         if (!in.floors.contains("ksd_length_scale") || !in.floors["ksd_length_scale"].is_number())
           return json(nullptr);
         return json(KsdOfCandidate(in.graph, in.layout, in.candidate,
                                    in.floors["ksd_length_scale"].get<double>(), in.seed,
                                    kReferenceMaxPoints));
       }},
  };
  return computations;
}

}  // namespace

json ReferenceMetrics(const FactorGraph& graph, const Eigen::MatrixXd& candidate,
                      const Eigen::MatrixXd& reference, const json& floors, const Layout& layout,
                      std::uint64_t seed, const std::string& address) {
  auto floor = [&](const std::string& key) {
    return floors.contains(key) && floors[key].is_number() ? floors[key] : json(nullptr);
  };
  json m = {{"address", address},
            {"certified", true},
            {"candidate_num_samples", candidate.rows()},
            {"reference_num_samples", reference.rows()},
            {"max_points", kReferenceMaxPoints}};
  // Every reference metric of the one list, null until computed, with its
  // floor beside it.
  std::vector<std::string> keys;
  for (const TableMetric& t : TableMetrics()) {
    if (!IsReferenceMetric(t)) continue;
    NSFG_CHECK(ReferenceMetricComputations().count(t.key))
        << "reference metric " << t.key << " has no computation";
    keys.push_back(t.key);
    m[t.key] = nullptr;
    if (!t.floor.empty()) m[t.floor] = floor(t.floor);
  }
  if (candidate.rows() < 2 || reference.rows() < 4) return m;
  ReferenceMetricInput in{graph, candidate, reference, floors, layout, seed, DistanceOptions()};
  in.distance.seed = seed;
  in.distance.max_points = kReferenceMaxPoints;
  for (const std::string& key : keys) m[key] = ReferenceMetricComputations().at(key)(in);
  return m;
}

int RunBenchReference(const std::string& dir, const std::string& address, int threads) {
  if (address.size() != 64 || address.find_first_not_of("0123456789abcdef") != std::string::npos)
    throw InputError("reference address \"" + address + "\" is not 64 hex digits");
  const json suite = ReadJsonFile(dir + "/suite.json");
  const json& entry = FindReference(suite, address);
  const std::string rdir = ReferenceDir(dir, address);
  std::error_code ec;
  fs::create_directories(rdir, ec);
  try {
    const json& p = FindProblem(suite, entry.at("problem"));
    const Problem problem = ReadFgFile(dir + "/" + p.at("file").get<std::string>());
    const StepPlan plan = PlanSteps(problem.graph);
    const int step = entry.at("step");
    const FactorGraph graph = StepGraph(problem.graph, plan, step);
    const std::string where =
        entry.at("problem").get<std::string>() + "." + std::to_string(step) + ".reference: options";
    ReferenceOptions o = SuiteReferenceOptions(entry.at("solver"), entry.at("solver_options"),
                                               entry.at("seed").get<std::uint64_t>(),
                                               entry.at("time_limit_seconds").get<double>(), where);
    o.threads = threads;
    // The address must describe what is built (the suite.json was written
    // by this program version, so this only fails on a hand-edited file).
    const std::string sha = GraphSha256(graph, problem.ground_truth);
    if (ReferenceAddress(sha, ReferenceAddressOptions(o)) != address)
      throw InputError(dir + "/suite.json: reference " + address +
                       " does not match its problem, step and options (edited by hand?)");
    o.progress = [](const std::string& message) { std::cerr << "reference: " << message << "\n"; };
    const Reference ref = BuildReference(graph, o);
    // The floors first: certificate.json (written last by
    // WriteReferenceDirectory) then implies that floors.json exists.
    const Layout& layout = ref.pooled.samples.layout;
    json floors = ReferenceFloors(graph, layout, ref.pooled.samples.samples, o.seed,
                                  kReferenceMaxPoints, ReferenceC2stOptions());
    floors["c2st_max_hidden_width"] = ReferenceC2stOptions().max_hidden_width;
    WriteFileAtomicallyUnique(rdir + "/floors.json", floors.dump(2) + "\n");
    json problem_json = {{"file", p.at("file")},
                         {"step", step},
                         {"num_steps", plan.num_steps()},
                         {"dimension", graph.dimension()},
                         {"num_variables", graph.num_variables()},
                         {"num_factors", graph.num_factors()},
                         {"graph_sha256", sha},
                         {"suite_problem", p.at("id")},
                         {"address", address}};
    if (problem.metadata.contains("generator")) problem_json["generator"] = problem.metadata;
    WriteReferenceDirectory(rdir, ref, problem_json, ReferenceAddressOptions(o));
    std::cerr << "reference " << address << ": " << (ref.certified ? "certified" : "NOT CERTIFIED");
    for (const std::string& c : ref.FailedChecks()) std::cerr << " " << c;
    std::cerr << "\n";
  } catch (const std::exception& e) {
    WriteFileAtomicallyUnique(rdir + "/failure.json",
                              json{{"status", kStatusFailed}, {"error", e.what()}}.dump(2) + "\n");
    std::cerr << "reference " << address << ": failed (" << e.what() << ")\n";
  }
  return 0;
}

namespace {

// The record's `metrics.reference` of a job's samples, if its reference is
// certified (the status is recorded either way).
void AddReferenceMetrics(const std::string& dir, const json& job, const FactorGraph& graph,
                         const SampleSet& samples, std::uint64_t seed, json* record) {
  const json& ref = job.at("reference");
  if (!ref.is_string()) return;
  const std::string address = ref.get<std::string>();
  const std::string rdir = ReferenceDir(dir, address);
  const json status = ReferenceStatus(rdir, address);
  (*record)["metrics"]["reference_status"] = status;
  if (status.at("certified").get<bool>() && samples.size() > 0) {
    const Eigen::MatrixXd ref_rows = ReadReferenceSamples(rdir, samples.layout);
    const json floors = ReadJsonFile(rdir + "/floors.json");
    (*record)["metrics"]["reference"] =
        ReferenceMetrics(graph, samples.samples, ref_rows, floors, samples.layout, seed, address);
  }
}

// Draws of a Gaussian estimate stand for it in the reference metrics and
// plots (as `nsfg eval` scores a Gaussian).
constexpr int kGaussianDraws = 5000;

// An external label's job (bench/external_solver.h); fills `record`.
// Throws InputError / std::exception for what is recorded as `failed`.
void RunExternalJob(const std::string& dir, const json& job, const json& p, const std::string& jdir,
                    int threads, const std::string& suite_dir, json* record) {
  const std::string job_id = job.at("id");
  const ExternalSolverSpec spec =
      ExternalSolverSpec::FromJson(job.at("options"), job_id + ": options");
  const Problem problem = ReadFgFile(dir + "/" + p.at("file").get<std::string>());
  const StepPlan plan = PlanSteps(problem.graph);
  const int step = job.at("step");
  const std::uint64_t seed = job.at("seed").get<std::uint64_t>();
  Problem input;
  input.graph = StepGraph(problem.graph, plan, step);
  input.ground_truth = InitialValues(input.graph, seed);
  // No generator metadata either: its kind, parameters and seed would let a
  // program regenerate the ground truth.
  input.metadata = json::object();
  const Layout layout(input.graph.variables());
  std::error_code ec;
  const fs::path abs = fs::absolute(jdir, ec);
  const std::string input_dir = (abs / "input").string(), out_dir = (abs / "output").string();
  fs::create_directories(input_dir, ec);
  fs::create_directories(out_dir, ec);
  ExternalJobPaths paths;
  paths.problem = input_dir + "/problem" + ExportFormatSuffix(spec.input);
  paths.out = out_dir;
  paths.suite_dir = suite_dir;
  paths.job_id = job_id;
  paths.step = step;
  paths.seed = seed;
  paths.threads = threads;
  WriteProblemExport(input, spec.input, ExportValues::kInitial, step, paths.problem);
  const std::vector<std::string> argv = ExpandCommand(spec.command, paths, job_id + ": command");
  (*record)["solver"]["command"] = argv;
  (*record)["solver"]["input"] = ExportFormatName(spec.input);
  (*record)["solver"]["output"] = spec.output;
  std::cerr << job_id << ": running";
  for (const std::string& a : argv) std::cerr << " " << a;
  std::cerr << std::endl;
  const CommandOutcome run = RunExternalCommand(argv, abs.string(), jdir + "/command_stdout.txt",
                                                jdir + "/command_stderr.txt", threads);
  json statistics = NullStatistics();
  statistics["solver_status"] = "external";
  statistics["solve_seconds"] = run.wall_seconds;
  statistics["solve_seconds_source"] = "command";
  statistics["command_wall_seconds"] = run.wall_seconds;
  statistics["command_exit_status"] =
      run.started && run.signal == 0 ? json(run.exit_status) : json(nullptr);
  (*record)["statistics"] = statistics;
  const std::string tail = run.stderr_tail.empty() ? "" : "; last stderr lines: " + run.stderr_tail;
  if (!run.started) throw InputError("the command did not start: " + run.stderr_tail);
  if (run.signal != 0)
    throw InputError("the command was killed by signal " + std::to_string(run.signal) + " (" +
                     strsignal(run.signal) + ")" + tail);
  if (run.exit_status != 0)
    throw InputError("the command exited with status " + std::to_string(run.exit_status) + tail);
  cli::Estimate estimate;
  std::optional<double> reported;
  try {
    estimate = ReadExternalOutput(out_dir, spec.output, layout);
    reported = ReadReportedSolveSeconds(out_dir);
  } catch (const InputError& e) {
    throw InputError(std::string("the command's output: ") + e.what() + tail);
  }
  if (reported) {
    (*record)["statistics"]["solve_seconds"] = *reported;
    (*record)["statistics"]["solve_seconds_source"] = "reported";
  }
  // The estimate as a SolverResult, so that result.json, samples.npy, the
  // truth metrics and the plots treat it as any solve.
  SolverResult result;
  result.solver = kExternalSolverName;
  result.status = SolverStatus::kConverged;
  result.seed = seed;
  result.wall_seconds = run.wall_seconds;
  result.samples.layout = layout;
  result.diagnostics = {{"external",
                         {{"command", argv},
                          {"output", spec.output},
                          {"estimate", estimate.kind},
                          {"file", estimate.path}}}};
  std::string point = "sample-mean";
  if (estimate.kind == "samples") {
    result.samples = *estimate.samples;
  } else if (estimate.kind == "gaussian") {
    const cli::GaussianEstimate& g = *estimate.gaussian;
    result.samples.samples = cli::DrawGaussian(g, layout, kGaussianDraws, seed);
    const Eigen::MatrixXd cov_rows = g.covariance.transpose();  // row-major below
    result.diagnostics["map"] = std::vector<double>(g.mean.data(), g.mean.data() + g.mean.size());
    result.diagnostics["covariance_xyt"] =
        std::vector<double>(cov_rows.data(), cov_rows.data() + cov_rows.size());
    point = "gaussian-mean";
  } else {
    const Eigen::VectorXd& x = *estimate.point;
    result.samples.samples = x.transpose();
    result.diagnostics["map"] = std::vector<double>(x.data(), x.data() + x.size());
    point = "point";
  }
  json problem_json = {{"file", p.at("file")},
                       {"step", step},
                       {"num_steps", plan.num_steps()},
                       {"dimension", input.graph.dimension()},
                       {"num_variables", input.graph.num_variables()},
                       {"num_factors", input.graph.num_factors()}};
  cli::WriteSolveOutput(jdir, result, problem_json, job.at("options"), /*write_csv=*/false);
  (*record)["statistics"]["num_samples"] = result.samples.size();
  (*record)["statistics"]["estimate"] = estimate.kind;
  json truth = TruthMetrics(result, problem.ground_truth);
  truth["point"] = point;
  if (estimate.kind == "point") truth.erase("rmse_of_samples");
  (*record)["metrics"]["truth"] = truth;
  (*record)["status"] = kStatusOk;
  // A point has no distribution to compare (reference metrics stay null,
  // their status is recorded).
  SampleSet samples = result.samples;
  if (estimate.kind == "point") samples.samples.resize(0, layout.dimension());
  AddReferenceMetrics(dir, job, input.graph, samples, seed, record);
}

// Writes the job's record into its folder (atomically) and reports its
// status on stderr; the job process's exit status is 0 whatever the record
// says (the runner reads the record).
int FinishJobRecord(const std::string& jdir, const std::string& job_id, const json& record) {
  std::error_code ec;
  fs::create_directories(jdir, ec);
  WriteFileAtomicallyUnique(jdir + "/job_record.json", record.dump(2) + "\n");
  const std::string error = record.at("error").get<std::string>();
  std::cerr << job_id << ": " << record.at("status").get<std::string>()
            << (error.empty() ? "" : " (" + error + ")") << "\n";
  return 0;
}

}  // namespace

int RunBenchJob(const std::string& dir, const std::string& job_id, int threads,
                const std::string& suite_dir) {
  // The id becomes DIR/jobs/<id>/ and DIR/records/<id>.json.
  if (!IsSafePathComponent(job_id, kMaxJobIdLength))
    throw InputError("job id \"" + job_id + "\" is not a safe path component");
  const json suite = ReadJsonFile(dir + "/suite.json");
  json record = BaseRecord(dir, suite, job_id, threads);
  const json& job = FindJob(suite, job_id);
  const std::string jdir = dir + "/jobs/" + job_id;
  if (record["solver"]["name"] == kExternalSolverName) {
    try {
      RunExternalJob(dir, job, FindProblem(suite, job.at("problem")), jdir, threads, suite_dir,
                     &record);
    } catch (const std::exception& e) {
      record["status"] = kStatusFailed;
      record["error"] = e.what();
    }
    return FinishJobRecord(jdir, job_id, record);
  }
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
    json problem_json = {{"file", p.at("file")},
                         {"step", step},
                         {"num_steps", plan.num_steps()},
                         {"dimension", graph.dimension()},
                         {"num_variables", graph.num_variables()},
                         {"num_factors", graph.num_factors()}};
    if (problem.metadata.contains("generator")) problem_json["generator"] = problem.metadata;
    cli::WriteSolveOutput(jdir, result, problem_json, o.ToJson(), /*write_csv=*/false);
    record["statistics"] = RecordStatistics(result);
    if (result.status == SolverStatus::kFailed) {
      record["status"] = kStatusFailed;
      record["error"] = result.message.empty() ? "the solver failed" : result.message;
    } else if (IsBudgetStop(result.status)) {
      // Never "ok": the numbers below describe an unfinished run.
      record["status"] = kStatusUnconverged;
      record["error"] = std::string(
                            "the solver stopped at a budget before converging (solver "
                            "status ") +
                        ToString(result.status) + ")" +
                        (result.message.empty() ? "" : ": " + result.message);
    } else {
      record["status"] = kStatusOk;
    }
    record["metrics"]["truth"] = TruthMetrics(result, problem.ground_truth);
    const json& ref = job.at("reference");
    if (ref.is_string()) {
      const std::string address = ref.get<std::string>();
      const std::string rdir = ReferenceDir(dir, address);
      const json status = ReferenceStatus(rdir, address);
      record["metrics"]["reference_status"] = status;
      if (status.at("certified").get<bool>() && result.samples.size() > 0) {
        const Layout& layout = result.samples.layout;
        const Eigen::MatrixXd ref_rows = ReadReferenceSamples(rdir, layout);
        const json floors = ReadJsonFile(rdir + "/floors.json");
        record["metrics"]["reference"] = ReferenceMetrics(graph, result.samples.samples, ref_rows,
                                                          floors, layout, o.seed, address);
      }
    }
  } catch (const std::exception& e) {
    record["status"] = kStatusFailed;
    record["error"] = e.what();
  }
  return FinishJobRecord(jdir, job_id, record);
}

std::string SuiteDirectory(const std::string& suite) {
  std::error_code ec;
  const std::vector<std::string> names = BuiltinSuiteNames();
  if (std::find(names.begin(), names.end(), suite) != names.end())
    return fs::absolute(".", ec).lexically_normal().string();
  fs::path parent = fs::absolute(suite, ec).parent_path();
  return parent.lexically_normal().string();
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
  const std::vector<SuiteReference> references = ExpandReferences(suite, facts);
  const json expanded = ExpandedSuiteJson(suite, facts, jobs, references);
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
  for (const char* sub : {"", "/records", "/jobs", "/problems", "/references", "/locks"}) {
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
  std::map<std::string, std::string> status_before;        // job id -> record status
  std::map<std::string, fs::file_time_type> mtime_before;  // job id -> its record's mtime
  for (const Job* j : mine) {
    const std::string path = RecordPath(dir, j->id);
    if (!fs::exists(path)) continue;
    mtime_before[j->id] = fs::last_write_time(path, ec);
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

  // What to run: the shard's references that are not complete (a complete
  // one is never rebuilt: it is content-addressed), and the jobs that are
  // not ok or whose reference is rebuilt. A reference runs before the jobs
  // of its (problem, step), which wait for it.
  struct Task {
    std::string id;       // job id, or "reference <problem>.<step>"
    std::string address;  // reference builds only
    const Job* job = nullptr;
    double limit = 0.0;
  };
  std::map<std::string, const SuiteReference*> to_build;  // address -> reference
  for (const SuiteReference& r : references)
    if (ShardOf(r.problem, num_shards) == shard && !ReferenceComplete(ReferenceDir(dir, r.address)))
      to_build[r.address] = &r;
  std::vector<Task> todo;
  int skipped = 0, num_jobs_todo = 0;
  std::set<std::string> pending, pending_references;
  for (const Job* j : mine) {
    const bool rebuild = to_build.count(j->reference_address) > 0;
    if (rebuild && !pending_references.count(j->reference_address)) {
      const SuiteReference& r = *to_build.at(j->reference_address);
      // The reference stops itself at its time limit (status time_limit,
      // not certified); the kill is for a build that hangs after it.
      todo.push_back({"reference " + suite.problems[r.problem].id + "." + std::to_string(r.step),
                      r.address, nullptr, 1.2 * r.time_limit_seconds + 60.0});
      pending_references.insert(r.address);
    }
    auto it = status_before.find(j->id);
    if (!rebuild && it != status_before.end() && it->second == kStatusOk) {
      ++skipped;
      continue;
    }
    todo.push_back({j->id, "", j, j->time_limit_seconds});
    pending.insert(j->id);
    ++num_jobs_todo;
  }
  const std::string exe = opt.executable.empty() ? "/proc/self/exe" : opt.executable;
  const std::string suite_dir = SuiteDirectory(opt.suite);
  const int slots = std::max(1, opt.threads / opt.job_threads);
  const bool tty = !opt.quiet && isatty(fileno(stderr));
  if (!opt.quiet)
    std::fprintf(stderr,
                 "nsfg bench %s: %zu job(s) in shard %d/%d (%zu in the suite), %d already ok, "
                 "%d to run, %zu reference(s) to build, %d at a time -> %s\n",
                 suite.name.c_str(), mine.size(), shard, num_shards, jobs.size(), skipped,
                 num_jobs_todo, pending_references.size(), slots, dir.c_str());

  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {
  }, old_term{};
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
      std::fprintf(stderr, "\r%-*s",
                   static_cast<int>(std::max<std::size_t>(line.size(), last_line.size())),
                   line.c_str());
      last_line = line;
    } else if (!finished.empty()) {
      std::fprintf(stderr, "[%d/%zu] %s  (%s elapsed, ETA %s)\n", done, todo.size(),
                   finished.c_str(), Hms(elapsed).c_str(), Hms(eta).c_str());
    }
    std::fflush(stderr);
  };

  int num_records = 0;
  int elsewhere = 0;  // tasks another runner on DIR completed while we waited
  auto finish_reference = [&](const Running& r, int wstatus) {
    const double wall = SecondsSince(r.start);
    const std::string rdir = ReferenceDir(dir, r.address);
    if (!ReferenceComplete(rdir) && (r.killed || !WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0 ||
                                     !fs::is_regular_file(rdir + "/failure.json"))) {
      std::string status = kStatusFailed, error;
      char limit[64];
      std::snprintf(limit, sizeof limit, "%g", r.limit);
      if (r.killed)
        status = kStatusTimeout,
        error = std::string("exceeded the time limit of ") + limit + " s and was killed (SIGKILL)";
      else if (WIFSIGNALED(wstatus))
        error = std::string("killed by signal ") + std::to_string(WTERMSIG(wstatus)) + " (" +
                strsignal(WTERMSIG(wstatus)) + "); last log line: " + LastLine(rdir + "/log.txt");
      else
        error = "exited with status " +
                std::to_string(WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1) + ": " +
                LastLine(rdir + "/log.txt");
      WriteFileAtomicallyUnique(rdir + "/failure.json",
                                json{{"status", status}, {"error", error}}.dump(2) + "\n");
    }
    for (const auto& e : fs::directory_iterator(rdir, ec))
      if (e.path().extension() == ".tmp") fs::remove(e.path(), ec);
    pending_references.erase(r.address);
    if (r.lock_fd >= 0) close(r.lock_fd);
    ++done;
    const json status = ReferenceStatus(rdir, r.address);
    ++counts["reference " + status.at("status").get<std::string>()];
    char buf[64];
    std::snprintf(buf, sizeof buf, " %.1f s", wall);
    progress(r.id + " " + status.at("status").get<std::string>() + buf);
  };

  auto finish = [&](const Running& r, int wstatus) {
    if (!r.address.empty()) return finish_reference(r, wstatus);
    ++num_records;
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
      record = BaseRecord(dir, expanded, r.id, opt.job_threads);
      if (r.killed) {
        record["status"] = kStatusTimeout;
        char limit[64];
        std::snprintf(limit, sizeof limit, "%g", r.limit);
        record["error"] =
            std::string("exceeded the time limit of ") + limit + " s and was killed (SIGKILL)";
        // An external command's last words.
        const std::string tail = LastLines(jdir + "/command_stderr.txt");
        if (!tail.empty())
          record["error"] = record["error"].get<std::string>() + "; last stderr lines: " + tail;
      } else if (WIFSIGNALED(wstatus)) {
        record["error"] = std::string("the job was killed by signal ") +
                          std::to_string(WTERMSIG(wstatus)) + " (" + strsignal(WTERMSIG(wstatus)) +
                          "); last log line: " + LastLine(jdir + "/log.txt");
      } else {
        record["error"] = "the job exited with status " +
                          std::to_string(WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1) + ": " +
                          LastLine(jdir + "/log.txt");
      }
    }
    record["context"] = context;
    record["wall_seconds"] = wall;
    // Remove what a killed job left half-written (temporary files).
    for (const auto& e : fs::directory_iterator(jdir, ec))
      if (e.path().extension() == ".tmp") fs::remove(e.path(), ec);
    WriteFileAtomicallyUnique(RecordPath(dir, r.id), record.dump(2) + "\n");
    if (r.lock_fd >= 0) close(r.lock_fd);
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
      const Task& task = todo[i];
      if (task.job && pending_references.count(task.job->reference_address)) continue;
      const bool is_reference = !task.address.empty();
      const std::string jdir =
          is_reference ? ReferenceDir(dir, task.address) : dir + "/jobs/" + task.id;
      // Another runner on DIR holds the task: try again later. Once we hold
      // it, a task that runner completed meanwhile is done (not re-run).
      const int lock_fd = TryLockTask(dir, is_reference ? "reference-" + task.address : task.id);
      if (lock_fd < 0) continue;
      bool done_elsewhere = false;
      if (is_reference) {
        done_elsewhere = ReferenceComplete(jdir);
      } else {
        const std::string path = RecordPath(dir, task.id);
        const auto before = mtime_before.find(task.id);
        done_elsewhere = fs::exists(path) && (before == mtime_before.end() ||
                                              fs::last_write_time(path, ec) != before->second);
      }
      if (done_elsewhere) {
        close(lock_fd);
        started[i] = true;
        ++done;
        ++elsewhere;
        if (is_reference) {
          pending_references.erase(task.address);
        } else {
          pending.erase(task.id);
        }
        progress(task.id + " done by another runner");
        continue;
      }
      fs::remove_all(jdir, ec);
      if (!is_reference)
        for (const auto& e : fs::directory_iterator(dir + "/records", ec)) {
          const std::string n = e.path().filename().string();
          if (n.rfind("." + task.id + ".json.", 0) == 0 && e.path().extension() == ".tmp")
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
        if (is_reference)
          execl(exe.c_str(), exe.c_str(), "bench-reference", dir.c_str(), task.address.c_str(),
                "--threads", threads.c_str(), static_cast<char*>(nullptr));
        else
          execl(exe.c_str(), exe.c_str(), "bench-job", dir.c_str(), task.id.c_str(), "--threads",
                threads.c_str(), "--suite-dir", suite_dir.c_str(), static_cast<char*>(nullptr));
        std::fprintf(stderr, "exec %s: %s\n", exe.c_str(), std::strerror(errno));
        _exit(127);
      }
      setpgid(pid, pid);
      running.push_back({task.id, task.address, pid, Clock::now(), task.limit, false, lock_fd});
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
    std::fprintf(stderr, "nsfg bench: interrupted; %d job(s) recorded, run again with --resume\n",
                 num_records);
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    return 130;
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (tty) std::fprintf(stderr, "\n");
  if (!opt.quiet)
    std::fprintf(stderr,
                 "nsfg bench %s: %d job(s) in %s: %d ok, %d failed, %d timeout, %d unconverged; "
                 "%d skipped, %d done by another runner; references: %d certified, %d not "
                 "certified, %d unconverged, %d failed, %d timeout\n",
                 suite.name.c_str(), num_records, Hms(SecondsSince(t0)).c_str(), counts[kStatusOk],
                 counts[kStatusFailed], counts[kStatusTimeout], counts[kStatusUnconverged], skipped,
                 elsewhere, counts["reference certified"], counts["reference not-certified"],
                 counts["reference unconverged"], counts["reference failed"],
                 counts["reference timeout"]);
  std::cout << "wrote " << dir << "/records (" << num_records << " new record(s))\n";
  return 0;
}

}  // namespace nsfg
