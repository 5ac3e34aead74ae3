// Issue 11: external estimators as suite labels (bench/external_solver.h),
// problems for other programs (`nsfg export`, bench/problem_export.h) and
// the two examples in bench/examples/ (the authors' shipped runs replayed,
// the numpy particle smoother).
#include "bench/external_solver.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "bench/estimate_io.h"
#include "bench/problem_export.h"
#include "bench/suite.h"
#include "problems/fg_io.h"
#include "problems/g2o_io.h"
#include "problems/generators.h"
#include "problems/problem_file.h"
#include "results/record.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using nlohmann::json;
using testing::FreshTestDir;
using ::testing::HasSubstr;
using testing::Nsfg;
using testing::SpawnQuietNsfg;
namespace fs = std::filesystem;

std::map<std::string, json> Records(const std::string& dir) {
  std::map<std::string, json> out;
  for (const auto& e : fs::directory_iterator(dir + "/records")) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".json" || name[0] == '.') continue;
    const json r = ReadJsonFile(e.path());
    EXPECT_THAT(RecordSchemaProblems(r), ::testing::IsEmpty()) << name;
    out[r.at("job_id").get<std::string>()] = r;
  }
  return out;
}

std::string ErrorOf(const std::string& json_text) {
  try {
    ExternalSolverSpec::FromJson(json::parse(json_text), "s.solvers.x");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ExternalSolverSpec, ReadsADefinitionAndNamesEveryMistake) {
  const ExternalSolverSpec s = ExternalSolverSpec::FromJson(
      json::parse(R"({"command": ["python3", "{suite_dir}/a.py", "{problem}", "{out}"],
                      "input": "g2o", "output": "tum", "time_limit_seconds": 5})"),
      "w");
  EXPECT_EQ(s.command.size(), 4u);
  EXPECT_EQ(s.input, ExportFormat::kG2o);
  EXPECT_EQ(s.output, "tum");
  EXPECT_EQ(s.time_limit_seconds, 5.0);
  EXPECT_EQ(
      ExternalSolverSpec::FromJson(json::parse(R"({"command": ["x"], "output": "samples"})"), "w")
          .input,
      ExportFormat::kJson);
  EXPECT_THAT(ErrorOf(R"({"command": [], "output": "samples"})"), HasSubstr("s.solvers.x.command"));
  EXPECT_THAT(ErrorOf(R"({"command": ["a", 3], "output": "samples"})"), HasSubstr("command"));
  EXPECT_THAT(ErrorOf(R"({"command": ["a", "{prolbem}"], "output": "samples"})"),
              HasSubstr("unknown placeholder {prolbem}"));
  EXPECT_THAT(ErrorOf(R"({"command": ["a", "{out"], "output": "samples"})"),
              HasSubstr("without '}'"));
  EXPECT_THAT(ErrorOf(R"({"command": ["a"]})"), HasSubstr("output: missing"));
  EXPECT_THAT(ErrorOf(R"({"command": ["a"], "output": "points"})"),
              HasSubstr("expected samples, gaussian, tum or g2o, got \"points\""));
  EXPECT_THAT(ErrorOf(R"({"command": ["a"], "output": "g2o", "input": "xml"})"),
              HasSubstr("s.solvers.x.input: expected fg, g2o, toro or json"));
  EXPECT_THAT(ErrorOf(R"({"command": ["a"], "output": "g2o", "time_limit_seconds": 0})"),
              HasSubstr("time_limit_seconds: must be > 0"));
  EXPECT_THAT(ErrorOf(R"({"command": ["a"], "output": "g2o", "comand": 1})"), HasSubstr("comand"));
}

TEST(ExternalSolverSpec, ExpandsPlaceholders) {
  ExternalJobPaths p;
  p.problem = "/d/in/problem.json";
  p.out = "/d/out";
  p.suite_dir = "/s";
  p.job_id = "a.1.x.r0";
  p.step = 1;
  p.seed = 42;
  p.threads = 2;
  EXPECT_EQ(ExpandCommand({"{suite_dir}/run", "--in={problem}", "{out}/x",
                           "{step}:{seed}:{threads}", "{job_id}"},
                          p, "w"),
            (std::vector<std::string>{"/s/run", "--in=/d/in/problem.json", "/d/out/x", "1:42:2",
                                      "a.1.x.r0"}));
}

TEST(ExternalSolverSpec, SuitesRefuseAnExternalReferenceLabel) {
  const json suite = {
      {"name", "s"},
      {"solvers", {{"ext", {{"command", {"true"}}, {"output", "samples"}}}}},
      {"problems", {{{"generator", {{"kind", "range-only"}}}, {"reference", "ext"}}}}};
  try {
    ParseSuite(suite, "s.json");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("s.json.problems[0].reference: \"ext\" is an external estimator"));
  }
  const json bad = {{"name", "s"},
                    {"solvers", {{"ext", {{"command", {"x", "{nope}"}}, {"output", "samples"}}}}},
                    {"problems", {{{"generator", {{"kind", "range-only"}}}}}}};
  try {
    ParseSuite(bad, "s.json");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s.json.solvers.ext.command"));
  }
}

