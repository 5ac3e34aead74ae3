// `nsfg bench` end to end: the smoke suite's records against RECORDS.md,
// failure and timeout recording, bad input, determinism, and a run killed
// mid-way (SIGKILL) and resumed.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "problems/fg_io.h"
#include "results/record.h"
#include "tests/common/no_non_finite.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::FreshTestDir;
using testing::ReadFileText;

namespace fs = std::filesystem;
using nlohmann::json;
using testing::Nsfg;
using testing::SpawnQuietNsfg;

std::map<std::string, json> RecordsById(const std::string& dir) {
  std::map<std::string, json> out;
  for (const json& r : ReadRecords(dir)) out[r["job_id"]] = r;
  return out;
}

std::vector<std::string> TmpFiles(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().extension() == ".tmp") out.push_back(e.path());
  return out;
}

std::set<std::string> ListJobs(const std::string& args) {
  const auto run = Nsfg("bench " + args + " --list");
  EXPECT_EQ(run.status, 0) << run.out;
  std::set<std::string> ids;
  std::istringstream in(run.out);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ids.insert(line);
  return ids;
}

// The numbers of a record that must not depend on when or where it ran.
json Deterministic(const json& r) {
  json s = r["statistics"];
  s.erase("solve_seconds");
  s.erase("likelihood_seconds");
  s.erase("command_wall_seconds");  // an external command's wall time
  return {
      {"seed", r["seed"]}, {"status", r["status"]}, {"statistics", s}, {"metrics", r["metrics"]}};
}

void ExpectSmokeRecordsValid(const std::string& dir) {
  const auto records = RecordsById(dir);
  const std::set<std::string> expected = ListJobs("smoke");
  std::set<std::string> got;
  for (const auto& [id, r] : records) got.insert(id);
  EXPECT_EQ(got, expected);
  for (const auto& [id, r] : records) {
    EXPECT_THAT(RecordSchemaProblems(r), ::testing::IsEmpty()) << id;
    EXPECT_EQ(r["schema"], kRecordSchema);
    EXPECT_EQ(r["status"], "ok") << id << ": " << r["error"];
    EXPECT_EQ(r["suite"], "smoke");
    EXPECT_TRUE(r["context"].contains("git_commit") || !r["context"].empty());
    EXPECT_TRUE(r["metrics"]["truth"]["rmse"].is_number()) << id;
    EXPECT_TRUE(
        fs::exists(dir + "/" + r["artifacts"]["job_dir"].get<std::string>() + "/result.json"));
    EXPECT_TRUE(fs::exists(dir + "/" + r["problem"]["file"].get<std::string>()));
    const std::string label = r["solver"]["label"];
    if (label == "nsfg") {
      EXPECT_TRUE(r["statistics"]["log_evidence"].is_number());
      EXPECT_TRUE(r["statistics"]["ess"].is_number());
    }
    // Every job (the reference label's included) is compared with its
    // step's reference under references/<address>/ and records its status.
    const json& status = r["metrics"]["reference_status"];
    ASSERT_TRUE(status.is_object()) << id;
    const std::string address = status["address"];
    const std::string rdir = dir + "/references/" + address;
    ASSERT_TRUE(fs::is_regular_file(rdir + "/certificate.json")) << id;
    ASSERT_TRUE(fs::is_regular_file(rdir + "/floors.json")) << id;
    const json cert = ReadJsonFile(rdir + "/certificate.json");
    EXPECT_EQ(status["certified"], cert["certified"]) << id;
    EXPECT_EQ(status["failed_checks"], cert["failed_checks"]) << id;
    if (cert["certified"].get<bool>()) {
      ASSERT_TRUE(r["metrics"]["reference"].is_object()) << id;
      EXPECT_EQ(r["metrics"]["reference"]["address"], address);
      EXPECT_EQ(r["metrics"]["reference"]["certified"], true);
      for (const char* k : {"mmd2", "mmd2_floor", "energy", "sliced_w2", "ks_max", "c2st",
                            "c2st_floor", "ksd2", "ksd2_reference"})
        EXPECT_TRUE(r["metrics"]["reference"][k].is_number()) << id << " " << k;
      // The floors are the reference's, computed once (floors.json).
      const json floors = ReadJsonFile(rdir + "/floors.json");
      EXPECT_EQ(r["metrics"]["reference"]["mmd2_floor"], floors["mmd2_floor"]);
      EXPECT_EQ(r["metrics"]["reference"]["c2st_floor"], floors["c2st_floor"]);
      EXPECT_GE(r["metrics"]["reference"]["c2st"].get<double>(), 0.0);
      EXPECT_LE(r["metrics"]["reference"]["c2st"].get<double>(), 1.0);
      // No data-association factor in the smoke problems.
      EXPECT_TRUE(r["metrics"]["reference"]["association_weight_error"].is_null());
    } else {
      EXPECT_TRUE(r["metrics"]["reference"].is_null()) << id;
      EXPECT_FALSE(status["failed_checks"].empty()) << id;
    }
    if (label == "map-laplace") {
      EXPECT_TRUE(r["metrics"]["truth"]["nees"].is_number()) << id;
      EXPECT_TRUE(r["statistics"]["efficiency"].is_null());
    } else {
      EXPECT_TRUE(r["metrics"]["truth"]["nees"].is_null());
    }
  }
  EXPECT_THAT(TmpFiles(dir), ::testing::IsEmpty());
  // One reference per (problem, step), all complete.
  const json suite = ReadJsonFile(dir + "/suite.json");
  EXPECT_EQ(suite["references"].size(), 3u);
  for (const json& ref : suite["references"])
    EXPECT_TRUE(fs::is_regular_file(dir + "/references/" + ref["address"].get<std::string>() +
                                    "/certificate.json"))
        << ref["problem"];
}

