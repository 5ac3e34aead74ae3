// One reader for problem files (problems/problem_file.h) and the generators'
// parameter lists (Options::ToJson / FromJson, problems/generators.h).
#include "problems/problem_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/plaza1.h"
#include "tests/common/run_nsfg.h"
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

TEST(ProblemFile, ContentBeatsAMisleadingSuffix) {
  const std::string dir = testing::FreshTestDir("problem_file");
  // A g2o file named .graph, a TORO file named .g2o, an .fg file named .g2o.
  EXPECT_EQ(ReadProblemFile(WriteFile(dir, "g2o.graph", kG2o)).metadata["format"], "g2o");
  EXPECT_EQ(ReadProblemFile(WriteFile(dir, "toro.g2o", kToro)).metadata["format"], "toro");
  EXPECT_EQ(ReadProblemFile(WriteFile(dir, "fg.g2o", kFg)).graph.num_factors(), 1);
  // TORO's older VERTEX / EDGE spellings.
  const Problem old = ReadProblemFile(
      WriteFile(dir, "old.log", "VERTEX 0 0 0 0\nVERTEX 1 1 0 0\nEDGE 0 1 1 0 0 1 0 1 1 0 0\n"));
  EXPECT_EQ(old.metadata["format"], "toro");
  EXPECT_EQ(old.graph.num_factors(), 2);
}

TEST(ProblemFile, ContentOfNoFormatNamesTheFormatsTried) {
  const std::string dir = testing::FreshTestDir("problem_file");
  const std::string path = WriteFile(dir, "graph.txt", "# header\nNODE 0 0 0\n");
  try {
    ReadProblemFile(path);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":2: the content matches no problem format: the "
                                                 "first record \"NODE\" is none of .fg",
                                          0),
              0u)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("TORO (VERTEX2, EDGE2, EQUIV)"), std::string::npos);
  }
  // With a suffix that names a format, that reader names line and type.
  try {
    ReadProblemFile(WriteFile(dir, "graph.g2o", "NODE 0 0 0\n"));
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("graph.g2o:1: unknown g2o record type \"NODE\""),
              std::string::npos)
        << e.what();
  }
  // An unsupported record later in a g2o file named .txt: line and type.
  try {
    ReadProblemFile(WriteFile(dir, "late.txt", std::string(kG2o) + "PARAMS_SE2OFFSET 0 0 0 0\n"));
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(
        std::string(e.what()).find("late.txt:6: unknown g2o record type \"PARAMS_SE2OFFSET\""),
        std::string::npos)
        << e.what();
  }
}

// TORO's EQUIV (posegraph2.cpp loadEquivalences): the edge between the two
// vertices is collapsed, the larger id removed and its edges re-expressed
// from the smaller: T_1x = T_12 T_2x, C_1x = C_12 + C_2x.
constexpr const char* kToroEquiv =
    "VERTEX2 0 0 0 0\n"
    "VERTEX2 1 1 0 0\n"
    "VERTEX2 2 2 0 0\n"
    "VERTEX2 3 2 0.01 0\n"
    "EDGE2 0 1 1 0 0 100 0 100 400 0 0\n"
    "EDGE2 1 2 1 0 0 100 0 100 400 0 0\n"
    "EDGE2 2 3 0 0.01 0 1000 0 1000 4000 0 0\n"
    "EDGE2 3 0 -2 -0.01 0 50 0 50 200 0 0\n"
    "EQUIV 2 3\n";

TEST(ProblemFile, ToroEquivCollapsesTheEdgeAsToroDoes) {
  const std::string dir = testing::FreshTestDir("problem_file");
  const Problem p = ReadProblemFile(WriteFile(dir, "equiv.dat", kToroEquiv));
  ASSERT_EQ(p.graph.num_variables(), 3);  // X3 merged into X2
  EXPECT_FALSE(p.ground_truth.Has("X3"));
  ASSERT_EQ(p.graph.num_factors(), 4);  // the anchor, 0-1, 1-2, and 3-0 now 2-0
  const FactorPtr& f = p.graph.factors()[3];
  EXPECT_EQ(f->keys(), (std::vector<Key>{"X2", "X0"}));
  // T_23 T_30 = (0, 0.01, 0) (-2, -0.01, 0) = (-2, 0, 0); C = C_23 + C_30.
  const auto* b = dynamic_cast<const SE2BetweenFactor*>(f.get());
  ASSERT_NE(b, nullptr);
  EXPECT_NEAR(b->measured().x(), -2.0, 1e-12);
  EXPECT_NEAR(b->measured().y(), 0.0, 1e-12);
  EXPECT_NEAR(b->noise().covariance()(0, 0), 1.0 / 1000 + 1.0 / 50, 1e-12);
  EXPECT_NEAR(b->noise().covariance()(2, 2), 1.0 / 4000 + 1.0 / 200, 1e-12);
}