// A tiny pose graph (9-D) with a certified-reference label, a built-in
// solver and external labels: nsfg solve run as an external program
// (samples), the input g2o file copied back (a g2o point estimate), and
// four that must fail (exit status, no output, a malformed output, the
// time limit).
std::string WriteExternalSuite(const std::string& dir) {
  const std::string nsfg = NSFG_BINARY;
  const json solvers = {
      {"nsfg", {{"options", {{"nlive", 150}, {"dlogz", 0.1}}}}},
      {"map-laplace", json::object()},
      {"ext-map",
       {{"command",
         {"sh", "-c",
          nsfg + " solve {problem} --solver map-laplace --seed {seed} --quiet --out {out}/run && "
                 "cp {out}/run/samples.csv {out}/samples.csv"}},
        {"input", "fg"},
        {"output", "samples"}}},
      {"ext-g2o",
       {{"command", {"cp", "{problem}", "{out}/estimate.g2o"}},
        {"input", "g2o"},
        {"output", "g2o"}}},
      {"ext-timed",
       {{"command",
         {"sh", "-c",
          "cp {problem} {out}/estimate.g2o && printf '\\173\"solve_seconds\": 12.5\\175' > "
          "{out}/timing.json"}},
        {"input", "g2o"},
        {"output", "g2o"}}},
      {"ext-badtime",
       {{"command",
         {"sh", "-c",
          "cp {problem} {out}/estimate.g2o && printf '\\173\"solve_seconds\": -1\\175' > "
          "{out}/timing.json"}},
        {"input", "g2o"},
        {"output", "g2o"}}},
      {"ext-exit",
       {{"command", {"sh", "-c", "echo first >&2; echo it went wrong >&2; exit 3"}},
        {"output", "samples"}}},
      {"ext-none", {{"command", {"true"}}, {"output", "gaussian"}}},
      {"ext-bad",
       {{"command", {"sh", "-c", "echo 'X0.x,nope' > {out}/samples.csv"}}, {"output", "samples"}}},
      {"ext-slow",
       {{"command", {"sh", "-c", "echo sleeping >&2; sleep 30"}},
        {"output", "samples"},
        {"time_limit_seconds", 1}}}};
  const json suite = {
      {"name", "external"},
      {"seed", 3},
      {"solvers", solvers},
      {"reference_options", {{"nlive", 150}, {"dlogz", 0.1}}},
      {"problems",
       {{{"generator", {{"kind", "pose-graph"}, {"seed", 2}, {"params", {{"num_poses", 3}}}}},
         {"time_limit_seconds", 120}}}}};
  const std::string path = dir + "/external.json";
  std::ofstream(path) << suite.dump(1);
  return path;
}