// The reference directories of a suite directory by certificate outcome.
std::vector<std::string> ReferenceDirs(const std::string& dir, bool certified) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir + "/references"))
    if (ReadJsonFile(e.path().string() + "/certificate.json")["certified"] == certified)
      out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(BenchCli, SmokeSuiteRecordsFollowTheSchemaAndAreDeterministic) {
  const std::string dir = FreshTestDir("nsfg_bench");
  const auto run = Nsfg("bench smoke --out " + dir + "/a --threads 2 --quiet");
  ASSERT_EQ(run.status, 0) << run.out;
  ExpectSmokeRecordsValid(dir + "/a");
  // No NaN or infinity reaches a record or a table (issue 12).
  EXPECT_EQ(testing::ExpectNoNonFiniteRecords(dir + "/a"), ListJobs("smoke").size());
  for (const char* format : {"md", "csv", "latex"}) {
    const auto t = Nsfg("table " + dir + "/a --format " + format);
    EXPECT_EQ(t.status, 0) << t.out;
    testing::ExpectNoNonFiniteText(t.out, std::string("the smoke table (") + format + ")");
  }
  const json suite = ReadJsonFile(dir + "/a/suite.json");
  EXPECT_EQ(suite["name"], "smoke");
  EXPECT_EQ(suite["jobs"].size(), ListJobs("smoke").size());
  // Same seeds and thread count -> the same statistics and metrics (for
  // every solver; map-laplace's Ceres and smc also depend on the solver
  // thread count, nested sampling does not).
  const auto again = Nsfg("bench smoke --out " + dir + "/b --threads 2 --quiet");
  ASSERT_EQ(again.status, 0) << again.out;
  const auto a = RecordsById(dir + "/a"), b = RecordsById(dir + "/b");
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [id, r] : a) EXPECT_EQ(Deterministic(r), Deterministic(b.at(id))) << id;
  // Without --resume an existing result is not overwritten.
  const std::string before = ReadFileText(dir + "/a/records/" + a.begin()->first + ".json");
  const auto refused = Nsfg("bench smoke --out " + dir + "/a --quiet");
  EXPECT_EQ(refused.status, 2) << refused.out;
  EXPECT_THAT(refused.out, ::testing::HasSubstr("--resume"));
  EXPECT_EQ(ReadFileText(dir + "/a/records/" + a.begin()->first + ".json"), before);
  // --resume with everything ok runs nothing and rewrites nothing.
  const auto resumed = Nsfg("bench smoke --out " + dir + "/a --resume");
  EXPECT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_THAT(resumed.out, ::testing::HasSubstr("0 to run, 0 reference(s) to build"));
  EXPECT_EQ(ReadFileText(dir + "/a/records/" + a.begin()->first + ".json"), before);

  // The smoke suite exercises both outcomes: a certified reference gives
  // its jobs reference metrics; an uncertified one (range-only-s02's,
  // starved of calls on purpose) gives none, and the table says why (the
  // wording for a certificate that fails a statistical check is checked in
  // tests/results/table_test.cc).
  const std::vector<std::string> certified = ReferenceDirs(dir + "/a", true);
  const std::vector<std::string> uncertified = ReferenceDirs(dir + "/a", false);
  ASSERT_FALSE(certified.empty());
  ASSERT_FALSE(uncertified.empty());
  const auto table = Nsfg("table " + dir + "/a");
  ASSERT_EQ(table.status, 0) << table.out;
  EXPECT_THAT(table.out, ::testing::HasSubstr("Reference metrics missing"));
  EXPECT_THAT(table.out, ::testing::HasSubstr("range-only-s02 step 2: the reference is unconverged "
                                              "(failed checks: converged)"));
  for (const std::string& u : uncertified)
    EXPECT_THAT(table.out, ::testing::HasSubstr(fs::path(u).filename().string().substr(0, 12)));
  for (const std::string& c : certified)
    EXPECT_THAT(
        table.out,
        ::testing::Not(::testing::HasSubstr(fs::path(c).filename().string().substr(0, 12))));

  // --resume after deleting one job's record re-runs that job only and
  // rebuilds no reference (complete references are kept: same mtime).
  std::map<std::string, fs::file_time_type> ref_mtimes;
  for (const auto& e : fs::directory_iterator(dir + "/a/references"))
    ref_mtimes[e.path()] = fs::last_write_time(e.path().string() + "/certificate.json");
  std::string victim;
  for (const auto& [id, r] : a)
    if (r["solver"]["label"] == "map-laplace") victim = id;
  ASSERT_FALSE(victim.empty());
  fs::remove(dir + "/a/records/" + victim + ".json");
  const auto rerun = Nsfg("bench smoke --out " + dir + "/a --resume");
  ASSERT_EQ(rerun.status, 0) << rerun.out;
  EXPECT_THAT(rerun.out, ::testing::HasSubstr("1 to run, 0 reference(s) to build"));
  for (const auto& [path, t] : ref_mtimes)
    EXPECT_EQ(fs::last_write_time(path + "/certificate.json"), t) << path << " was rebuilt";
  EXPECT_EQ(Deterministic(ReadJsonFile(dir + "/a/records/" + victim + ".json")),
            Deterministic(a.at(victim)));

  // nsfg eval: a reference directory's certificate status is shown; an
  // uncertified one is refused unless --allow-uncertified; a plain solve
  // directory is "a single run".
  const json job = a.at(victim);
  const std::string problem = dir + "/a/" + job["problem"]["file"].get<std::string>();
  const std::string step = std::to_string(job["problem"]["step"].get<int>());
  const std::string cand = dir + "/a/jobs/" + victim;
  const std::string ref_dir =
      dir + "/a/references/" + job["metrics"]["reference_status"]["address"].get<std::string>();
  const std::string eval = "eval --problem " + problem + " --step " + step + " --candidate " +
                           cand + " --no-c2st --max-points 300 --reference ";
  const bool victim_certified = job["metrics"]["reference_status"]["certified"].get<bool>();
  for (const std::string& u : uncertified) {
    // The uncertified reference of another problem is refused before its
    // layout is checked.
    const auto refused = Nsfg(eval + u);
    EXPECT_EQ(refused.status, 2) << refused.out;
    EXPECT_THAT(refused.out, ::testing::HasSubstr("not certified (failed checks: "));
    EXPECT_THAT(refused.out, ::testing::HasSubstr("--allow-uncertified"));
  }
  const auto own =
      Nsfg(eval + ref_dir + (victim_certified ? "" : " --allow-uncertified") + " --json");
  ASSERT_EQ(own.status, 0) << own.out;
  const json own_json = json::parse(own.out);
  EXPECT_EQ(own_json["reference"]["certificate"]["reference_directory"], true);
  EXPECT_EQ(own_json["reference"]["certificate"]["certified"], victim_certified);
  const auto text = Nsfg(eval + ref_dir + (victim_certified ? "" : " --allow-uncertified"));
  ASSERT_EQ(text.status, 0) << text.out;
  EXPECT_THAT(text.out, ::testing::HasSubstr(victim_certified ? "certified reference"
                                                              : "reference NOT certified"));
  const std::string single = dir + "/a/jobs/" + a.begin()->first;
  const auto plain = Nsfg(
      "eval --problem " + dir + "/a/" + a.begin()->second["problem"]["file"].get<std::string>() +
      " --step " + std::to_string(a.begin()->second["problem"]["step"].get<int>()) +
      " --candidate " + single + " --no-c2st --max-points 300 --reference " + single);
  ASSERT_EQ(plain.status, 0) << plain.out;
  EXPECT_THAT(plain.out, ::testing::HasSubstr("reference not certified (a single run)"));
}

