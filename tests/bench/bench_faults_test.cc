// Issue 12, item 4: the faults a shared cluster produces, on a tiny suite
// (3 range-only problems x {nsfg, map-laplace}, no references; a few
// seconds in all).
//  * two `nsfg bench --resume` runners on one directory at once (a
//    re-submitted Slurm array): every job runs exactly once, no record is
//    corrupt or duplicated (per-job lock files, bench/bench_runner.cc);
//  * SIGTERM then SIGKILL of the runner in the middle of the run (Slurm
//    preemption): --resume finishes with the job set and numbers of an
//    uninterrupted run;
//  * a full disk (a 64 KiB tmpfs) and a read-only directory (a read-only
//    tmpfs; mounting needs root, skipped with the reason otherwise): exit 2
//    naming the path, no partial file left behind;
//  * a missing plaza1 data directory: exit 2 naming the missing file.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>

#include "results/record.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using nlohmann::json;
using testing::FreshTestDir;
using testing::Nsfg;
using testing::SpawnQuietNsfg;
namespace fs = std::filesystem;

constexpr int kTinyJobs = 6;

std::string WriteTinySuite(const std::string& dir) {
  json problems = json::array();
  for (int seed = 1; seed <= 3; ++seed)
    problems.push_back(
        {{"generator", {{"kind", "range-only"}, {"seed", seed}, {"params", {{"num_poses", 3}}}}},
         {"reference", nullptr}});
  const json suite = {{"name", "faults"},
                      {"seed", 7},
                      {"solvers",
                       {{"nsfg", {{"options", {{"nlive", 100}, {"dlogz", 0.1}}}}},
                        {"map-laplace", json::object()}}},
                      {"problems", problems}};
  const std::string path = dir + "/faults.json";
  std::ofstream(path) << suite.dump(1);
  return path;
}

// Record files (*.json) of DIR/records, by job id.
std::map<std::string, json> Records(const std::string& dir) {
  std::map<std::string, json> out;
  for (const auto& e : fs::directory_iterator(dir + "/records")) {
    const std::string name = e.path().filename().string();
    EXPECT_NE(e.path().extension(), ".tmp") << "left-over temporary file " << name;
    if (e.path().extension() != ".json" || name[0] == '.') continue;
    const json r = ReadJsonFile(e.path());  // throws on a corrupt record
    EXPECT_THAT(RecordSchemaProblems(r), ::testing::IsEmpty()) << name;
    out[r.at("job_id").get<std::string>()] = r;
  }
  return out;
}

// The numbers that must not depend on interruptions.
json Numbers(const json& r) {
  return {r.at("status"), r.at("seed"), r.at("statistics").at("log_evidence"),
          r.at("statistics").at("num_calls"), r.at("metrics").at("truth").at("rmse")};
}

int NewRecords(const std::string& output) {
  std::smatch m;
  if (!std::regex_search(output, m, std::regex(R"(\((\d+) new record\(s\)\))"))) return -1;
  return std::stoi(m[1]);
}

TEST(BenchFaults, TwoRunnersOnOneDirectoryRunEveryJobOnce) {
  const std::string base = FreshTestDir("faults");
  const std::string suite = WriteTinySuite(base);
  const std::string dir = base + "/out";
  const std::string run =
      std::string(NSFG_BINARY) + " bench " + suite + " --out " + dir + " --resume --threads 1";
  // Both started at once by one shell; each prints its own summary.
  const auto both = testing::RunShell("(" + run + " > " + base + "/a.txt 2>&1; echo a=$? >> " +
                                      base + "/a.txt) & (" + run + " > " + base +
                                      "/b.txt 2>&1; echo b=$? >> " + base + "/b.txt) & wait");
  ASSERT_EQ(both.status, 0) << both.out;
  const std::string a = testing::ReadFileText(base + "/a.txt");
  const std::string b = testing::ReadFileText(base + "/b.txt");
  EXPECT_THAT(a, ::testing::HasSubstr("a=0"));
  EXPECT_THAT(b, ::testing::HasSubstr("b=0"));
  // Without the locks both runners run all six jobs (12 records written).
  EXPECT_EQ(NewRecords(a) + NewRecords(b), kTinyJobs) << a << "\n---\n" << b;
  const auto records = Records(dir);
  EXPECT_EQ(records.size(), static_cast<std::size_t>(kTinyJobs));
  for (const auto& [id, r] : records) EXPECT_EQ(r["status"], "ok") << id << ": " << r["error"];
  EXPECT_TRUE(fs::is_directory(dir + "/locks"));
}

