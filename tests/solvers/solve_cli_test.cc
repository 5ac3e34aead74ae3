// End-to-end checks of `nsfg solve`: the files it writes, their schema,
// reproducibility, and refusals with exit status 2.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "results/npy.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::ReadFileText;

using testing::CliRun;
using testing::Nsfg;

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/nsfg_solve_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Each test has its own folder (ctest runs tests as parallel processes)
// holding a generated 14-D range-only problem.
class SolveCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_store_ = TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    dir_ = &dir_store_;
    const CliRun gen = Nsfg("generate range-only --seed 2 --out " + *dir_ + "/ro.fg");
    ASSERT_EQ(gen.status, 0) << gen.out;
  }
  std::string dir_store_;
  const std::string* dir_ = nullptr;
};

TEST_F(SolveCli, WritesResultSamplesAndWeightedPoints) {
  const std::string out = *dir_ + "/run";
  const CliRun r =
      Nsfg("solve " + *dir_ + "/ro.fg --step 2 --nlive 200 --seed 5 --quiet --out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadFileText(out + "/result.json"));
  for (const char* key : {"program", "version", "git_commit", "build_type", "dependencies", "host",
                          "date", "schema_version"})
    EXPECT_TRUE(j["context"].contains(key)) << key;
  const nlohmann::json& s = j["statistics"];
  for (const char* key : {"log_evidence", "log_evidence_error", "information", "num_iterations",
                          "num_calls", "wall_seconds", "dimension", "num_samples", "status"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_EQ(s["status"], "converged");
  EXPECT_EQ(s["dimension"], 11);
  EXPECT_EQ(j["options"]["nlive"], 200);
  EXPECT_EQ(j["options"]["seed"], 5);
  EXPECT_EQ(j["options"]["target"], "exact");
  EXPECT_EQ(j["problem"]["step"], 2);
  // CSV header and the .npy matrix agree with the statistics.
  std::ifstream csv(out + "/samples.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "X0.x,X0.y,X0.theta,L0.x,L0.y,X1.x,X1.y,X1.theta,X2.x,X2.y,X2.theta");
  const Eigen::MatrixXd samples = ReadNpy(out + "/samples.npy");
  EXPECT_EQ(samples.rows(), s["num_samples"].get<int>());
  EXPECT_EQ(samples.cols(), 11);
  const Eigen::MatrixXd weighted = ReadNpy(out + "/weighted.npy");
  EXPECT_EQ(weighted.cols(), 14);  // coordinates + log_weight, log_likelihood, log_volume
  EXPECT_EQ(j["files"]["weighted_columns"].size(), 14u);
  // The log-weights are normalised.
  double m = weighted.col(11).maxCoeff(), sum = 0.0;
  for (int i = 0; i < weighted.rows(); ++i) sum += std::exp(weighted(i, 11) - m);
  EXPECT_NEAR(m + std::log(sum), 0.0, 1e-9);
}

TEST_F(SolveCli, SameSeedSameNumbersWhateverTheThreads) {
  std::string csv[3];
  for (int t = 0; t < 3; ++t) {
    const std::string out = *dir_ + "/threads" + std::to_string(t);
    const std::string threads = t == 2 ? "2" : "1";
    const CliRun r =
        Nsfg("solve " + *dir_ + "/ro.fg --step 1 --nlive 150 --seed 8 --quiet --threads " +
             threads + " --out " + out);
    ASSERT_EQ(r.status, 0) << r.out;
    csv[t] = ReadFileText(out + "/samples.csv");
  }
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_EQ(csv[0], csv[2]);
}

TEST_F(SolveCli, BadOptionsExitTwoBeforeWork) {
  const std::string out = *dir_ + "/bad";
  for (const std::string args :
       {"--nlive 1", "--dlogz -1", "--sampler gibbs", "--target best", "--tree bfs",
        "--solver magic", "--threads 0", "--step 9", "--box 1,0,0,1 --solver ns-uniform",
        "--solver nuts --chains 0", "--solver nuts --target-accept 1.5",
        "--solver nuts --init zeros"}) {
    const CliRun r = Nsfg("solve " + *dir_ + "/ro.fg --quiet --out " + out + " " + args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.out;
    EXPECT_EQ(r.out.rfind("nsfg: ", 0), 0u) << args << ": " << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/result.json"));
}

TEST_F(SolveCli, GraphsWithoutARootAreRefusedWithTheReason) {
  const std::string file = *dir_ + "/no_prior.fg";
  std::ofstream(file) << "Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 20 0 0\n"
                         "Factor SE2RelativeGaussianLikelihoodFactor X0 X1 20 0 0 covariance 1 0 0 "
                         "0 1 0 0 0 1\n";
  const CliRun r = Nsfg("solve " + file + " --quiet --out " + *dir_ + "/no_prior");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out,
            "nsfg: cannot build the NSFG spanning tree: the graph has no prior factor that can "
            "root it; give a box (--box xmin,xmax,ymin,ymax) or a Gaussian prior "
            "(--unreached-prior gaussian) to put every variable on that prior (with a box this is "
            "NS(UnifPr))\n");
  // With the box given, both poses are on it (hybrid NSFG with no tree).
  const CliRun boxed =
      Nsfg("solve " + file + " --quiet --box -10,40,-20,20 --nlive 100 --dlogz 0.5 --out " + *dir_ +
           "/boxed");
  EXPECT_EQ(boxed.status, 0) << boxed.out;
}

TEST_F(SolveCli, EverySolverWritesTheSameFiles) {
  for (const std::string solver : {"ns-uniform", "map-laplace", "smc", "nuts"}) {
    const std::string out = *dir_ + "/" + solver;
    const std::string extra = solver == "smc"    ? " --num-particles 300"
                              : solver == "nuts" ? " --chains 3 --tune 200 --draws 100"
                                                 : " --nlive 150";
    const CliRun r = Nsfg("solve " + *dir_ + "/ro.fg --step 1 --quiet --seed 3 --solver " + solver +
                          extra + " --out " + out);
    ASSERT_EQ(r.status, 0) << solver << ": " << r.out;
    const nlohmann::json j = nlohmann::json::parse(ReadFileText(out + "/result.json"));
    EXPECT_EQ(j["solver"], solver);
    EXPECT_EQ(j["statistics"]["status"], "converged") << solver;
    EXPECT_EQ(j["statistics"]["dimension"], 8) << solver;
    EXPECT_GT(j["statistics"]["num_samples"].get<int>(), 100) << solver;
    EXPECT_EQ(ReadNpy(out + "/samples.npy").cols(), 8) << solver;
    // `options` records the fields this solver uses.
    EXPECT_EQ(j["options"].contains("nlive"), solver == "ns-uniform") << solver;
    if (solver == "nuts") {
      EXPECT_EQ(j["options"]["nuts"]["chains"], 3);
      EXPECT_EQ(j["statistics"]["num_samples"], 300);
      EXPECT_TRUE(j["diagnostics"]["nuts"]["convergence"].contains("max_split_rhat"));
    }
  }
}

TEST_F(SolveCli, AFailedRunDoesNotReplaceAGoodResult) {
  const std::string out = *dir_ + "/keep";
  ASSERT_EQ(Nsfg("solve " + *dir_ + "/ro.fg --step 1 --nlive 100 --quiet --out " + out).status, 0);
  const std::string before = ReadFileText(out + "/result.json");
  EXPECT_EQ(Nsfg("solve " + *dir_ + "/ro.fg --step 7 --quiet --out " + out).status, 2);
  EXPECT_EQ(ReadFileText(out + "/result.json"), before);
}

}  // namespace
}  // namespace nsfg