TEST(BenchCli, BudgetStoppedJobsAreUnconvergedAndStarvedReferencesGiveNoMetrics) {
  const std::string dir = FreshTestDir("nsfg_bench");
  // nsfg with 300 likelihood calls cannot reach dlogz; the reference of
  // range-only-s02 is starved the same way (only its reference_options).
  const json suite = json::parse(R"({
    "name": "starved", "seed": 6,
    "solvers": {"nsfg": {"options": {"nlive": 100}},
                "starved": {"name": "nsfg", "options": {"nlive": 100, "max_calls": 300}},
                "map-laplace": {"options": {"map_laplace": {"num_samples": 300}}}},
    "problems": [
      {"generator": {"kind": "range-only", "seed": 2, "params": {"num_poses": 3}},
       "solvers": ["nsfg", "starved", "map-laplace"],
       "reference_options": {"max_calls": 300}}]})");
  WriteFileAtomically(dir + "/suite.json", suite.dump(2));
  const std::string out = dir + "/out";
  const auto run = Nsfg("bench " + dir + "/suite.json --out " + out + " --threads 2");
  ASSERT_EQ(run.status, 0) << run.out;
  const auto r = RecordsById(out);
  ASSERT_EQ(r.size(), 3u) << run.out;
  for (const auto& [id, rec] : r)
    EXPECT_THAT(RecordSchemaProblems(rec), ::testing::IsEmpty()) << id;
  const json& starved = r.at("range-only-s02.2.starved.r0");
  EXPECT_EQ(starved["status"], "unconverged");
  EXPECT_EQ(starved["statistics"]["solver_status"], "max_calls");
  EXPECT_THAT(starved["error"].get<std::string>(), ::testing::HasSubstr("max_calls"));
  EXPECT_TRUE(starved["metrics"]["truth"]["rmse"].is_number());  // statistics kept
  EXPECT_EQ(r.at("range-only-s02.2.nsfg.r0")["status"], "ok");
  // The reference: complete but not certified (a run stopped by its budget).
  const json& ml = r.at("range-only-s02.2.map-laplace.r0");
  EXPECT_EQ(ml["status"], "ok");
  EXPECT_TRUE(ml["metrics"]["reference"].is_null());
  const json& status = ml["metrics"]["reference_status"];
  EXPECT_EQ(status["certified"], false);
  EXPECT_EQ(status["status"], "unconverged");
  EXPECT_THAT(status["failed_checks"], ::testing::Contains("converged"));
  const std::string rdir = out + "/references/" + status["address"].get<std::string>();
  EXPECT_EQ(ReadJsonFile(rdir + "/certificate.json")["certified"], false);
  // The table: an unconverged column and list, and the footnote.
  const auto table = Nsfg("table " + out);
  ASSERT_EQ(table.status, 0) << table.out;
  EXPECT_THAT(table.out, ::testing::HasSubstr("| unconverged |"));
  EXPECT_THAT(table.out, ::testing::HasSubstr("| `range-only-s02.2.starved.r0` | unconverged |"));
  EXPECT_THAT(table.out, ::testing::HasSubstr("range-only-s02 step 2: the reference is unconverged "
                                              "(failed checks: converged"));
  EXPECT_THAT(table.out, ::testing::HasSubstr("1 unconverged"));
  // --resume re-runs the unconverged job only; the reference is kept.
  const auto mtime = fs::last_write_time(rdir + "/certificate.json");
  const std::string ok_before = ReadFileText(out + "/records/range-only-s02.2.nsfg.r0.json");
  const auto resumed = Nsfg("bench " + dir + "/suite.json --out " + out + " --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_THAT(resumed.out, ::testing::HasSubstr("1 to run, 0 reference(s) to build"));
  EXPECT_EQ(fs::last_write_time(rdir + "/certificate.json"), mtime);
  EXPECT_EQ(ReadFileText(out + "/records/range-only-s02.2.nsfg.r0.json"), ok_before);
  EXPECT_EQ(ReadJsonFile(out + "/records/range-only-s02.2.starved.r0.json")["status"],
            "unconverged");
  // nsfg eval refuses that reference directory unless told otherwise.
  const std::string eval =
      "eval --problem " + out + "/problems/range-only-s02.fg --step 2 --candidate " + out +
      "/jobs/range-only-s02.2.nsfg.r0 --no-c2st --max-points 300 --reference " + rdir;
  const auto refused = Nsfg(eval);
  EXPECT_EQ(refused.status, 2) << refused.out;
  EXPECT_THAT(refused.out, ::testing::HasSubstr("not certified (failed checks: converged"));
  const auto allowed = Nsfg(eval + " --allow-uncertified");
  EXPECT_EQ(allowed.status, 0) << allowed.out;
  EXPECT_THAT(allowed.out, ::testing::HasSubstr("reference NOT certified"));
}

