// End-to-end checks of `nsfg eval` on every input format, and its refusals
// of misaligned inputs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/common/run_nsfg.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

using testing::CliRun;
using testing::Nsfg;

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/nsfg_eval_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    problem_ = dir_ + "/ro.fg";
    ASSERT_EQ(Nsfg("generate range-only --seed 4 --out " + problem_).status, 0);
    for (const char* name : {"ref", "cand"}) {
      const CliRun r =
          Nsfg("solve " + problem_ + " --step 1 --nlive 200 --quiet --seed " +
               std::string(name[0] == 'r' ? "1" : "2") + " --out " + dir_ + "/" + name);
      ASSERT_EQ(r.status, 0) << r.out;
    }
  }
  nlohmann::json Eval(const std::string& candidate, int expect_status = 0,
                      const std::string& options = "") {
    const CliRun r = Nsfg("eval --json --problem " + problem_ + " --step 1 --reference " + dir_ +
                          "/ref --candidate " + candidate + options);
    EXPECT_EQ(r.status, expect_status) << r.out;
    if (r.status != 0) {
      last_error_ = r.out;
      return nullptr;
    }
    return nlohmann::json::parse(r.out);
  }
  std::string dir_, problem_, last_error_;
};

TEST_F(EvalCli, ResultDirectoryAndCsvGiveTheSameScores) {
  const nlohmann::json a = Eval(dir_ + "/cand");
  const nlohmann::json b = Eval(dir_ + "/cand/samples.csv");
  ASSERT_FALSE(a.is_null());
  ASSERT_FALSE(b.is_null());
  EXPECT_EQ(a["distances"], b["distances"]);
  EXPECT_EQ(a["candidate"]["rmse"], b["candidate"]["rmse"]);
  // Two NSFG runs of the same posterior: distances near the noise floor.
  EXPECT_LT(a["distances"]["max_marginal_ks"]["value"].get<double>(), 0.1);
}

TEST_F(EvalCli, ReorderedColumnsAreAlignedByName) {
  // The authors' format with a different variable order.
  std::ifstream csv(dir_ + "/cand/samples.csv");
  std::string header, line;
  std::getline(csv, header);  // X0.x,X0.y,X0.theta,L0.x,L0.y,X1.x,X1.y,X1.theta
  std::ofstream sample(dir_ + "/authors.sample"), ordering(dir_ + "/authors_ordering");
  ordering << "X1 X0 L0";
  while (std::getline(csv, line)) {
    std::vector<std::string> v;
    std::stringstream s(line);
    std::string f;
    while (std::getline(s, f, ',')) v.push_back(f);
    sample << v[5] << " " << v[6] << " " << v[7] << " " << v[0] << " " << v[1] << " " << v[2] << " "
           << v[3] << " " << v[4] << "\n";
  }
  sample.close();
  ordering.close();
  const nlohmann::json a = Eval(dir_ + "/cand");
  const nlohmann::json b = Eval(dir_ + "/authors.sample");
  ASSERT_FALSE(b.is_null());
  EXPECT_NEAR(a["candidate"]["rmse"]["rmse"].get<double>(),
              b["candidate"]["rmse"]["rmse"].get<double>(), 1e-9);
}

TEST_F(EvalCli, GaussianCandidateGetsNeesAndLogDensity) {
  std::ofstream(dir_ + "/g.json") << R"({"variables": ["X0", "L0", "X1"],
    "mean": [80, 40, 1.57, 0, 0, 80, 60, 1.57],
    "covariance": [[1,0,0,0,0,0,0,0],[0,1,0,0,0,0,0,0],[0,0,0.01,0,0,0,0,0],[0,0,0,100,0,0,0,0],
                   [0,0,0,0,100,0,0,0],[0,0,0,0,0,1,0,0],[0,0,0,0,0,0,1,0],[0,0,0,0,0,0,0,0.01]]})";
  // A small C2ST: its classifier is most of the test's time (35 s of 36 in
  // the sanitizer run); the scores of drawn samples are checked above.
  const nlohmann::json j = Eval(dir_ + "/g.json", 0, " --c2st-max-samples 200");
  ASSERT_FALSE(j.is_null());
  EXPECT_TRUE(j["gaussian"].contains("nees"));
  EXPECT_TRUE(j["c2st"].is_object()) << j.dump();
  EXPECT_EQ(j["gaussian"]["nees_dof"], 8);
  EXPECT_TRUE(j["candidate"]["samples_drawn_from_gaussian"].get<bool>());
}