TEST(ProblemFile, ToroEquivMergesParallelEdges) {
  const std::string dir = testing::FreshTestDir("problem_file");
  // 1 -> 3 becomes 2 -> 1 after the collapse, merged with 1 -> 2 (turned).
  const std::string text = std::string(kToroEquiv) + "EDGE2 1 3 1 0.01 0 100 0 100 400 0 0\n";
  const Problem p = ReadProblemFile(WriteFile(dir, "merge.graph", text));
  EXPECT_EQ(p.graph.num_variables(), 3);
  EXPECT_EQ(p.graph.num_factors(), 4);  // the merged 1-2 edge replaces two
  EXPECT_TRUE(std::isfinite(p.graph.LogPosterior(p.ground_truth)));
}

TEST(ProblemFile, ToroEquivThatCannotBeHonouredIsRefusedWithItsLine) {
  const std::string dir = testing::FreshTestDir("problem_file");
  auto error = [&](const std::string& text) {
    try {
      ReadProblemFile(WriteFile(dir, "bad.graph", text));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nVERTEX2 2 2 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\n"
                  "EQUIV 0 2\n")
                .find("bad.graph:5: EQUIV 0 2 names no EDGE2 between these vertices"),
            std::string::npos);
  EXPECT_NE(error("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\nEQUIV 0 7\n")
                .find("bad.graph:4: EQUIV refers to unknown vertex 7"),
            std::string::npos);
  EXPECT_NE(error("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\n"
                  "EDGE2 1 0 -1 0 0 1 0 1 1 0 0\nEQUIV 0 1\n")
                .find("bad.graph:5: EQUIV 0 1: 2 edges join these vertices"),
            std::string::npos);
  EXPECT_NE(error("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\nEQUIV 0\n")
                .find("bad.graph:4: EQUIV needs 2 fields"),
            std::string::npos);
}

TEST(ProblemFile, G2oTxtAndToroWithEquivSolveWithMapLaplaceAndNsfg) {
  const std::string dir = testing::FreshTestDir("problem_file");
  // As g2o's and GTSAM's example data ship: a .txt g2o pose graph and a TORO
  // log with an EQUIV line and no suffix of its own.
  const std::string g2o =
      WriteFile(dir, "noisyToyGraph.txt",
                "VERTEX_SE2 0 0.000000 0.000000 0.000000\n"
                "VERTEX_SE2 1 1.030390 0.011350 -0.081596\n"
                "VERTEX_SE2 2 2.036731 -0.129579 -0.301887\n"
                "VERTEX_SE2 3 3.015114 -0.442755 -0.194015\n"
                "EDGE_SE2 0 1 1.030390 0.011350 -0.081596 44.721360 0 0 44.721360 0 30.901699\n"
                "EDGE_SE2 1 2 1.013900 -0.058639 -0.220291 44.721360 0 0 44.721360 0 30.901699\n"
                "EDGE_SE2 2 3 1.027650 -0.007456 -0.043627 44.721360 0 0 44.721360 0 30.901699\n"
                "EDGE_SE2 3 0 -3.000000 0.000000 0.000000 44.721360 0 0 44.721360 0 30.901699\n");
  const std::string toro = WriteFile(dir, "equiv_log", kToroEquiv);
  for (const std::string& file : {g2o, toro}) {
    const auto map =
        testing::Nsfg("solve " + file + " --solver map-laplace --quiet --out " + file + ".map");
    EXPECT_EQ(map.status, 0) << map.out;
    const auto ns =
        testing::Nsfg("solve " + file + " --nlive 100 --dlogz 0.5 --quiet --out " + file + ".ns");
    EXPECT_EQ(ns.status, 0) << ns.out;
    EXPECT_TRUE(std::filesystem::exists(file + ".ns/samples.npy"));
  }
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