TEST(BenchCli, KilledRunResumesWithoutLossOrDuplicates) {
  const std::string base = FreshTestDir("nsfg_bench");
  const std::string dir = base + "/suite";
  const pid_t pid = SpawnQuietNsfg({"bench", "smoke", "--out", dir, "--threads", "1"});
  ASSERT_GE(pid, 0);
  // Kill the runner as soon as the first record exists.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  std::map<std::string, std::string> before;
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir + "/records", ec))
      if (e.path().extension() == ".json") before[e.path().filename()] = "";
    if (!before.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_FALSE(before.empty()) << "no record appeared";
  // What was finished before the kill, byte for byte and by time.
  std::map<std::string, fs::file_time_type> mtimes;
  before.clear();
  for (const auto& e : fs::directory_iterator(dir + "/records"))
    if (e.path().extension() == ".json") {
      before[e.path().filename()] = ReadFileText(e.path());
      mtimes[e.path().filename()] = fs::last_write_time(e.path());
    }
  const std::size_t total = ListJobs("smoke").size();
  ASSERT_LT(before.size(), total) << "the run finished before it was killed";
  std::this_thread::sleep_for(std::chrono::milliseconds(50));

  const auto resumed = Nsfg("bench smoke --out " + dir + " --threads 2 --resume --quiet");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  ExpectSmokeRecordsValid(dir);  // every job exactly once (one file per id), all ok, no *.tmp
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir + "/records"))
    n += e.path().extension() == ".json";
  EXPECT_EQ(n, total);
  for (const auto& [name, text] : before) {
    EXPECT_EQ(ReadFileText(dir + "/records/" + name), text) << name << " was rewritten";
    EXPECT_EQ(fs::last_write_time(dir + "/records/" + name), mtimes[name]) << name;
  }
  // The job set equals a fresh full run's, with the same numbers.
  const std::string fresh = base + "/fresh";
  ASSERT_EQ(Nsfg("bench smoke --out " + fresh + " --threads 2 --quiet").status, 0);
  const auto a = RecordsById(dir), b = RecordsById(fresh);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [id, r] : a) {
    ASSERT_TRUE(b.count(id)) << id;
    EXPECT_EQ(Deterministic(r), Deterministic(b.at(id))) << id;  // 1 solver thread both
  }
}