TEST_F(EvalCli, MismatchedInputsAreClearErrors) {
  std::ofstream(dir_ + "/missing.csv") << "X0.x,X0.y,X0.theta,L0.x,L0.y\n1,2,0,3,4\n";
  Eval(dir_ + "/missing.csv", 2);
  EXPECT_NE(last_error_.find("missing: X1.x X1.y X1.theta"), std::string::npos) << last_error_;
  std::ofstream(dir_ + "/extra.csv")
      << "X0.x,X0.y,X0.theta,L0.x,L0.y,X1.x,X1.y,X1.theta,X9.x\n1,2,0,3,4,5,6,0,1\n";
  Eval(dir_ + "/extra.csv", 2);
  EXPECT_NE(last_error_.find("not in the problem: X9.x"), std::string::npos) << last_error_;
  std::ofstream(dir_ + "/short.csv") << "X0.x,X0.y,X0.theta,L0.x,L0.y,X1.x,X1.y,X1.theta\n1,2\n";
  Eval(dir_ + "/short.csv", 2);
  EXPECT_NE(last_error_.find("short.csv:2: expected 8 numbers, got 2"), std::string::npos)
      << last_error_;
  std::filesystem::create_directories(dir_ + "/bare");
  std::filesystem::copy_file(dir_ + "/cand/samples.npy", dir_ + "/bare/samples.npy");
  Eval(dir_ + "/bare/samples.npy", 2);
  EXPECT_NE(last_error_.find("has no column names"), std::string::npos) << last_error_;
  std::ofstream(dir_ + "/bad_order.sample") << "1 2 3\n";
  std::ofstream(dir_ + "/bad_order_ordering") << "X0 Q7";
  Eval(dir_ + "/bad_order.sample", 2);
  EXPECT_NE(last_error_.find("variable Q7 is not in the problem"), std::string::npos)
      << last_error_;
}

TEST(EvalCliAuthors, ScoresTheAuthorsNutsAndGtsamAgainstNsfg) {
  NSFG_REQUIRE_SHARED_DATA();
  const std::string dir = ::testing::TempDir() + "/nsfg_eval_authors";
  std::filesystem::remove_all(dir);
  const std::string fg = testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg");
  const std::string runs = testing::SharedData("SingleRobotRangeOnly/seed1/reference_runs/");
  ASSERT_EQ(Nsfg("solve " + fg + " --step 2 --threads 2 --quiet --out " + dir).status, 0);
  auto score = [&](const std::string& cand) {
    const CliRun r = Nsfg("eval --json --problem " + fg + " --step 2 --reference " + dir +
                          " --candidate " + cand);
    EXPECT_EQ(r.status, 0) << r.out;
    return nlohmann::json::parse(r.out);
  };
  const nlohmann::json nuts = score(runs + "nuts1/step2.sample");
  const nlohmann::json gtsam = score(runs + "gtsam/step2");
  const nlohmann::json dyn = score(runs + "dyn1/step2.sample");
  // NUTS sits in one L0 mode; GTSAM in the spurious one; the authors' NSFG
  // samples are far closer to ours than either (docs/MODEL.md §12.2).
  const double floor = dyn["distances"]["mmd2"]["noise_floor"].get<double>();
  EXPECT_GT(nuts["distances"]["mmd2"]["value"].get<double>(), 0.1);
  EXPECT_GT(gtsam["distances"]["mmd2"]["value"].get<double>(), 0.1);
  EXPECT_LT(dyn["distances"]["mmd2"]["value"].get<double>(), 0.02 + floor);
  EXPECT_GT(gtsam["candidate"]["rmse"]["rmse"].get<double>(), 50.0);
  // C2ST: one of two equally weighted, well separated modes against both
  // has Bayes accuracy 1/2 * 1 + 1/2 * 1/2 = 0.75; the authors' NSFG is
  // close to the floor.
  EXPECT_NEAR(nuts["c2st"]["accuracy"].get<double>(), 0.75, 0.05);
  EXPECT_LT(dyn["c2st"]["accuracy"].get<double>(), dyn["c2st"]["noise_floor"].get<double>() + 0.1);
}

}  // namespace
}  // namespace nsfg
