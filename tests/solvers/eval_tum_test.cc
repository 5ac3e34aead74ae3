// `nsfg eval` with a MAP trajectory candidate (TUM + landmark CSV), the
// C2ST and association-weight sections, and the TUM reader's refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/common/run_nsfg.h"

namespace nsfg {
namespace {

using testing::CliRun;
using testing::Nsfg;

struct Truth {
  double x, y, theta;
};

// Ground truth of the .fg file's `Variable` lines.
std::map<std::string, Truth> ReadTruth(const std::string& fg) {
  std::map<std::string, Truth> out;
  std::ifstream in(fg);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag, kind, space, name;
    if (!(s >> tag >> kind >> space >> name) || tag != "Variable") continue;
    Truth t{0, 0, 0};
    s >> t.x >> t.y;
    if (space == "SE2") s >> t.theta;
    out[name] = t;
  }
  return out;
}

class EvalTum : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/nsfg_eval_tum_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    problem_ = dir_ + "/ro.fg";
    ASSERT_EQ(Nsfg("generate range-only --seed 4 --out " + problem_).status, 0);
    const CliRun r =
        Nsfg("solve " + problem_ + " --step 1 --nlive 200 --quiet --seed 1 --out " + dir_ + "/ref");
    ASSERT_EQ(r.status, 0) << r.out;
    truth_ = ReadTruth(problem_);
    ASSERT_TRUE(truth_.count("X1") && truth_.count("L0"));
  }

  // Step 1 has X0, L0, X1: a TUM line per pose, yaw as a z rotation.
  std::string TumLine(int k, double dx = 0.0) {
    const Truth& t = truth_.at(std::string("X").append(std::to_string(k)));
    std::ostringstream s;
    s.precision(17);
    s << k << " " << t.x + dx << " " << t.y << " 0 0 0 " << std::sin(t.theta / 2) << " "
      << std::cos(t.theta / 2) << "\n";
    return s.str();
  }
  void WriteLandmarks(const std::string& path) {
    std::ofstream out(path);
    out.precision(17);
    out << "name,x,y\nL0," << truth_.at("L0").x << "," << truth_.at("L0").y << "\n";
  }
  CliRun Eval(const std::string& candidate, const std::string& extra = "") {
    return Nsfg("eval --json --problem " + problem_ + " --step 1 --reference " + dir_ +
                "/ref --candidate " + candidate + " " + extra);
  }
  void ExpectError(const std::string& tum, const std::string& message,
                   const std::string& extra = "") {
    std::ofstream(dir_ + "/bad.tum") << tum;
    WriteLandmarks(dir_ + "/lm.csv");
    const CliRun r =
        Eval(dir_ + "/bad.tum", extra.empty() ? "--landmarks " + dir_ + "/lm.csv" : extra);
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos)
        << "expected: " << message << "\ngot: " << r.out;
  }

  std::string dir_, problem_;
  std::map<std::string, Truth> truth_;
};