TEST(BenchCli, FailuresAndTimeoutsAreRecordedAndTheSuiteGoesOn) {
  const std::string dir = FreshTestDir("nsfg_bench");
  // A graph without any prior: the NSFG spanning tree cannot be built.
  WriteFileAtomically(dir + "/no_prior.fg",
                      "Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 1 0 0\n"
                      "Factor SE2RelativeGaussianLikelihoodFactor X0 X1 1 0 0 covariance "
                      "0.01 0 0 0 0.01 0 0 0 0.0004\n");
  const json suite = json::parse(R"({
    "name": "failures", "seed": 3,
    "solvers": {
      "nsfg": {"options": {"nlive": 100}},
      "slow": {"name": "nsfg", "options": {"nlive": 20000, "dlogz": 1e-4}},
      "nuts": {"options": {"nuts": {"chains": 2, "tune": 200, "draws": 200}}},
      "map-laplace": {"options": {"map_laplace": {"num_samples": 200}}}},
    "problems": [
      {"file": "no_prior.fg", "solvers": ["nsfg", "map-laplace"]},
      {"generator": {"kind": "range-only", "seed": 2},
       "solvers": ["nsfg", "nuts", "map-laplace"]},
      {"id": "slow", "generator": {"kind": "range-only", "seed": 2},
       "solvers": ["slow"], "time_limit_seconds": 1.5}]})");
  WriteFileAtomically(dir + "/suite.json", suite.dump(2));
  const auto run = Nsfg("bench " + dir + "/suite.json --out " + dir + "/out --threads 2");
  ASSERT_EQ(run.status, 0) << run.out;
  const auto r = RecordsById(dir + "/out");
  ASSERT_EQ(r.size(), 6u) << run.out;
  for (const auto& [id, rec] : r)
    EXPECT_THAT(RecordSchemaProblems(rec), ::testing::IsEmpty()) << id;
  const json& no_prior = r.at("no_prior.1.nsfg.r0");
  EXPECT_EQ(no_prior["status"], "failed");
  EXPECT_THAT(no_prior["error"].get<std::string>(), ::testing::HasSubstr("prior"));
  EXPECT_TRUE(no_prior["metrics"]["truth"]["rmse"].is_null());
  EXPECT_TRUE(no_prior["statistics"]["num_samples"].is_null());
  const json& slow = r.at("slow.3.slow.r0");
  EXPECT_EQ(slow["status"], "timeout");
  EXPECT_THAT(slow["error"].get<std::string>(), ::testing::HasSubstr("time limit"));
  EXPECT_GE(slow["wall_seconds"].get<double>(), 1.5);
  EXPECT_LT(slow["wall_seconds"].get<double>(), 30.0);
  const json& nuts = r.at("range-only-s02.3.nuts.r0");
  EXPECT_EQ(nuts["status"], "ok") << nuts["error"];
  EXPECT_TRUE(nuts["statistics"]["rhat_max"].is_number());
  EXPECT_TRUE(nuts["statistics"]["divergences"].is_number());
  // The suite went on: the other jobs finished.
  EXPECT_EQ(r.at("range-only-s02.3.nsfg.r0")["status"], "ok");
  EXPECT_EQ(r.at("range-only-s02.3.map-laplace.r0")["status"], "ok");
  // Its reference was built (certified or not, the status says which).
  const json& ml_status = r.at("range-only-s02.3.map-laplace.r0")["metrics"]["reference_status"];
  EXPECT_TRUE(ml_status["status"] == "certified" || ml_status["status"] == "not-certified")
      << ml_status;
  EXPECT_EQ(r.at("range-only-s02.3.map-laplace.r0")["metrics"]["reference"].is_object(),
            ml_status["certified"].get<bool>());
  // The problem without a prior: its reference build failed, and says so.
  const json& np_status = r.at("no_prior.1.map-laplace.r0")["metrics"]["reference_status"];
  EXPECT_EQ(np_status["status"], "failed");
  EXPECT_THAT(np_status["error"].get<std::string>(), ::testing::HasSubstr("prior"));
  EXPECT_THAT(TmpFiles(dir + "/out"), ::testing::IsEmpty());
  // --resume re-runs exactly the failed and timed-out jobs.
  const std::string ok_before = ReadFileText(dir + "/out/records/range-only-s02.3.nsfg.r0.json");
  const auto resumed = Nsfg("bench " + dir + "/suite.json --out " + dir + "/out --resume");
  EXPECT_EQ(resumed.status, 0) << resumed.out;
  const int failed = 1 /*slow*/ + 2 /*no_prior*/;
  EXPECT_THAT(resumed.out, ::testing::HasSubstr(std::to_string(failed) + " to run"));
  EXPECT_EQ(ReadFileText(dir + "/out/records/range-only-s02.3.nsfg.r0.json"), ok_before);
}