TEST(ExternalSolvers, RunBesideBuiltInSolversAndFailAsRecords) {
  const std::string base = FreshTestDir("external");
  const std::string suite = WriteExternalSuite(base);
  const std::string dir = base + "/run";
  const auto run = Nsfg("bench " + suite + " --out " + dir + " --threads 2 --quiet");
  ASSERT_EQ(run.status, 0) << run.out;
  const auto records = Records(dir);
  ASSERT_EQ(records.size(), 10u);
  const std::string p = "pose-graph-s02.2.";
  for (const char* label : {"nsfg", "map-laplace", "ext-map", "ext-g2o"}) {
    const json& r = records.at(p + label + ".r0");
    EXPECT_EQ(r["status"], "ok") << label << ": " << r["error"];
    EXPECT_TRUE(r["metrics"]["truth"]["rmse"].is_number()) << label;
    EXPECT_TRUE(r["statistics"]["solve_seconds"].is_number()) << label;
  }
  const json& ext = records.at(p + "ext-map.r0");
  EXPECT_EQ(ext["solver"]["name"], "external");
  EXPECT_EQ(ext["statistics"]["solver_status"], "external");
  EXPECT_EQ(ext["statistics"]["estimate"], "samples");
  EXPECT_EQ(ext["solver"]["input"], "fg");
  // Its input holds no generator metadata (the seed would regenerate the truth).
  EXPECT_THAT(testing::ReadFileText(dir + "/jobs/" + p + "ext-map.r0/input/problem.fg"),
              ::testing::Not(HasSubstr("nsfg-metadata")));
  EXPECT_THAT(testing::ReadFileText(dir + "/problems/pose-graph-s02.fg"),
              HasSubstr("nsfg-metadata"));
  // The built-in map-laplace and the same solver run as an external program
  // with the job's seed on the exported step graph (initial values, not the
  // truth) give the same MAP estimate up to the optimiser's tolerance.
  const json& builtin = records.at(p + "map-laplace.r0");
  EXPECT_NEAR(ext["metrics"]["truth"]["rmse"].get<double>(),
              builtin["metrics"]["truth"]["rmse_of_samples"].get<double>(), 0.05);
  // The reference was built and certified or not; either way the status is
  // recorded for the external jobs too, and with a certified reference the
  // external samples get the same distances (with floors) as built-in jobs.
  EXPECT_TRUE(ext["metrics"]["reference_status"].is_object());
  if (ext["metrics"]["reference_status"]["certified"].get<bool>()) {
    EXPECT_TRUE(ext["metrics"]["reference"]["mmd2"].is_number());
    EXPECT_TRUE(ext["metrics"]["reference"]["sliced_w2_floor"].is_number());
  }
  const json& point = records.at(p + "ext-g2o.r0");
  EXPECT_EQ(point["statistics"]["estimate"], "point");
  EXPECT_EQ(point["metrics"]["truth"]["point"], "point");
  EXPECT_TRUE(point["metrics"]["reference"].is_null());
  // The input a command gets never holds the ground truth: its values are
  // the dead-reckoning start, written to jobs/<id>/input/.
  const Problem input = ReadProblemFile(dir + "/jobs/" + p + "ext-g2o.r0/input/problem.g2o");
  const Problem truth = ReadFgFile(dir + "/problems/pose-graph-s02.fg");
  EXPECT_NE(input.ground_truth.At("X2"), truth.ground_truth.At("X2"));

  // A command's own solve time (timing.json; printf's \173 and \175 are
  // the braces, which in the command would be placeholders) is the
  // record's solve time, the measured wall time stays beside it, and a
  // malformed one fails the job.
  EXPECT_EQ(point["statistics"]["solve_seconds_source"], "command");
  EXPECT_EQ(point["statistics"]["solve_seconds"], point["statistics"]["command_wall_seconds"]);
  const json& timed = records.at(p + "ext-timed.r0");
  EXPECT_EQ(timed["status"], "ok") << timed["error"];
  EXPECT_EQ(timed["statistics"]["solve_seconds"], 12.5);
  EXPECT_EQ(timed["statistics"]["solve_seconds_source"], "reported");
  EXPECT_LT(timed["statistics"]["command_wall_seconds"].get<double>(), 12.5);
  const json& badtime = records.at(p + "ext-badtime.r0");
  EXPECT_EQ(badtime["status"], "failed");
  EXPECT_THAT(badtime["error"].get<std::string>(),
              HasSubstr("timing.json: solve_seconds must be a finite number >= 0, got -1"));

  const json& exit = records.at(p + "ext-exit.r0");
  EXPECT_EQ(exit["status"], "failed");
  EXPECT_THAT(exit["error"].get<std::string>(),
              HasSubstr("exited with status 3; last stderr lines: first | it went wrong"));
  EXPECT_EQ(records.at(p + "ext-none.r0")["status"], "failed");
  EXPECT_THAT(records.at(p + "ext-none.r0")["error"].get<std::string>(),
              HasSubstr("gaussian.json: missing"));
  EXPECT_EQ(records.at(p + "ext-bad.r0")["status"], "failed");
  EXPECT_THAT(records.at(p + "ext-bad.r0")["error"].get<std::string>(), HasSubstr("samples.csv"));
  const json& slow = records.at(p + "ext-slow.r0");
  EXPECT_EQ(slow["status"], "timeout");
  EXPECT_THAT(slow["error"].get<std::string>(), HasSubstr("time limit of 1 s"));
  EXPECT_THAT(slow["error"].get<std::string>(), HasSubstr("last stderr lines: sleeping"));
  EXPECT_LT(slow["wall_seconds"].get<double>(), 10.0);

  // Rows of the table like any solver's.
  const auto table = Nsfg("table " + dir);
  ASSERT_EQ(table.status, 0) << table.out;
  EXPECT_THAT(table.out, HasSubstr("| ext-map |"));
  EXPECT_THAT(table.out, HasSubstr("| ext-g2o |"));
  EXPECT_THAT(table.out, HasSubstr("| ext-exit | 9 | 0 | 1 | 0 | 0 |"));
  EXPECT_THAT(table.out, HasSubstr("| ext-slow | 9 | 0 | 0 | 1 | 0 |"));
}

