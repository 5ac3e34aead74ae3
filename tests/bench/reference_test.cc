// Certified references (bench/reference.h): a correct sampler is certified
// and its evidence is right; a broken sampler, a starved budget or a single
// run are not certified; the reported error is calibrated over independent
// seeds; the `nsfg reference` verb writes the documented files and exit
// statuses.
#include "bench/reference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/reference_store.h"
#include "bench/solve_output.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "results/npy.h"
#include "tests/common/linear_gaussian.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/seed1.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::CliRun;
using testing::Nsfg;
using testing::ReadFileText;

const ReferenceCheck* FindCheck(const Reference& ref, const std::string& name) {
  for (const ReferenceCheck& c : ref.checks)
    if (c.name == name) return &c;
  return nullptr;
}

std::string Describe(const Reference& ref) { return ref.SummaryMarkdown(); }

TEST(Reference, LinearGaussianIsCertifiedWithTheExactEvidence) {
  const testing::LinearGaussian lg = testing::MakeChainWithLoops();
  ReferenceOptions o;
  o.seed = 41;
  o.threads = 2;
  o.solver.nested.nlive = 400;
  const Reference ref = BuildReference(lg.graph, o);
  ASSERT_TRUE(ref.certified) << Describe(ref);
  EXPECT_EQ(ref.runs.size(), 4u);
  EXPECT_EQ(ref.run_samplers[0], "rwalk");
  EXPECT_EQ(ref.run_samplers[1], "slice");
  EXPECT_NEAR(ref.pooled.log_evidence, lg.log_evidence, 3 * ref.pooled.log_evidence_error);
  EXPECT_GE(ref.pooled.samples.size(), 10000);
  // The pooled run has the live points of all runs.
  EXPECT_EQ(ref.pooled.nlive, 1600);
  for (const char* name :
       {"converged", "insertion_index", "log_evidence_chi2", "marginal_ks", "posterior_c2st"}) {
    const ReferenceCheck* c = FindCheck(ref, name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_TRUE(c->applicable && c->passed) << name;
  }
  EXPECT_FALSE(FindCheck(ref, "association_weights")->applicable);
  // Posterior mean within Monte-Carlo error of the pooled samples.
  const Eigen::VectorXd mean = ref.pooled.samples.samples.colwise().mean();
  const double n_eff = ref.pooled.weighted.EffectiveSampleSize();
  for (int i = 0; i < mean.size(); ++i)
    EXPECT_NEAR(mean[i], lg.mean[i], 5 * std::sqrt(lg.covariance(i, i) / n_eff)) << i;
}

// A random walk of one step per new point (the fixed rule) barely moves from
// its start: the insertion indices are far from uniform and the certificate
// fails, on a problem whose evidence is known. The default (adaptive work
// per point) is certified there and right.
TEST(Reference, OneStepRandomWalkFailsTheInsertionIndexCheck) {
  LinearGaussianOptions lo;
  lo.num_poses = 5;  // 10-D
  const Problem p = GenerateLinearGaussian(lo, 2);
  const GaussianTruth truth = ExactLinearGaussianPosterior(p.graph);
  ReferenceOptions o;
  o.seed = 42;
  o.threads = 2;
  o.samplers = {"rwalk"};
  o.solver.nested.nlive = 400;
  o.solver.nested.walks = 1;
  o.solver.nested.adaptive_work = false;  // exactly one step (adaptive: a floor)
  const Reference ref = BuildReference(p.graph, o);
  EXPECT_FALSE(ref.certified);
  const ReferenceCheck* c = FindCheck(ref, "insertion_index");
  ASSERT_NE(c, nullptr);
  EXPECT_FALSE(c->passed) << Describe(ref);
  EXPECT_LT(c->statistic, 1e-4);
  const std::vector<std::string> failed = ref.FailedChecks();
  EXPECT_NE(std::find(failed.begin(), failed.end(), "insertion_index"), failed.end());
  // The same graph with the default walk is certified and right.
  ReferenceOptions good = o;
  good.solver.nested.walks = 25;
  good.solver.nested.adaptive_work = true;
  good.samplers = {"rwalk", "slice"};
  const Reference ok = BuildReference(p.graph, good);
  EXPECT_TRUE(ok.certified) << Describe(ok);
  EXPECT_NEAR(ok.pooled.log_evidence, truth.log_evidence, 3 * ok.pooled.log_evidence_error);
}

// marginal_ks has power where it should and not where it should not:
// four runs of one graph pass it, and replacing one run by a run of the
// same graph with P0's prior moved by half its sd in x (every pose moves by
// as much, 0.4-0.9 posterior sd) fails it on an x column, by orders of
// magnitude, even though the runs' spread of that run is in the
// measurement of the scatter between runs (the inflation is capped).
TEST(Reference, MarginalKsFailsARunWhosePosteriorIsShifted) {
  const testing::R2GraphSpec spec = testing::ChainWithLoopsSpec();
  testing::R2GraphSpec moved = spec;
  moved.prior_mean.x() += 0.5 * std::sqrt(spec.prior_covariance(0, 0));
  const FactorGraph graph = testing::BuildGraph(spec);
  const FactorGraph moved_graph = testing::BuildGraph(moved);
  SolverOptions so;
  so.nested.nlive = 400;
  std::vector<SolverResult> runs;
  for (int r = 0; r < 5; ++r) {
    so.seed = 4100 + r;
    so.sampler = r % 2 == 0 ? "rwalk" : "slice";
    runs.push_back(Solve(r < 4 ? graph : moved_graph, so));
    ASSERT_EQ(runs.back().status, SolverStatus::kConverged);
  }
  auto pooled_of = [&](const std::vector<SolverResult>& rs) {
    SampleSet pooled;
    pooled.layout = rs[0].samples.layout;
    int rows = 0;
    for (const SolverResult& r : rs) rows += r.samples.size();
    pooled.samples.resize(rows, pooled.layout.dimension());
    rows = 0;
    for (const SolverResult& r : rs) {
      pooled.samples.middleRows(rows, r.samples.size()) = r.samples.samples;
      rows += r.samples.size();
    }
    return pooled;
  };
  ReferenceOptions o;
  o.seed = 45;
  o.threads = 2;
  const std::vector<SolverResult> same(runs.begin(), runs.begin() + 4);
  const ReferenceCheck agree = MarginalKsCheck(same, pooled_of(same), o);
  EXPECT_EQ(agree.name, "marginal_ks");
  EXPECT_TRUE(agree.passed) << agree.details.dump();
  EXPECT_DOUBLE_EQ(agree.threshold, 0.01 / (4 * 10));
  EXPECT_GE(agree.details["spread_inflation"].get<double>(), 1.0);
  const std::vector<SolverResult> one_moved = {runs[0], runs[1], runs[2], runs[4]};
  const ReferenceCheck moved_check = MarginalKsCheck(one_moved, pooled_of(one_moved), o);
  EXPECT_FALSE(moved_check.passed);
  EXPECT_LT(moved_check.statistic, 1e-3 * moved_check.threshold) << moved_check.details.dump();
  const std::string column = moved_check.details["worst_column"];
  EXPECT_EQ(column.substr(column.size() - 2), ".x") << column;
  EXPECT_LE(moved_check.details["spread_inflation"].get<double>(), kMaxMarginalSpreadInflation);
}

TEST(Reference, BudgetStarvedRunsAreNotCertified) {
  const testing::LinearGaussian lg = testing::MakeChainWithLoops();
  ReferenceOptions o;
  o.seed = 43;
  o.solver.nested.nlive = 200;
  o.solver.nested.max_calls = 3000;
  const Reference ref = BuildReference(lg.graph, o);
  EXPECT_FALSE(ref.certified);
  EXPECT_EQ(ref.pooled.status, SolverStatus::kMaxCalls);
  const ReferenceCheck* c = FindCheck(ref, "converged");
  ASSERT_NE(c, nullptr);
  EXPECT_FALSE(c->passed);
  EXPECT_EQ(c->statistic, 4);
  // Nothing compares unconverged runs.
  EXPECT_EQ(FindCheck(ref, "log_evidence_chi2"), nullptr);
}

TEST(Reference, OneRunIsNotACertificate) {
  const testing::LinearGaussian lg = testing::MakeChainWithLoops();
  ReferenceOptions o;
  o.seed = 44;
  o.runs = 1;
  o.solver.nested.nlive = 200;
  const Reference ref = BuildReference(lg.graph, o);
  EXPECT_FALSE(ref.certified);
  ASSERT_NE(FindCheck(ref, "runs"), nullptr);
  EXPECT_FALSE(FindCheck(ref, "runs")->passed);
}

// The default samplers: rwalk and slice alternate up to 20 dimensions,
// slice only above; an explicit list is kept at any dimension.
TEST(Reference, DefaultSamplersDependOnTheDimension) {
  ReferenceOptions o;
  EXPECT_EQ(o.SamplersFor(14), (std::vector<std::string>{"rwalk", "slice"}));
  EXPECT_EQ(o.SamplersFor(20), (std::vector<std::string>{"rwalk", "slice"}));
  EXPECT_EQ(o.SamplersFor(21), (std::vector<std::string>{"slice"}));
  o.samplers = {"rwalk", "slice"};
  EXPECT_EQ(o.SamplersFor(95), (std::vector<std::string>{"rwalk", "slice"}));
}

TEST(Reference, OptionsAreValidatedBeforeWork) {
  ReferenceOptions o;
  o.runs = 0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = ReferenceOptions();
  o.samplers = {"metropolis"};
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = ReferenceOptions();
  o.solver.solver = "nuts";
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = ReferenceOptions();
  o.solver.association = AssociationMode::kEvidence;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

// Calibration: over 24 independent seeds (one seed per reference), the
// standard deviation of (log Z - exact) / reported error lies in [0.7, 1.3].
// For a standard normal z the sd of 24 draws has a relative sd of ~15 %,
// so the band is about 2 of those either side of 1.
TEST(Reference, ReportedErrorIsCalibratedOnALinearGaussianGraph) {
  const testing::LinearGaussian lg = testing::MakeChainWithLoops();
  std::vector<double> z;
  for (int s = 0; s < 24; ++s) {
    ReferenceOptions o;
    o.seed = 5000 + 7919 * s;
    o.threads = 2;
    o.c2st = false;
    o.solver.nested.nlive = 200;
    o.solver.nested.dlogz = 0.05;
    o.bootstrap_replicates = 100;
    const Reference ref = BuildReference(lg.graph, o);
    ASSERT_EQ(ref.pooled.status, SolverStatus::kConverged);
    z.push_back((ref.pooled.log_evidence - lg.log_evidence) / ref.pooled.log_evidence_error);
  }
  double m = 0, v = 0;
  for (double x : z) m += x / z.size();
  for (double x : z) v += (x - m) * (x - m) / (z.size() - 1);
  const double sd = std::sqrt(v);
  std::cout << "(log Z - truth) / reported error over " << z.size() << " seeds: mean " << m
            << ", sd " << sd << "\n";
  EXPECT_GE(sd, 0.7);
  EXPECT_LE(sd, 1.3);
  EXPECT_LT(std::abs(m), 3 * sd / std::sqrt(z.size())) << "biased evidence";
}

// Seed1 (the authors' range-only data, docs/MODEL.md §12.3: exact-target log Z
// 2.45, 0.03, -2.84 at steps 1-3 by independent Monte Carlo): certified at
// the defaults, within 3 reported errors.
void ExpectSeed1StepCertified(int step) {
  const testing::Seed1& s = testing::LoadSeed1();
  const double expected[] = {0, 2.45, 0.03, -2.84};
  ReferenceOptions o;
  o.seed = 100 + step;
  o.threads = 2;
  const Reference ref = BuildReference(StepGraph(s.problem.graph, s.plan, step), o);
  EXPECT_TRUE(ref.certified) << "step " << step << "\n" << Describe(ref);
  EXPECT_NEAR(ref.pooled.log_evidence, expected[step], 3 * ref.pooled.log_evidence_error + 0.01)
      << step;
}

TEST(ReferenceSeed1, StepsOneAndThreeAreCertifiedAtTheDefaults) {
  NSFG_REQUIRE_SHARED_DATA();
  ExpectSeed1StepCertified(1);
  ExpectSeed1StepCertified(3);
}

// Step 2 is the bimodal mirror-mode step. It was disabled while one slice
// run at seed 102 failed the windowed insertion-index check (cube space,
// adaptive work); in the Gaussian space (NSFG's default since commit
// 03969af) it is certified at seed 102 with log Z 0.03 against the Monte
// Carlo 0.03. Its known weakness is elsewhere: the mirror modes' weights
// drift between runs, and at reference seeds 1-6 two of six references
// failed marginal_ks (README, "Certified references").
TEST(ReferenceSeed1, StepTwoIsCertifiedAtTheDefaults) {
  NSFG_REQUIRE_SHARED_DATA();
  ExpectSeed1StepCertified(2);
}

TEST(ReferenceSeed1, ReportedErrorIsCalibratedAtStepThree) {
  NSFG_REQUIRE_SHARED_DATA();
  const testing::Seed1& s = testing::LoadSeed1();
  const FactorGraph graph = StepGraph(s.problem.graph, s.plan, 3);
  std::vector<double> z;
  for (int k = 0; k < 24; ++k) {
    ReferenceOptions o;
    o.seed = 9000 + 104729 * k;
    o.threads = 2;
    o.c2st = false;
    o.bootstrap_replicates = 100;
    o.solver.nested.nlive = 500;
    o.solver.nested.dlogz = 0.05;
    const Reference ref = BuildReference(graph, o);
    ASSERT_EQ(ref.pooled.status, SolverStatus::kConverged);
    // The Monte-Carlo value's own error (~0.01) is added in quadrature.
    const double err = std::hypot(ref.pooled.log_evidence_error, 0.01);
    z.push_back((ref.pooled.log_evidence - (-2.84)) / err);
  }
  double m = 0, v = 0;
  for (double x : z) m += x / z.size();
  for (double x : z) v += (x - m) * (x - m) / (z.size() - 1);
  const double sd = std::sqrt(v);
  std::cout << "(log Z - truth) / reported error over " << z.size() << " seeds: mean " << m
            << ", sd " << sd << "\n";
  EXPECT_GE(sd, 0.7);
  EXPECT_LE(sd, 1.3);
  EXPECT_LT(std::abs(m), 3.5 * sd / std::sqrt(z.size())) << "biased evidence";
}

// Issue 9's hardest graph: the 54-D multi-robot generator (3 robots x 6
// poses, robots B and C placed only by inter-robot ranges), certified at the
// defaults. It became certifiable with the informative spanning tree (B and
// C chained by their own odometry from one ring each, instead of a ring per
// pose) and periodic ring angles that the sampler keeps in one piece (B0's
// heading is 3.10, at the cut): before, four runs disagreed by up to 4.7 nats
// and no reference of it was certified. The pooled log Z agrees with the
// Laplace evidence of the dominant MAP (-45.09 for seed 1) within its
// non-Gaussianity; the certificate's own bridge-sampling check is the
// sharper test.
TEST(Reference, MultiRobot54DIsCertifiedAtTheDefaults) {
  const Problem p = GenerateMultiRobotRange(MultiRobotRangeOptions{}, 1);
  ASSERT_EQ(p.graph.MakeLayout().dimension(), 54);
  ReferenceOptions o;
  o.seed = 54;
  o.threads = 2;
  const Reference ref = BuildReference(p.graph, o);
  EXPECT_TRUE(ref.certified) << Describe(ref);
  EXPECT_NEAR(ref.pooled.log_evidence, -45.09, 0.5);
}

// ---------------------------------------------------------------------------
// The verb.

class ReferenceCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir(std::string("nsfg_reference_") +
                                 ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const CliRun gen = Nsfg("generate range-only --seed 2 --out " + dir_ + "/ro.fg");
    ASSERT_EQ(gen.status, 0) << gen.out;
  }
  std::string dir_;
};

TEST_F(ReferenceCli, WritesACertifiedReferenceDirectory) {
  const std::string out = dir_ + "/ref";
  const CliRun r = Nsfg("reference " + dir_ +
                        "/ro.fg --step 2 --nlive 300 --seed 3 --threads 2 --quiet --out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("certified"), std::string::npos);
  for (const char* f : {"result.json", "samples.npy", "samples.csv", "weighted.npy",
                        "certificate.json", "certificate.md"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  const nlohmann::json cert = ReadCertificate(out);
  EXPECT_TRUE(cert["certified"].get<bool>());
  EXPECT_TRUE(cert["failed_checks"].empty());
  for (const nlohmann::json& c : cert["checks"]) {
    for (const char* key :
         {"name", "description", "applicable", "passed", "statistic", "comparison", "threshold"})
      EXPECT_TRUE(c.contains(key)) << key;
  }
  const nlohmann::json& p = cert["provenance"];
  EXPECT_EQ(p["graph_sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(p["step"], 2);
  for (const char* key : {"options", "context", "wall_seconds", "num_calls"})
    EXPECT_TRUE(p.contains(key)) << key;
  EXPECT_TRUE(p["context"].contains("git_commit"));
  EXPECT_EQ(cert["runs"].size(), 4u);
  EXPECT_GE(ReadNpy(out + "/samples.npy").rows(), 10000);
  // Same seed, same numbers.
  const CliRun again =
      Nsfg("reference " + dir_ + "/ro.fg --step 2 --nlive 300 --seed 3 --threads 1 --quiet --out " +
           dir_ + "/ref2");
  ASSERT_EQ(again.status, 0) << again.out;
  EXPECT_EQ(ReadCertificate(dir_ + "/ref2")["log_evidence"], cert["log_evidence"]);
  EXPECT_EQ(ReadFileText(dir_ + "/ref2/samples.csv"), ReadFileText(out + "/samples.csv"));
}

TEST_F(ReferenceCli, StarvedBudgetExitsFourAndOneRunExitsFive) {
  const CliRun starved = Nsfg("reference " + dir_ +
                              "/ro.fg --step 2 --nlive 100 --max-calls 500 "
                              "--quiet --out " +
                              dir_ + "/starved");
  EXPECT_EQ(starved.status, 4) << starved.out;
  EXPECT_NE(starved.out.find("check converged failed"), std::string::npos) << starved.out;
  EXPECT_FALSE(ReadCertificate(dir_ + "/starved")["certified"].get<bool>());
  const CliRun single = Nsfg("reference " + dir_ +
                             "/ro.fg --step 2 --nlive 100 --runs 1 --quiet "
                             "--out " +
                             dir_ + "/single");
  EXPECT_EQ(single.status, 5) << single.out;
  const CliRun bad = Nsfg("reference " + dir_ + "/ro.fg --runs 0 --out " + dir_ + "/bad");
  EXPECT_EQ(bad.status, 2) << bad.out;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/bad"));
}

TEST(SolveCliBudget, BudgetStopExitsFourAndSaysSo) {
  const std::string dir = testing::FreshTestDir("nsfg_solve_budget");
  ASSERT_EQ(Nsfg("generate range-only --seed 2 --out " + dir + "/ro.fg").status, 0);
  const CliRun r = Nsfg(
      "solve " + dir + "/ro.fg --step 2 --nlive 100 --max-calls 500 --quiet --out " + dir + "/run");
  EXPECT_EQ(r.status, 4) << r.out;
  EXPECT_NE(r.out.find("not converged"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadFileText(dir + "/run/result.json"));
  EXPECT_EQ(j["statistics"]["status"], "max_calls");
  const CliRun t = Nsfg("solve " + dir + "/ro.fg --step 2 --time-limit 0.000001 --quiet --out " +
                        dir + "/run_t");
  EXPECT_EQ(t.status, 4) << t.out;
  EXPECT_EQ(nlohmann::json::parse(ReadFileText(dir + "/run_t/result.json"))["statistics"]["status"],
            "time_limit");
}

// samples.csv is formatted in row chunks on several threads; the text is
// the same for any thread count, one line per sample plus the header.
TEST(SolveOutput, SamplesCsvDoesNotDependOnThreads) {
  LinearGaussianOptions lo;
  lo.num_poses = 3;
  const Problem p = GenerateLinearGaussian(lo, 2);
  SampleSet s;
  s.layout = p.graph.MakeLayout();
  Rng rng(5);
  s.samples.resize(10000, s.layout.dimension());
  for (int i = 0; i < s.samples.rows(); ++i) {
    for (int j = 0; j < s.samples.cols(); ++j) s.samples(i, j) = rng.Uniform() - 0.5;
  }
  const std::string one = cli::SamplesCsv(s, 1);
  EXPECT_EQ(one, cli::SamplesCsv(s, 3));
  EXPECT_EQ(std::count(one.begin(), one.end(), '\n'), s.size() + 1);
}

}  // namespace
}  // namespace nsfg