TEST_F(EvalTum, GroundTruthTrajectoryHasZeroRmse) {
  std::ofstream(dir_ + "/gt.tum") << "# timestamp tx ty tz qx qy qz qw\n"
                                  << TumLine(1) << TumLine(0);
  WriteLandmarks(dir_ + "/lm.csv");
  const CliRun r = Eval(dir_ + "/gt.tum", "--landmarks " + dir_ + "/lm.csv");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["candidate"]["kind"], "point");
  EXPECT_NEAR(j["candidate"]["rmse"]["rmse"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(j["candidate"]["rmse"]["heading_rmse_radians"].get<double>(), 0.0, 1e-9);
  EXPECT_TRUE(j["distances"].is_null());
  EXPECT_EQ(j["distances_note"], "not defined for a point estimate");
  EXPECT_TRUE(j["c2st"].is_null());
  // The truth of a noisy problem is a plausible point of the posterior.
  const double lp = j["point"]["log_posterior"].get<double>();
  EXPECT_TRUE(std::isfinite(lp));
  EXPECT_LE(lp, j["point"]["reference_max_log_posterior"].get<double>() + 10.0);
  const double below = j["point"]["reference_mass_below"].get<double>();
  EXPECT_GE(below, 0.0);
  EXPECT_LE(below, 1.0);

  // A 3 m shift of X1.x in one of 3 variables (6 coordinates): sqrt(9 / 6).
  std::ofstream(dir_ + "/shift.txt") << TumLine(0) << TumLine(1, 3.0);
  const CliRun s = Eval(dir_ + "/shift.txt", "--tum --landmarks " + dir_ + "/lm.csv");
  ASSERT_EQ(s.status, 0) << s.out;
  EXPECT_NEAR(nlohmann::json::parse(s.out)["candidate"]["rmse"]["rmse"].get<double>(),
              std::sqrt(9.0 / 6.0), 1e-9);

  // The table says what is not defined.
  const CliRun table = Nsfg("eval --problem " + problem_ + " --step 1 --reference " + dir_ +
                            "/ref --candidate " + dir_ + "/gt.tum --landmarks " + dir_ + "/lm.csv");
  ASSERT_EQ(table.status, 0) << table.out;
  EXPECT_NE(table.out.find("| distribution distances, C2ST | not defined for a point estimate"),
            std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("| NEES | not available for a point estimate"), std::string::npos);
}

TEST_F(EvalTum, MismatchesAreClearErrors) {
  const std::string tum = dir_ + "/bad.tum";
  ExpectError(TumLine(0), tum + ": no line for the step's poses X1 (timestamp k is pose Xk)");
  ExpectError(TumLine(0) + TumLine(1) + "5 1 2 0 0 0 0 1\n",
              tum + ":3: timestamp 5: the step has no pose X5");
  ExpectError(TumLine(0) + TumLine(0) + TumLine(1),
              tum + ":2: duplicate timestamp 0 (first on line 1)");
  ExpectError(TumLine(0) + "1 1 2 0.5 0 0 0 1\n",
              tum + ":2: not planar: tz, qx and qy must be 0 (tolerance 1e-4), got 0.5 0 0");
  ExpectError(TumLine(0) + "1 1 2 0 0.1 0 0 0.995\n",
              tum + ":2: not planar: tz, qx and qy must be 0 (tolerance 1e-4), got 0 0.1 0");
  ExpectError(TumLine(0) + "1 1 2 0 0 0 0 2\n",
              tum + ":2: the quaternion's norm is 2, not 1 (tolerance 1e-4)");
  ExpectError(TumLine(0) + "1 nan 2 0 0 0 0 1\n", tum + ":2: tx must be finite, got \"nan\"");
  ExpectError(TumLine(0) + "0.5 1 2 0 0 0 0 1\n",
              tum + ":2: timestamp 0.5 is not a pose index (expected an integer k for pose Xk)");
  ExpectError(TumLine(0) + "1 1 2 0 0 0 1\n",
              tum + ":2: expected 8 fields (timestamp tx ty tz qx qy qz qw), got 7");
  // Landmarks: none given, one missing, a wrong header, an unknown name.
  ExpectError(TumLine(0) + TumLine(1),
              tum + ": the step has R2 variables (L0); pass their estimates with --landmarks",
              "--tum-prefix X");
  std::ofstream(dir_ + "/lm_empty.csv") << "name,x,y\n";
  ExpectError(TumLine(0) + TumLine(1), dir_ + "/lm_empty.csv: no row for the step's landmarks L0",
              "--landmarks " + dir_ + "/lm_empty.csv");
  std::ofstream(dir_ + "/lm_header.csv") << "x,y\n1,2\n";
  ExpectError(TumLine(0) + TumLine(1),
              dir_ + "/lm_header.csv:1: expected the header name,x,y, got x y",
              "--landmarks " + dir_ + "/lm_header.csv");
  std::ofstream(dir_ + "/lm_extra.csv") << "name,x,y\nL0,1,2\nL7,3,4\n";
  ExpectError(TumLine(0) + TumLine(1),
              dir_ + "/lm_extra.csv:3: L7 is not an R2 variable of the step",
              "--landmarks " + dir_ + "/lm_extra.csv");
  std::ofstream(dir_ + "/lm_dup.csv") << "name,x,y\nL0,1,2\nL0,3,4\n";
  ExpectError(TumLine(0) + TumLine(1),
              dir_ + "/lm_dup.csv:3: duplicate landmark L0 (first on line 2)",
              "--landmarks " + dir_ + "/lm_dup.csv");
  // A wrong prefix leaves every pose unmatched.
  ExpectError(TumLine(0) + TumLine(1), tum + ":1: timestamp 0: the step has no pose Y0",
              "--tum-prefix Y --landmarks " + dir_ + "/lm.csv");
  // --landmarks without a TUM candidate.
  const CliRun r = Eval(dir_ + "/ref", "--landmarks " + dir_ + "/lm.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--landmarks and --tum-prefix apply to a TUM candidate only"),
            std::string::npos)
      << r.out;
}