// The pids of running `nsfg bench-job <dir> ...` processes (from /proc).
std::vector<pid_t> JobProcesses(const std::string& dir) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = ReadFileText(e.path().string() + "/cmdline");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    if (cmd.find("bench-job " + dir + " ") != std::string::npos) out.push_back(std::stoi(name));
  }
  return out;
}

TEST(BenchCli, ACrashedJobIsRecordedAsFailed) {
  const std::string dir = FreshTestDir("nsfg_bench");
  const json suite = json::parse(R"({
    "name": "crash", "seed": 4,
    "solvers": {"nsfg": {"options": {"nlive": 100}},
                "slow": {"name": "nsfg", "options": {"nlive": 20000, "dlogz": 1e-4}}},
    "problems": [{"generator": {"kind": "range-only", "seed": 2}, "solvers": ["nsfg", "slow"],
                  "time_limit_seconds": 120}]})");
  WriteFileAtomically(dir + "/suite.json", suite.dump());
  const std::string out = dir + "/out";
  const pid_t runner = SpawnQuietNsfg({"bench", dir + "/suite.json", "--out", out});
  ASSERT_GE(runner, 0);
  // Wait for the slow job's process, then crash it from outside.
  const std::string slow = "range-only-s02.3.slow.r0";
  std::vector<pid_t> pids;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(out + "/records/range-only-s02.3.nsfg.r0.json")) pids = JobProcesses(out);
    if (!pids.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(pids.size(), 1u);
  kill(pids[0], SIGSEGV);
  int status = 0;
  waitpid(runner, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const json r = ReadJsonFile(out + "/records/" + slow + ".json");
  EXPECT_EQ(r["status"], "failed");
  EXPECT_THAT(r["error"].get<std::string>(), ::testing::HasSubstr("killed by signal 11"));
  EXPECT_THAT(RecordSchemaProblems(r), ::testing::IsEmpty());
  EXPECT_THAT(TmpFiles(out), ::testing::IsEmpty());
}

TEST(BenchCli, BadInputExitsTwoAndWritesNothing) {
  const std::string dir = FreshTestDir("nsfg_bench");
  auto expect_bad = [&](const std::string& args, const std::string& text) {
    const auto run = Nsfg(args);
    EXPECT_EQ(run.status, 2) << args << "\n" << run.out;
    EXPECT_THAT(run.out, ::testing::HasSubstr(text)) << args;
  };
  expect_bad("bench nosuchsuite --out " + dir + "/x", "unknown suite \"nosuchsuite\"");
  expect_bad("bench smoke", "--out");
  EXPECT_FALSE(fs::exists(dir + "/x"));
  expect_bad("bench smoke --out " + dir + "/x --shard 0/0", "--shard");
  expect_bad("bench smoke --out " + dir + "/x --shard 3/2", "--shard");
  EXPECT_FALSE(fs::exists(dir + "/x"));
  WriteFileAtomically(dir + "/bad.json", R"({"name": "bad", "solvers": {"nsfg": {}},
    "problems": [{"generator": {"kind": "range-only", "params": {"num_poses": 3}}, "step": 2}]})");
  expect_bad("bench " + dir + "/bad.json --out " + dir + "/x", "problems[0].step: unknown field");
  WriteFileAtomically(dir + "/broken.json", "{\"name\": \"bad\",\n  \"solvers\": ");
  expect_bad("bench " + dir + "/broken.json --out " + dir + "/x", "broken.json: not valid JSON");
  EXPECT_FALSE(fs::exists(dir + "/x"));
  expect_bad("bench plaza1 --data " + dir + "/nodata --out " + dir + "/x",
             dir + "/nodata/Plaza1/raw/Plaza1_DR.txt: missing");
  EXPECT_FALSE(fs::exists(dir + "/x"));
  WriteFileAtomically(dir + "/file", "not a directory");
  expect_bad("bench smoke --out " + dir + "/file/sub", "cannot create the suite directory");
  // A directory of another suite definition is refused, with or without --resume.
  fs::create_directories(dir + "/other");
  WriteFileAtomically(dir + "/other/suite.json", R"({"name": "other"})");
  expect_bad("bench smoke --out " + dir + "/other --resume", "different suite definition");
  EXPECT_EQ(ReadFileText(dir + "/other/suite.json"), R"({"name": "other"})");
  EXPECT_FALSE(fs::exists(dir + "/other/problems/range-only-s01.fg"));
  // Slurm variables out of range.
  const std::string cmd =
      "env SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=0 " +
      std::string(NSFG_BINARY) + " bench smoke --out " + dir + "/y 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, pipe)) out += buf;
  const int status = pclose(pipe);
  EXPECT_EQ(WEXITSTATUS(status), 2) << out;
  EXPECT_THAT(out, ::testing::HasSubstr("SLURM_ARRAY_TASK_ID"));
  EXPECT_FALSE(fs::exists(dir + "/y"));
}

