// One reader for problem files (problems/problem_file.h) and the generators'
// parameter lists (Options::ToJson / FromJson, problems/generators.h).
#include "problems/problem_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/plaza1.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

constexpr const char* kG2o =
    "# a comment first\n\nVERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n"
    "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n";
constexpr const char* kToro = "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\n";
constexpr const char* kFg =
    "Variable Pose SE2 X0 0 0 0\n"
    "Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 1 0 0 0 1 0 0 0 1\n";

TEST(ProblemFile, SuffixDecidesWhenItNamesAFormat) {
  const std::string dir = testing::FreshTestDir("problem_file");
  EXPECT_EQ(DetectProblemFormat(WriteFile(dir, "a.g2o", kG2o)), ProblemFormat::kG2o);
  EXPECT_EQ(DetectProblemFormat(WriteFile(dir, "a.GRAPH", kToro)), ProblemFormat::kToro);
  EXPECT_EQ(DetectProblemFormat(WriteFile(dir, "a.fg", kFg)), ProblemFormat::kFg);
}

TEST(ProblemFile, ContentDecidesOtherwise) {
  const std::string dir = testing::FreshTestDir("problem_file");
  const std::string g2o = WriteFile(dir, "graph.txt", kG2o);
  const std::string toro = WriteFile(dir, "graph.dat", kToro);
  const std::string fg = WriteFile(dir, "graph", kFg);
  EXPECT_EQ(DetectProblemFormat(g2o), ProblemFormat::kG2o);
  EXPECT_EQ(DetectProblemFormat(toro), ProblemFormat::kToro);
  EXPECT_EQ(DetectProblemFormat(fg), ProblemFormat::kFg);
  const Problem a = ReadProblemFile(g2o);
  EXPECT_EQ(a.metadata["format"], "g2o");
  EXPECT_EQ(a.graph.num_variables(), 2);
  EXPECT_EQ(a.graph.num_factors(), 2);  // the anchoring prior and the edge
  const Problem b = ReadProblemFile(toro);
  EXPECT_EQ(b.metadata["format"], "toro");
  EXPECT_EQ(ReadProblemFile(fg).graph.num_factors(), 1);
}

TEST(ProblemFile, NamesTheFileWhenItCannotBeRead) {
  const std::string dir = testing::FreshTestDir("problem_file");
  try {
    ReadProblemFile(dir + "/missing.fg");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/missing.fg: no such file");
  }
  try {
    ReadProblemFile(dir);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": is a directory, not a file");
  }
  // Neither g2o nor TORO by content: the .fg reader names the record.
  const std::string bad = WriteFile(dir, "bad.txt", "Variabel Pose SE2 X0 0 0 0\n");
  try {
    ReadProblemFile(bad);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bad + ":1: ", 0), 0u) << e.what();
  }
}

// Every parameter written to the metadata reads back from a suite's params,
// and unknown keys are refused naming the place.
template <typename Options>
void ExpectParamsRoundTrip(Options changed) {
  const nlohmann::json j = changed.ToJson();
  EXPECT_NE(j, Options().ToJson());
  EXPECT_EQ(Options::FromJson(j, "params").ToJson(), j);
  nlohmann::json extra = j;
  extra["no_such_field"] = 1;
  try {
    Options::FromJson(extra, "p");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "p.no_such_field: unknown field");
  }
}

TEST(GeneratorParams, MetadataAndSuiteParamsAreOneList) {
  PoseGraphOptions pg;
  pg.num_poses = 7;
  pg.prior_sigmas = Eigen::Vector3d(0.5, 0.25, 0.125);
  pg.noise_free = true;
  ExpectParamsRoundTrip(pg);
  RangeOnlyOptions ro;
  ro.area_vertices = 4;
  ro.range_sigma = 3.5;
  ExpectParamsRoundTrip(ro);
  MultiRobotRangeOptions mr;
  mr.num_robots = 2;
  ExpectParamsRoundTrip(mr);
  SensorNetworkOptions sn;
  sn.random_layout = true;
  ExpectParamsRoundTrip(sn);
  AmbiguousRangeOptions ar;
  ar.landmarks = {{1.0, 2.0}, {3.0, 4.0}, {5.0, 6.0}};
  ar.selection = AmbiguousRangeOptions::Selection::kRandom;
  ar.observed_order = AmbiguousRangeOptions::ObservedOrder::kTrueFirst;
  ExpectParamsRoundTrip(ar);
  LinearGaussianOptions lg;
  lg.space = Space::kSE2;
  ExpectParamsRoundTrip(lg);
  Plaza1Options pz;
  pz.ambiguous_poses = {3, 5};
  ExpectParamsRoundTrip(pz);
}

TEST(GeneratorParams, WrongTypesNameTheField) {
  try {
    PoseGraphOptions::FromJson({{"prior_sigmas", {1, 2}}}, "suite.problems[0].generator.params");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "suite.problems[0].generator.params.prior_sigmas: expected 3 numbers [x, y, "
              "theta], got [1,2]");
  }
  try {
    LinearGaussianOptions::FromJson({{"space", "r3"}}, "params");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "params.space: expected r2 or se2, got \"r3\"");
  }
}

}  // namespace
}  // namespace nsfg
