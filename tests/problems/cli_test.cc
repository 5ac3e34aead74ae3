// End-to-end checks of the `nsfg` program: exit codes, messages, JSON.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "problems/fg_io.h"
#include "problems/linear_gaussian.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

using testing::CliRun;
using testing::Nsfg;

TEST(Cli, NoVerbPrintsTheVerbs) {
  const CliRun r = Nsfg("");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("info"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("generate"), std::string::npos) << r.out;
}

TEST(Cli, EveryVerbHasHelp) {
  for (const char* verb : {"info", "generate"}) {
    const CliRun r = Nsfg(std::string(verb) + " --help");
    EXPECT_EQ(r.status, 0) << verb;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
}

TEST(Cli, MalformedFileExitsTwoWithPathAndLine) {
  const std::string path = testing::TestData("malformed/nonnumeric_sigma.fg");
  const CliRun r = Nsfg("info " + path);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "nsfg: " + path + ":3: expected a number for sigma, got \"abc\"\n");
}

TEST(Cli, MissingFileAndBadStepExitTwo) {
  EXPECT_EQ(Nsfg("info /nonexistent.fg").status, 2);
  EXPECT_EQ(Nsfg("info").status, 2);
  EXPECT_EQ(Nsfg("frobnicate").status, 2);
}

TEST(Cli, InfoJsonOnPlaza1Ambiguous) {
  NSFG_REQUIRE_SHARED_DATA();
  const CliRun r =
      Nsfg("info --json " + testing::SharedData("Plaza1/Plaza1ADA0.6EFG/factor_graph_trim.fg"));
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dimension"], 95);
  EXPECT_EQ(j["num_variables"], 33);
  EXPECT_EQ(j["num_factors"], 62);
  EXPECT_EQ(j["num_steps"], 29);
  EXPECT_EQ(j["factor_counts"]["AmbiguousDataAssociationFactor"], 13);
  EXPECT_EQ(j["connected"], true);
  EXPECT_EQ(j["has_prior"], true);
}

TEST(Cli, InfoOfAStep) {
  NSFG_REQUIRE_SHARED_DATA();
  const std::string file = testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg");
  const CliRun r = Nsfg("info --json --step 2 " + file);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dimension"], 11);
  EXPECT_EQ(j["num_factors"], 6);
  const CliRun bad = Nsfg("info --step 4 " + file);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.out.find("--step 4 is out of range: the file has 4 step(s), 0..3"),
            std::string::npos)
      << bad.out;
}

TEST(Cli, EveryGeneratorWritesAFileThatInfoReadsBack) {
  const std::string dir = ::testing::TempDir() + "/nsfg_cli_gen";
  std::filesystem::create_directories(dir);
  struct Kind {
    std::string name;
    int dimension;
  };
  std::vector<Kind> kinds = {{"pose-graph", 30},        {"range-only", 14},
                             {"multi-robot-range", 54}, {"sensor-network", 8},
                             {"ambiguous-range", 28},   {"linear-gaussian", 30}};
  if (testing::HaveSharedData()) kinds.push_back({"plaza1", 95});
  for (const Kind& k : kinds) {
    const std::string file = dir + "/" + k.name + ".fg";
    std::string extra = k.name == "plaza1" ? " --raw " + testing::SharedData("Plaza1/raw") : "";
    const CliRun gen = Nsfg("generate " + k.name + " --seed 3 --out " + file + extra);
    ASSERT_EQ(gen.status, 0) << k.name << ": " << gen.out;
    const CliRun info = Nsfg("info --json " + file);
    ASSERT_EQ(info.status, 0) << k.name << ": " << info.out;
    const nlohmann::json j = nlohmann::json::parse(info.out);
    EXPECT_EQ(j["dimension"], k.dimension) << k.name;
    EXPECT_EQ(j["connected"], true) << k.name;
    EXPECT_EQ(j["seed"], 3) << k.name;
  }
}

TEST(Cli, InfoReportsTheExactLogEvidenceOfLinearGaussianGraphs) {
  const std::string dir = ::testing::TempDir() + "/nsfg_cli_lg";
  std::filesystem::create_directories(dir);
  const std::string r2 = dir + "/lg90.fg", se2 = dir + "/se90.fg";
  ASSERT_EQ(Nsfg("generate linear-gaussian --num-poses 45 --space r2 --seed 4 --out " + r2).status,
            0);
  ASSERT_EQ(
      Nsfg("generate linear-gaussian --num-poses 30 --space se2 --seed 4 --out " + se2).status, 0);
  const CliRun a = Nsfg("info --json " + r2);
  ASSERT_EQ(a.status, 0) << a.out;
  const nlohmann::json ja = nlohmann::json::parse(a.out);
  EXPECT_EQ(ja["dimension"], 90);
  const double exact = ExactLinearGaussianPosterior(ReadFgFile(r2).graph).log_evidence;
  EXPECT_DOUBLE_EQ(ja["exact_log_evidence"].get<double>(), exact);
  const CliRun b = Nsfg("info --json " + se2);
  ASSERT_EQ(b.status, 0) << b.out;
  const nlohmann::json jb = nlohmann::json::parse(b.out);
  EXPECT_EQ(jb["dimension"], 90);
  EXPECT_TRUE(jb["exact_log_evidence"].is_null());
  EXPECT_NE(jb["exact_log_evidence_note"].get<std::string>().find("not linear-Gaussian"),
            std::string::npos);
  EXPECT_NE(Nsfg("info " + r2).out.find("exact log Z "), std::string::npos);
  EXPECT_EQ(Nsfg("generate linear-gaussian --space r3 --out " + r2).status, 2);
}

TEST(Cli, InfoReportsDisconnectedGraphsAndMissingPriors) {
  const std::string dir = ::testing::TempDir() + "/nsfg_cli";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/disconnected.fg";
  FILE* f = fopen(path.c_str(), "w");
  fputs(
      "Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 20 0 0\nVariable Landmark R2 L0 5 5\n"
      "Factor SE2RelativeGaussianLikelihoodFactor X0 X1 20 0 0 covariance 1 0 0 0 1 0 0 0 1\n",
      f);
  fclose(f);
  const CliRun r = Nsfg("info --json " + path);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["connected"], false);
  EXPECT_EQ(j["num_components"], 2);
  EXPECT_EQ(j["has_prior"], false);
  EXPECT_EQ(j["unanchored_variables"].size(), 3u);
  const CliRun text = Nsfg("info " + path);
  EXPECT_NE(text.out.find("connected   no (2 components)"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("root prior  no"), std::string::npos) << text.out;
}

}  // namespace
}  // namespace nsfg