TEST(BenchCli, ShardsAndSlurmVariablesSplitTheJobs) {
  const std::set<std::string> all = ListJobs("paper");
  EXPECT_EQ(all.size(), 124u);
  std::set<std::string> seen;
  for (int i = 1; i <= 3; ++i) {
    const std::set<std::string> part = ListJobs("paper --shard " + std::to_string(i) + "/3");
    EXPECT_FALSE(part.empty());
    for (const std::string& id : part) EXPECT_TRUE(seen.insert(id).second) << id;
    // The Slurm array task with the same position selects the same jobs.
    const std::string env = "env SLURM_ARRAY_TASK_ID=" + std::to_string(i + 9) +
                            " SLURM_ARRAY_TASK_MIN=10 SLURM_ARRAY_TASK_COUNT=3 ";
    const std::string cmd = env + NSFG_BINARY + " bench paper --list --out /nonexistent 2>&1";
    FILE* pipe = popen(cmd.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::set<std::string> slurm;
    char line[512];
    while (fgets(line, sizeof line, pipe)) {
      std::string s(line);
      while (!s.empty() && s.back() == '\n') s.pop_back();
      if (!s.empty()) slurm.insert(s);
    }
    pclose(pipe);
    EXPECT_EQ(slurm, part) << "task " << i;
  }
  EXPECT_EQ(seen, all);
}

}  // namespace
}  // namespace nsfg
