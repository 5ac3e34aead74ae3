#include "bench/external_solver.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "problems/json_fields.h"
#include "results/npy.h"

namespace nsfg {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::set<std::string>& PlaceholderNames() {
  static const std::set<std::string> names = {"problem", "step",   "out",      "seed",
                                              "threads", "job_id", "suite_dir"};
  return names;
}

// Replaces {name} in `arg` by value(name); throws for an unknown name or an
// unclosed brace.
template <typename Value>
std::string Substitute(const std::string& arg, const std::string& where, Value value) {
  std::string out;
  for (std::size_t i = 0; i < arg.size();) {
    if (arg[i] != '{') {
      out += arg[i++];
      continue;
    }
    const std::size_t close = arg.find('}', i);
    if (close == std::string::npos)
      throw InputError(where + ": \"" + arg +
                       "\": a '{' without '}' (placeholders: {problem}, "
                       "{step}, {out}, {seed}, {threads}, {job_id}, {suite_dir})");
    const std::string name = arg.substr(i + 1, close - i - 1);
    if (!PlaceholderNames().count(name))
      throw InputError(where + ": \"" + arg + "\": unknown placeholder {" + name +
                       "} (expected {problem}, {step}, {out}, {seed}, {threads}, {job_id} or "
                       "{suite_dir})");
    out += value(name);
    i = close + 1;
  }
  return out;
}

}  // namespace

ExternalSolverSpec ExternalSolverSpec::FromJson(const json& j, const std::string& where) {
  ExternalSolverSpec s;
  JsonFields f(j, where);
  if (!f.Has("command")) throw InputError(f.Where("command") + ": missing");
  const json& c = f.Raw("command");
  if (!c.is_array() || c.empty())
    f.Fail("command", "a non-empty list of strings (the program and its arguments)", c);
  for (const json& a : c) {
    if (!a.is_string() || a.get<std::string>().empty())
      f.Fail("command", "a non-empty list of non-empty strings", c);
    s.command.push_back(a.get<std::string>());
    Substitute(s.command.back(), f.Where("command"), [](const std::string&) { return ""; });
  }
  std::string input = "json";
  f.String("input", &input);
  try {
    s.input = ParseExportFormat(input);
  } catch (const std::invalid_argument& e) {
    throw InputError(f.Where("input") + ": " + e.what());
  }
  f.String("output", &s.output);
  if (s.output.empty())
    throw InputError(f.Where("output") + ": missing (samples, gaussian, tum or g2o)");
  if (s.output != "samples" && s.output != "gaussian" && s.output != "tum" && s.output != "g2o")
    throw InputError(f.Where("output") + ": expected samples, gaussian, tum or g2o, got \"" +
                     s.output + "\"");
  f.Double("time_limit_seconds", &s.time_limit_seconds);
  if (f.Has("time_limit_seconds") && !(s.time_limit_seconds > 0))
    throw InputError(f.Where("time_limit_seconds") + ": must be > 0");
  f.Done();
  return s;
}

std::vector<std::string> ExpandCommand(const std::vector<std::string>& command,
                                       const ExternalJobPaths& p, const std::string& where) {
  std::vector<std::string> out;
  for (const std::string& a : command)
    out.push_back(Substitute(a, where, [&](const std::string& name) -> std::string {
      if (name == "problem") return p.problem;
      if (name == "step") return std::to_string(p.step);
      if (name == "out") return p.out;
      if (name == "seed") return std::to_string(p.seed);
      if (name == "threads") return std::to_string(p.threads);
      if (name == "job_id") return p.job_id;
      return p.suite_dir;
    }));
  return out;
}

std::string LastLines(const std::string& path, int max_lines) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (line.size() > 200) line = line.substr(0, 197) + "...";
    lines.push_back(line);
    if (static_cast<int>(lines.size()) > max_lines) lines.erase(lines.begin());
  }
  std::string out;
  for (const std::string& l : lines) out += (out.empty() ? "" : " | ") + l;
  return out;
}