TEST_F(EvalTum, SamplesGetC2stUnlessSkipped) {
  // The reference against itself: the two classes are subsets of the same
  // rows, so a held-out row often has an identical twin with the other
  // label in the training folds; no classifier beats chance (a memorising
  // one scores below 0.5).
  const CliRun r = Eval(dir_ + "/ref/samples.csv", "--seed 3");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["c2st"].is_object()) << j.dump(2);
  const double sd = j["c2st"]["binomial_sd"].get<double>();
  EXPECT_LE(j["c2st"]["accuracy"].get<double>(), 0.5 + 3.0 * sd);
  EXPECT_EQ(j["c2st"]["fold_accuracies"].size(), 5u);
  const double floor = j["c2st"]["noise_floor"].get<double>();
  EXPECT_NEAR(floor, 0.5, 0.1);
  // Seeded: the same seed gives the same numbers.
  EXPECT_EQ(nlohmann::json::parse(Eval(dir_ + "/ref", "--seed 3").out)["c2st"], j["c2st"]);
  // No data-association factors: no weight section.
  EXPECT_FALSE(j.contains("association_weights"));
  const CliRun skipped = Eval(dir_ + "/ref", "--no-c2st");
  ASSERT_EQ(skipped.status, 0) << skipped.out;
  EXPECT_TRUE(nlohmann::json::parse(skipped.out)["c2st"].is_null());
  // A Gaussian 1 km away is told apart perfectly.
  std::ofstream(dir_ + "/far.json") << R"({"variables": ["X0", "L0", "X1"],
    "mean": [1000, 1000, 0, 1000, 1000, 1000, 1000, 0],
    "covariance": [1,0,0,0,0,0,0,0, 0,1,0,0,0,0,0,0, 0,0,0.01,0,0,0,0,0, 0,0,0,1,0,0,0,0,
                   0,0,0,0,1,0,0,0, 0,0,0,0,0,1,0,0, 0,0,0,0,0,0,1,0, 0,0,0,0,0,0,0,0.01]})";
  const CliRun far = Eval(dir_ + "/far.json", "--c2st-max-samples 300");
  ASSERT_EQ(far.status, 0) << far.out;
  const nlohmann::json fj = nlohmann::json::parse(far.out);
  EXPECT_GE(fj["c2st"]["accuracy"].get<double>(), 0.99);
  EXPECT_EQ(fj["c2st"]["samples_per_class"], 300);
}

TEST(EvalAssociation, WeightErrorOfDataAssociationProblems) {
  const std::string dir = ::testing::TempDir() + "/nsfg_eval_association";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string fg = dir + "/da.fg";
  ASSERT_EQ(Nsfg("generate ambiguous-range --seed 2 --num-poses 3 --out " + fg).status, 0);
  const CliRun info = Nsfg("info " + fg + " --json");
  ASSERT_EQ(info.status, 0) << info.out;
  const int last = nlohmann::json::parse(info.out)["num_steps"].get<int>() - 1;
  const std::string step = " --step " + std::to_string(last);
  for (const char* seed : {"1", "2"}) {
    const CliRun r = Nsfg("solve " + fg + step + " --nlive 200 --quiet --seed " + seed + " --out " +
                          dir + "/run" + seed);
    ASSERT_EQ(r.status, 0) << r.out;
  }
  const CliRun r = Nsfg("eval --json --no-c2st --problem " + fg + step + " --reference " + dir +
                        "/run1 --candidate " + dir + "/run2");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("association_weights")) << j.dump(2);
  const nlohmann::json& a = j["association_weights"];
  ASSERT_GE(a["factors"].size(), 1u);
  EXPECT_EQ(a["factors"].size(), a["reference"].size());
  // Two runs of the same posterior agree on the weights to within a few
  // noise floors (the floor uses half the rows).
  const double floor = a["noise_floor_max_total_variation"].get<double>();
  EXPECT_LE(a["max_total_variation"].get<double>(), 3.0 * floor + 0.05);
  // Each factor's total variation is recomputable from the weights shown.
  for (std::size_t f = 0; f < a["factors"].size(); ++f) {
    const std::vector<double> rw = a["reference"][f]["posterior"].get<std::vector<double>>();
    const std::vector<double> cw = a["candidate"][f]["posterior"].get<std::vector<double>>();
    double tv = 0.0;
    for (std::size_t k = 0; k < rw.size(); ++k) tv += 0.5 * std::abs(rw[k] - cw[k]);
    EXPECT_NEAR(a["factors"][f]["total_variation"].get<double>(), tv, 1e-12);
  }
}

}  // namespace
}  // namespace nsfg