TEST(ExternalSolvers, ResumeAfterKill9FinishesTheExternalJobs) {
  const std::string base = FreshTestDir("external");
  const std::string suite = WriteExternalSuite(base);
  const std::string dir = base + "/killed";
  const pid_t pid = SpawnQuietNsfg({"bench", suite, "--out", dir, "--threads", "1"});
  ASSERT_GE(pid, 0);
  // kill -9 while the first external job runs (its job folder exists).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool seen = false;
  while (!seen && std::chrono::steady_clock::now() < deadline) {
    seen = fs::exists(dir + "/jobs/pose-graph-s02.2.ext-map.r0/input");
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_TRUE(seen) << "the first external job never started";
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  EXPECT_FALSE(fs::exists(dir + "/records/pose-graph-s02.2.ext-slow.r0.json"));
  const auto resumed = Nsfg("bench " + suite + " --out " + dir + " --threads 2 --resume --quiet");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  const auto records = Records(dir);
  ASSERT_EQ(records.size(), 10u);
  EXPECT_EQ(records.at("pose-graph-s02.2.ext-map.r0")["status"], "ok");
  EXPECT_EQ(records.at("pose-graph-s02.2.ext-g2o.r0")["status"], "ok");
  EXPECT_EQ(records.at("pose-graph-s02.2.ext-slow.r0")["status"], "timeout");
}

// The example suite bench/examples/sir_suite.json: the numpy particle
// smoother (two particle counts) beside nsfg and map-laplace.
TEST(ExternalExamples, NumpyParticleSmootherIsATableRow) {
  std::string python_path;
  for (const char* candidate : {"", "/usr/bin:"}) {
    if (testing::RunShell(std::string("PATH=") + candidate + "$PATH python3 -c 'import numpy'")
            .status == 0) {
      python_path = candidate;
      break;
    }
  }
  if (testing::RunShell("PATH=" + python_path + "$PATH python3 -c 'import numpy'").status != 0)
    GTEST_SKIP() << "needs python3 with numpy (apt-get install python3-numpy)";
  const std::string suite = std::string(NSFG_SOURCE_DIR) + "/bench/examples/sir_suite.json";
  const std::string dir = FreshTestDir("external") + "/sir";
  const auto run = testing::RunShell("PATH=" + python_path + "$PATH " + NSFG_BINARY + " bench " +
                                     suite + " --out " + dir + " --threads 2 --quiet");
  ASSERT_EQ(run.status, 0) << run.out;
  const auto records = Records(dir);
  for (const auto& [id, r] : records) EXPECT_EQ(r["status"], "ok") << id << ": " << r["error"];
  const json& sir = records.at("range-only-s01.2.sir.r0");
  EXPECT_EQ(sir["statistics"]["num_samples"], 20000);
  // The step's posterior is bimodal (RMSE of the mean ~21 for a correct
  // sampler): the smoother agrees with nsfg's mean, and with the certified
  // reference by C2ST (measured 0.50 against a floor of 0.49).
  EXPECT_NEAR(sir["metrics"]["truth"]["rmse"].get<double>(),
              records.at("range-only-s01.2.nsfg.r0")["metrics"]["truth"]["rmse"].get<double>(),
              5.0);
  if (sir["metrics"]["reference_status"]["certified"].get<bool>()) {
    EXPECT_LT(sir["metrics"]["reference"]["c2st"].get<double>(), 0.6);
  }
  const auto table = Nsfg("table " + dir);
  EXPECT_THAT(table.out, HasSubstr("| sir |"));
  EXPECT_THAT(table.out, HasSubstr("| sir-2k |"));
}

// The authors' own NUTS, SMC and GTSAM outputs for range-only seed1, step
// 2, replayed as external rows (bench/examples/authors_replay.json).
TEST(ExternalExamples, AuthorsShippedRunsAreTableRows) {
  NSFG_REQUIRE_SHARED_DATA();
  const std::string suite = std::string(NSFG_SOURCE_DIR) + "/bench/examples/authors_replay.json";
  const std::string dir = FreshTestDir("external") + "/authors";
  const auto run = Nsfg("bench " + suite + " --out " + dir + " --threads 2 --quiet");
  ASSERT_EQ(run.status, 0) << run.out;
  const auto records = Records(dir);
  for (const char* label : {"authors-nuts", "authors-smc", "authors-gtsam"}) {
    const json& r = records.at(std::string("ro-seed1.2.") + label + ".r0");
    EXPECT_EQ(r["status"], "ok") << label << ": " << r["error"];
    EXPECT_TRUE(r["metrics"]["truth"]["rmse"].is_number());
  }
  // NUTS sits in the true mode of the bimodal posterior (README "nsfg eval").
  EXPECT_LT(records.at("ro-seed1.2.authors-nuts.r0")["metrics"]["truth"]["rmse"].get<double>(),
            2.0);
  EXPECT_EQ(records.at("ro-seed1.2.authors-nuts.r0")["statistics"]["num_samples"], 7200);
  // The authors' recorded times of step 2 (their step_timing files) are the
  // rows' solve times; the GTSAM run ships none, so its row has the copy's.
  const json& nuts = records.at("ro-seed1.2.authors-nuts.r0")["statistics"];
  EXPECT_EQ(nuts["solve_seconds_source"], "reported");
  EXPECT_NEAR(nuts["solve_seconds"].get<double>(), 430.998, 1e-3);
  EXPECT_NEAR(records.at("ro-seed1.2.authors-smc.r0")["statistics"]["solve_seconds"].get<double>(),
              150.044, 1e-3);
  EXPECT_EQ(records.at("ro-seed1.2.authors-gtsam.r0")["statistics"]["solve_seconds_source"],
            "command");
  const auto table = Nsfg("table " + dir);
  EXPECT_THAT(table.out, HasSubstr("| authors-gtsam |"));
}

// A g2o file of optimised vertices as g2o / GTSAM write it (edges beside
// the vertices) is a point estimate; with a covariance per vertex a Gaussian.
TEST(G2oEstimate, PointGaussianAndErrorsWithTheirLines) {
  const std::string dir = FreshTestDir("g2o_estimate");
  const Layout layout({{"X0", VariableKind::kPose, Space::kSE2},
                       {"X1", VariableKind::kPose, Space::kSE2},
                       {"L3", VariableKind::kLandmark, Space::kR2}});
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  const std::string vertices =
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0.5 7\nVERTEX_XY 3 2 1\n"
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nFIX 0\n";
  const cli::Estimate point = cli::ReadEstimate(write("opt.txt", vertices), layout);
  EXPECT_EQ(point.kind, "point");
  ASSERT_TRUE(point.point);
  EXPECT_DOUBLE_EQ((*point.point)[3], 1.0);
  EXPECT_NEAR((*point.point)[5], 7.0 - 2.0 * M_PI, 1e-12);  // wrapped
  EXPECT_DOUBLE_EQ((*point.point)[7], 1.0);
  const cli::Estimate g = cli::ReadEstimate(
      write("opt.g2o", vertices +
                           "COVARIANCE_SE2 0 1 0 0 1 0 0.1\nCOVARIANCE_SE2 1 2 0.5 0 2 0 0.2\n"
                           "COVARIANCE_XY 3 3 1 3\n"),
      layout);
  EXPECT_EQ(g.kind, "gaussian");
  ASSERT_TRUE(g.gaussian);
  EXPECT_DOUBLE_EQ(g.gaussian->covariance(3, 4), 0.5);
  EXPECT_DOUBLE_EQ(g.gaussian->covariance(6, 7), 1.0);
  EXPECT_DOUBLE_EQ(g.gaussian->covariance(0, 3), 0.0);
  auto error = [&](const std::string& text) {
    try {
      cli::ReadG2oEstimate(write("bad.g2o", text), layout);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(error("VERTEX_SE2 0 0 0 0\nVERTEX_XY 3 2 1\n"),
              HasSubstr("bad.g2o: no vertex for the step's variables X1"));
  EXPECT_THAT(error(vertices + "VERTEX_SE2 7 0 0 0\n"),
              HasSubstr("bad.g2o:6: VERTEX_SE2 7 is X7, which is not a variable of the step"));
  EXPECT_THAT(error(vertices + "PARAMS_SE2OFFSET 0 0 0 0\n"),
              HasSubstr("bad.g2o:6: unknown record type \"PARAMS_SE2OFFSET\""));
  EXPECT_THAT(error(vertices + "VERTEX_SE2 1 0 0 0\n"),
              HasSubstr("bad.g2o:6: a second vertex for X1 (first on line 2)"));
  EXPECT_THAT(error(vertices + "COVARIANCE_SE2 0 1 0 0 1 0 0.1\n"),
              HasSubstr("COVARIANCE_* records for some vertices but not for X1 L3"));
  EXPECT_THAT(error(vertices + "COVARIANCE_XY 3 1 2 1\n"),
              HasSubstr("bad.g2o:6: COVARIANCE_XY 3: the covariance is not positive definite"));
  EXPECT_THAT(error("VERTEX_SE2 0 0 0 nan\n"), HasSubstr("bad.g2o:1:"));
  EXPECT_THAT(error("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"), HasSubstr("3-D record"));
}

TEST(G2oEstimate, NsfgEvalScoresAG2oFileWithAnySuffix) {
  const std::string dir = FreshTestDir("g2o_estimate");
  const Problem pg = GeneratePoseGraph(PoseGraphOptions{}, 1);
  WriteFgFile(pg, dir + "/pg.fg");
  ASSERT_EQ(Nsfg("export " + dir + "/pg.fg --format g2o --out " + dir + "/truth.txt").status, 0);
  ASSERT_EQ(
      Nsfg("solve " + dir + "/pg.fg --solver map-laplace --quiet --out " + dir + "/ref").status, 0);
  const auto r = Nsfg("eval --problem " + dir + "/pg.fg --reference " + dir + "/ref --candidate " +
                      dir + "/truth.txt --json --no-c2st");
  ASSERT_EQ(r.status, 0) << r.out;
  const json j = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_NEAR(j["candidate"]["rmse"]["rmse"].get<double>(), 0.0, 1e-12);  // the truth itself
}

TEST(Export, WritesEveryFormatThatHoldsTheGraphAndRefusesTheOthers) {
  const std::string dir = FreshTestDir("export");
  const Problem pg = GeneratePoseGraph(PoseGraphOptions{}, 1);
  WriteFgFile(pg, dir + "/pg.fg");
  const Problem ro = GenerateRangeOnly(RangeOnlyOptions{}, 1);
  WriteFgFile(ro, dir + "/ro.fg");
  for (const char* format : {"fg", "g2o", "json"}) {
    const auto r =
        Nsfg("export " + dir + "/pg.fg --format " + format + " --out " + dir + "/pg." + format);
    EXPECT_EQ(r.status, 0) << r.out;
  }
  // g2o and fg read back to the same graph.
  EXPECT_EQ(ReadProblemFile(dir + "/pg.g2o").graph.num_factors(), pg.graph.num_factors());
  const json j = ReadJsonFile(dir + "/pg.json");
  EXPECT_EQ(j["schema"], "nsfg.problem/1");
  EXPECT_EQ(j["values"], "truth");
  EXPECT_EQ(j["variables"].size(), static_cast<std::size_t>(pg.graph.num_variables()));
  EXPECT_EQ(j["factors"][0]["class"], "UnarySE2ApproximateGaussianPriorFactor");
  EXPECT_EQ(j["factors"][0]["params"]["covariance"].size(), 3u);
  EXPECT_EQ(j["factors"][1]["params"]["measurement"].size(), 3u);
  // TORO cannot hold the generated prior (its mean is not X0's value).
  const auto toro = Nsfg("export " + dir + "/pg.fg --format toro --out " + dir + "/pg.graph");
  EXPECT_EQ(toro.status, 2);
  EXPECT_THAT(
      toro.out,
      HasSubstr("factor UnarySE2ApproximateGaussianPriorFactor (X0) cannot be written to TORO"));
  EXPECT_FALSE(fs::exists(dir + "/pg.graph"));
  // A range factor cannot be written to g2o: refused, named.
  const auto g2o = Nsfg("export " + dir + "/ro.fg --step 1 --format g2o --out " + dir + "/ro.g2o");
  EXPECT_EQ(g2o.status, 2);
  EXPECT_THAT(g2o.out, HasSubstr("factor SE2R2RangeGaussianLikelihoodFactor (X0, L0) and 1 more of "
                                 "that class cannot be written to g2o"));
  const auto js = Nsfg("export " + dir + "/ro.fg --step 1 --format json --initial --seed 4 --out " +
                       dir + "/ro.json");
  ASSERT_EQ(js.status, 0) << js.out;
  const json r = ReadJsonFile(dir + "/ro.json");
  EXPECT_EQ(r["values"], "initial");
  EXPECT_EQ(r["step"], 1);
  bool range = false;
  for (const json& f : r["factors"])
    if (f["class"] == "SE2R2RangeGaussianLikelihoodFactor") {
      range = true;
      EXPECT_TRUE(f["params"]["range"].is_number());
      EXPECT_TRUE(f["params"]["sigma"].is_number());
    }
  EXPECT_TRUE(range);
  EXPECT_THAT(Nsfg("export " + dir + "/ro.fg --format xml --out x").out,
              HasSubstr("--format: expected fg, g2o, toro or json, got \"xml\""));
}

TEST(Export, ToroRoundTripOfAG2oPoseGraph) {
  // A pose graph as g2o files ship (anchored by the reader's prior): its
  // TORO export reads back to the same graph.
  const std::string dir = FreshTestDir("export");
  std::ofstream(dir + "/ring.txt")
      << "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 1.5707963\n"
         "VERTEX_SE2 2 1 1 3.14159\nEDGE_SE2 0 1 1 0 1.57 100 0 0 100 0 400\n"
         "EDGE_SE2 1 2 1 0 1.57 100 1 0 100 0 400\n"
         "EDGE_SE2 2 0 1.4 -0.1 -2.3 50 0 0 50 0 100\n";
  const auto r = Nsfg("export " + dir + "/ring.txt --format toro --out " + dir + "/ring.dat");
  ASSERT_EQ(r.status, 0) << r.out;
  const Problem a = ReadProblemFile(dir + "/ring.txt"), b = ReadProblemFile(dir + "/ring.dat");
  EXPECT_EQ(b.metadata["format"], "toro");
  ASSERT_EQ(a.graph.num_factors(), b.graph.num_factors());
  for (int i = 0; i < a.graph.num_factors(); ++i)
    EXPECT_STREQ(a.graph.factors()[i]->TypeName(), b.graph.factors()[i]->TypeName());
  // Same densities (the information goes through two inversions: ~1e-15).
  EXPECT_NEAR(a.graph.LogPosterior(a.ground_truth), b.graph.LogPosterior(a.ground_truth), 1e-9);
  Values moved = a.ground_truth;
  moved.Set("X2", Eigen::Vector3d(1.2, 0.9, 3.0));
  EXPECT_NEAR(a.graph.LogPosterior(moved), b.graph.LogPosterior(moved), 1e-9);
}

}  // namespace
}  // namespace nsfg