CommandOutcome RunExternalCommand(const std::vector<std::string>& argv, const std::string& cwd,
                                  const std::string& stdout_path, const std::string& stderr_path,
                                  int threads) {
  CommandOutcome o;
  NSFG_CHECK(!argv.empty()) << "an empty command";
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string omp = std::to_string(threads);
  // A pipe closed on exec tells the parent whether exec succeeded.
  int pipefd[2];
  if (pipe2(pipefd, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  std::fflush(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(125);
    close(pipefd[0]);
    const int in = open("/dev/null", O_RDONLY);
    const int out = open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in >= 0) dup2(in, 0);
    if (out >= 0) dup2(out, 1);
    if (err >= 0) dup2(err, 2);
    if (chdir(cwd.c_str()) != 0) {
      const int e = errno;
      (void)!write(pipefd[1], &e, sizeof e);
      _exit(127);
    }
    setenv("OMP_NUM_THREADS", omp.c_str(), 1);
    execvp(args[0], args.data());
    const int e = errno;
    (void)!write(pipefd[1], &e, sizeof e);
    _exit(127);
  }
  close(pipefd[1]);
  int child_errno = 0;
  const ssize_t got = read(pipefd[0], &child_errno, sizeof child_errno);
  close(pipefd[0]);
  int wstatus = 0;
  while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.started = got != static_cast<ssize_t>(sizeof child_errno);
  if (!o.started) {
    o.stderr_tail = "cannot run \"" + argv[0] + "\": " + std::strerror(child_errno);
    return o;
  }
  if (WIFEXITED(wstatus)) o.exit_status = WEXITSTATUS(wstatus);
  if (WIFSIGNALED(wstatus)) o.signal = WTERMSIG(wstatus);
  o.stderr_tail = LastLines(stderr_path);
  return o;
}

cli::Estimate ReadExternalOutput(const std::string& out_dir, const std::string& output,
                                 const Layout& layout) {
  auto in = [&](const std::string& name) { return out_dir + "/" + name; };
  if (output == "samples") {
    if (fs::exists(in("samples.csv"))) return cli::ReadEstimate(in("samples.csv"), layout);
    if (fs::exists(in("samples.npy"))) {
      const Eigen::MatrixXd raw = ReadNpy(in("samples.npy"));
      if (raw.cols() != layout.dimension())
        throw InputError(in("samples.npy") + ": has " + std::to_string(raw.cols()) +
                         " columns, the step has " + std::to_string(layout.dimension()) +
                         " (columns in the input's \"columns\" order)");
      if (raw.rows() < 1) throw InputError(in("samples.npy") + ": holds no samples");
      if (!raw.allFinite()) throw InputError(in("samples.npy") + ": has a non-finite number");
      SampleSet s;
      s.layout = layout;
      s.samples = raw;
      return cli::Estimate{in("samples.npy"), "samples", s, std::nullopt, std::nullopt};
    }
    if (fs::exists(in("samples.sample"))) return cli::ReadEstimate(in("samples.sample"), layout);
    throw InputError(out_dir +
                     ": no samples.csv, samples.npy or samples.sample (output \"samples\")");
  }
  if (output == "gaussian") {
    if (!fs::exists(in("gaussian.json")))
      throw InputError(in("gaussian.json") + ": missing (output \"gaussian\")");
    return cli::ReadEstimate(in("gaussian.json"), layout);
  }
  if (output == "tum") {
    if (!fs::exists(in("trajectory.tum")))
      throw InputError(in("trajectory.tum") + ": missing (output \"tum\")");
    const std::string lm = fs::exists(in("landmarks.csv")) ? in("landmarks.csv") : "";
    return cli::ReadTumEstimate(in("trajectory.tum"), lm, layout);
  }
  if (output == "g2o") {
    if (!fs::exists(in("estimate.g2o")))
      throw InputError(in("estimate.g2o") + ": missing (output \"g2o\")");
    return cli::ReadG2oEstimate(in("estimate.g2o"), layout);
  }
  throw InputError("output \"" + output + "\": expected samples, gaussian, tum or g2o");
}

std::optional<double> ReadReportedSolveSeconds(const std::string& out_dir) {
  const std::string path = out_dir + "/timing.json";
  if (!fs::exists(path)) return std::nullopt;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw InputError(path + ": not valid JSON");
  if (!j.is_object() || j.size() != 1 || !j.contains("solve_seconds"))
    throw InputError(path + ": expected {\"solve_seconds\": SECONDS} and nothing else");
  const nlohmann::json& v = j.at("solve_seconds");
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0)
    throw InputError(path + ": solve_seconds must be a finite number >= 0, got " + v.dump());
  return v.get<double>();
}

}  // namespace nsfg
