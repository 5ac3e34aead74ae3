// Issue 12, item 5: nothing a suite file names can escape the suite
// directory. Problem ids, solver labels and the suite name become paths
// (DIR/problems/<id>.fg, DIR/jobs/<job_id>/, DIR/records/<job_id>.json), so
// each must be one safe path component (bench/suite.h IsSafePathComponent).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench/suite.h"
#include "problems/core.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::vector<std::string> kUnsafe = {"",
                                          "..",
                                          ".",
                                          "../escape",
                                          "a/b",
                                          "/abs",
                                          "a\\b",
                                          ".hidden",
                                          "a\nb",
                                          "tab\there",
                                          std::string("nul\0x", 5),
                                          "\x7f",
                                          "caf\xc3\xa9",
                                          "sp ace",
                                          std::string(101, 'a')};

json Suite1(const std::string& id, const std::string& label, const std::string& name) {
  return {{"name", name},
          {"solvers", {{label, {{"name", "map-laplace"}}}}},
          {"problems", {{{"id", id}, {"generator", {{"kind", "range-only"}, {"seed", 1}}}}}}};
}

std::string ErrorOf(const json& j) {
  try {
    ParseSuite(j, "names.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SuiteNames, SafePathComponents) {
  for (const char* ok : {"a", "range-only-s03", "x.y_z-1", "A9", "a..b"})
    EXPECT_TRUE(IsSafePathComponent(ok)) << ok;
  EXPECT_TRUE(IsSafePathComponent(std::string(100, 'a')));
  for (const std::string& bad : kUnsafe) EXPECT_FALSE(IsSafePathComponent(bad)) << json(bad).dump();
  EXPECT_TRUE(IsSafePathComponent(std::string(200, 'a'), kMaxJobIdLength));
}

TEST(SuiteNames, UnsafeIdsLabelsAndNamesAreRefusedNamingTheField) {
  ASSERT_EQ(ErrorOf(Suite1("p", "l", "s")), "");
  for (const std::string& bad : kUnsafe) {
    const std::string quoted = json(bad).dump(-1, ' ', false, json::error_handler_t::replace);
    if (!bad.empty()) {  // an empty id means "the default id" (<class>-s<seed>)
      EXPECT_THAT(ErrorOf(Suite1(bad, "l", "s")),
                  ::testing::StartsWith("names.json.problems[0].id: " + quoted + " needs"))
          << quoted;
    }
    EXPECT_THAT(ErrorOf(Suite1("p", bad, "s")),
                ::testing::StartsWith("names.json.solvers: label " + quoted + " needs"))
        << quoted;
    EXPECT_THAT(ErrorOf(Suite1("p", "l", bad)), ::testing::StartsWith("names.json.name: " + quoted))
        << quoted;
  }
  // A file problem's default id is the file's stem, checked the same way.
  json j = Suite1("p", "l", "s");
  j["problems"][0].erase("id");
  j["problems"][0].erase("generator");
  j["problems"][0]["file"] = "graphs/.hidden.fg";
  EXPECT_THAT(ErrorOf(j), ::testing::HasSubstr("problems[0].id: \".hidden\" needs"));
}

TEST(SuiteNames, EveryJobIdOfABuiltinSuiteIsSafe) {
  for (const std::string& name : BuiltinSuiteNames()) {
    const Suite s = ParseSuite(BuiltinSuiteJson(name), name);
    std::vector<ProblemFacts> facts;
    for (std::size_t i = 0; i < s.problems.size(); ++i) {
      ProblemFacts f;
      f.num_steps = 2;
      f.steps.resize(2);
      facts.push_back(f);
    }
    for (const Job& job : ExpandJobs(s, facts))
      EXPECT_TRUE(IsSafePathComponent(job.id, kMaxJobIdLength)) << job.id;
  }
}

// End to end: a suite whose problem id climbs out of --out is refused
// (exit 2) before anything is written, inside or outside the directory.
TEST(SuiteNames, BenchRefusesASuiteThatWouldWriteOutsideOut) {
  const std::string dir = testing::FreshTestDir("suite_names");
  json j = Suite1("../../escape", "l", "s");
  std::ofstream(dir + "/evil.json") << j.dump();
  const auto run = testing::Nsfg("bench " + dir + "/evil.json --out " + dir + "/out/inner --quiet");
  EXPECT_EQ(run.status, 2) << run.out;
  EXPECT_THAT(run.out, ::testing::HasSubstr("problems[0].id: \"../../escape\" needs"));
  EXPECT_FALSE(fs::exists(dir + "/out")) << "bench wrote into --out before refusing";
  for (const auto& e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find("escape"), std::string::npos) << e.path();
  // The hidden child verb checks the job id it is given too.
  const auto child = testing::Nsfg("bench-job " + dir + " ../../x.0.l.r0");
  EXPECT_EQ(child.status, 2) << child.out;
  EXPECT_THAT(child.out, ::testing::HasSubstr("is not a safe path component"));
}

}  // namespace
}  // namespace nsfg