TEST(BenchFaults, SigtermThenSigkillMidRunThenResumeEqualsAnUninterruptedRun) {
  const std::string base = FreshTestDir("faults");
  const std::string suite = WriteTinySuite(base);
  const std::string dir = base + "/killed";
  const pid_t pid = SpawnQuietNsfg({"bench", suite, "--out", dir, "--threads", "1"});
  ASSERT_GE(pid, 0);
  // Preempt as soon as the first record exists: SIGTERM, then SIGKILL after
  // a 20 ms grace period (Slurm sends SIGKILL after KillWait).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool seen = false;
  while (!seen && std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir + "/records", ec))
      seen = seen || e.path().extension() == ".json";
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_TRUE(seen) << "no record appeared";
  kill(pid, SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  const std::size_t finished = Records(dir).size();
  ASSERT_LT(finished, static_cast<std::size_t>(kTinyJobs))
      << "the run finished before it was stopped";

  const auto resumed = Nsfg("bench " + suite + " --out " + dir + " --threads 1 --resume --quiet");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_EQ(NewRecords(resumed.out), kTinyJobs - static_cast<int>(finished)) << resumed.out;
  const std::string fresh = base + "/fresh";
  ASSERT_EQ(Nsfg("bench " + suite + " --out " + fresh + " --threads 1 --quiet").status, 0);
  const auto a = Records(dir), b = Records(fresh);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [id, r] : a) {
    ASSERT_TRUE(b.count(id)) << id;
    EXPECT_EQ(Numbers(r), Numbers(b.at(id))) << id;
  }
}

// A tmpfs mounted at `dir` with `options`; false (and the reason) if the
// test may not mount (not root, no CAP_SYS_ADMIN).
bool MountTmpfs(const std::string& dir, const char* options, unsigned long flags,
                std::string* why) {
  fs::create_directories(dir);
  if (mount("tmpfs", dir.c_str(), "tmpfs", flags, options) != 0) {
    *why = std::string("cannot mount a tmpfs (") + std::strerror(errno) + "; needs root)";
    return false;
  }
  return true;
}

struct Unmount {
  std::string dir;
  ~Unmount() { umount2(dir.c_str(), MNT_DETACH); }
};

TEST(BenchFaults, FullDiskIsAnErrorNamingThePathAndLeavesNoPartialFile) {
  const std::string base = FreshTestDir("faults");
  const std::string disk = base + "/disk";
  std::string why;
  if (!MountTmpfs(disk, "size=64k", 0, &why)) GTEST_SKIP() << why;
  Unmount unmount{disk};
  // A generated problem of ~100 KiB does not fit in 64 KiB.
  const auto gen = Nsfg("generate pose-graph --seed 1 --num-poses 400 --out " + disk + "/big.fg");
  EXPECT_EQ(gen.status, 2) << gen.out;
  EXPECT_THAT(gen.out, ::testing::HasSubstr(disk + "/big.fg"));
  EXPECT_FALSE(fs::exists(disk + "/big.fg"));
  EXPECT_FALSE(fs::exists(disk + "/big.fg.tmp"));
  // A good file is not replaced by a failed write over it.
  ASSERT_EQ(Nsfg("generate range-only --seed 1 --out " + disk + "/small.fg").status, 0);
  const std::string good = testing::ReadFileText(disk + "/small.fg");
  std::ofstream(disk + "/filler", std::ios::binary)
      << std::string(64 * 1024 - good.size() - 4096, 'x');  // fill what is left
  const auto again =
      Nsfg("generate pose-graph --seed 1 --num-poses 400 --out " + disk + "/small.fg");
  EXPECT_EQ(again.status, 2) << again.out;
  EXPECT_EQ(testing::ReadFileText(disk + "/small.fg"), good);
  EXPECT_FALSE(fs::exists(disk + "/small.fg.tmp"));
}

TEST(BenchFaults, ReadOnlyOutputDirectoryExitsTwo) {
  const std::string base = FreshTestDir("faults");
  const std::string ro = base + "/ro";
  std::string why;
  if (!MountTmpfs(ro, "size=64k", MS_RDONLY, &why)) GTEST_SKIP() << why;
  Unmount unmount{ro};
  const std::string suite = WriteTinySuite(base);
  const auto bench = Nsfg("bench " + suite + " --out " + ro + "/suite --quiet");
  EXPECT_EQ(bench.status, 2) << bench.out;
  EXPECT_THAT(bench.out, ::testing::HasSubstr(ro + "/suite"));
  const auto gen = Nsfg("generate range-only --seed 1 --out " + ro + "/x.fg");
  EXPECT_EQ(gen.status, 2) << gen.out;
  EXPECT_THAT(gen.out, ::testing::HasSubstr(ro + "/x.fg"));
}

TEST(BenchFaults, MissingDataDirectoryExitsTwoNamingTheFile) {
  const std::string base = FreshTestDir("faults");
  const json suite = {{"name", "plaza"},
                      {"solvers", {{"map-laplace", json::object()}}},
                      {"problems", {{{"generator", {{"kind", "plaza1"}, {"seed", 0}}}}}}};
  std::ofstream(base + "/plaza.json") << suite.dump();
  const auto run = Nsfg("bench " + base + "/plaza.json --out " + base + "/out --data " + base +
                        "/no-such-data --quiet");
  EXPECT_EQ(run.status, 2) << run.out;
  EXPECT_THAT(run.out, ::testing::HasSubstr(base + "/no-such-data/Plaza1/raw/Plaza1_"));
  EXPECT_FALSE(fs::exists(base + "/out/records")) << "bench wrote records before refusing";
}

}  // namespace
}  // namespace nsfg
