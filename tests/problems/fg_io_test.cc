#include "problems/fg_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "problems/factors.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

std::string Write(const Problem& p) {
  std::ostringstream out;
  WriteFg(p, out);
  return out.str();
}

Problem Read(const std::string& text) {
  std::istringstream in(text);
  return ReadFg(in, "<memory>");
}

// A graph with every factor class of docs/FORMATS.md §2.3, numbers chosen to
// need all 17 significant digits.
const char* kEveryFactor = R"(Variable Pose SE2 X0 80.1 40.000000000000007 1.5707963267948966
Variable Pose SE2 X1 80.0 60.0 4.71238898038469
Variable Landmark R2 L0 0.1 -0.30000000000000004
Variable Landmark R2 L1 10 20
Variable Pose R2 P0 0.57 0.91
Variable Pose R2 P1 0.1 0.37
Factor UnarySE2ApproximateGaussianPriorFactor X0 80.0 40.0 1.5707963267948966 covariance 0.01 0.0 0.0 0.0 0.01 0.0 0.0 0.0 0.0004
Factor UnarySE2ApproximateGaussianPriorFactor X1 80.0 60.0 1.5 information 100 1 0 1 100 0 0 0 2500
Factor SE2RelativeGaussianLikelihoodFactor X0 X1 20.0 1.2246467991473533e-15 0.0 covariance 0.04000000000000001 0.001 0.0 0.001 0.0016 0.0 0.0 0.0 0.0004
Factor SE2R2RangeGaussianLikelihoodFactor X0 L0 89.44271909999159 2
Factor SE2SE2RangeGaussianLikelihoodFactor X0 X1 20.000000000000004 2
Factor R2RangeGaussianLikelihoodFactor L0 L1 22.3 0.5
Factor R2RelativeGaussianLikelihoodFactor L0 L1 9.9 20.3 covariance 1 0.1 0.1 2
Factor R2RelativeGaussianLikelihoodFactor P0 P1 -0.47 -0.54 precision 4 0 0 4
Factor UnaryR2GaussianPriorFactor L1 10 20 covariance 0.5 0 0 0.5
Factor UnaryR2GaussianPriorFactor P1 0.1 0.37 precision 100 0 0 100
Factor UncertainUnaryR2RangeGaussianPriorFactor P0 center 0.3 0.7 mu 0.3631 sigma 0.02 observed_flag 1 unobserved_sigma 0.3
Factor UncertainUnaryR2RangeGaussianPriorFactor P1 center 0.5 0.3 mu 0 sigma 0.02 observed_flag 0 unobserved_sigma 0.3
Factor UncertainR2RangeGaussianLikelihoodFactor P0 P1 0.6103 0.02 1 0.3
Factor SE2BearingLikelihoodFactor X0 X1 0.5 0.1
Factor SE2BearingLikelihoodFactor X0 X1 0.5 0.1 0.2 3
Factor UnaryR2RangeGaussianPriorFactor L0 0 0 5 1
Factor AmbiguousDataAssociationFactor Observer X1 Observed L0 L1 Weights 0.5 0.5 Binary SE2R2RangeGaussianLikelihoodFactor Observation 24.494897460297107 Sigma 2
Factor AmbiguousDataAssociationFactor Observer X1 Observed L1 L0 L1 Weights 0.25 0.25 0.5 Binary SE2R2RangeGaussianLikelihoodFactor Observation 24.4 Sigma 2
Factor BinaryFactorWithNullHypo Observer X0 Observed L1 Weights 0.9 0.1 Binary SE2R2RangeGaussianLikelihoodFactor Observation 50 Sigma 2 NullSigmaScale 10
)";

TEST(FgIo, EveryFactorClassRoundTripsLosslessly) {
  const Problem p = Read(kEveryFactor);
  EXPECT_EQ(p.graph.num_variables(), 6);
  EXPECT_EQ(p.graph.num_factors(), 19);
  const std::string once = Write(p);
  const Problem q = Read(once);
  EXPECT_EQ(Write(q), once);
  // Same log posterior to the bit at the ground truth.
  EXPECT_EQ(p.graph.LogPosterior(p.ground_truth), q.graph.LogPosterior(q.ground_truth));
  // Ground truth keeps every digit.
  EXPECT_EQ(q.ground_truth.At("X0")[1], 40.000000000000007);
  EXPECT_EQ(q.ground_truth.At("L0")[1], -0.30000000000000004);
}

TEST(FgIo, DuplicateObservedNamesKeepOneKeyPerVariable) {
  const Problem p = Read(kEveryFactor);
  const auto& da = dynamic_cast<const DataAssociationFactor&>(*p.graph.factors()[17]);
  EXPECT_EQ(da.keys(), (std::vector<Key>{"X1", "L1", "L0"}));
  EXPECT_EQ(da.num_components(), 3);
}

TEST(FgIo, MetadataLineRoundTrips) {
  Problem p = Read(kEveryFactor);
  p.metadata = {{"generator", "test"}, {"seed", 7}};
  const Problem q = Read(Write(p));
  EXPECT_EQ(q.metadata["generator"], "test");
  EXPECT_EQ(q.metadata["seed"], 7);
  EXPECT_EQ(q.metadata["source"], "<memory>");
}

TEST(FgIo, CommentsBlankLinesAndCrLfAreAccepted) {
  const Problem p = Read(
      "# a comment\r\n\r\nVariable Pose SE2 X0 0 0 0\r\n"
      "Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 1 0 0 0 1 0 0 0 1\r\n");
  EXPECT_EQ(p.graph.num_factors(), 1);
}

TEST(FgIo, AtomicWriteLeavesNoTemporaryAndReplacesTheFile) {
  const Problem p = Read(kEveryFactor);
  const std::string dir = ::testing::TempDir() + "/nsfg_fg_io";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/graph.fg";
  WriteFgFile(p, path);
  WriteFgFile(p, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_EQ(Write(ReadFgFile(path)), Write(p));
  // Writing into a missing folder fails cleanly.
  EXPECT_THROW(WriteFgFile(p, dir + "/missing/graph.fg"), InputError);
}

TEST(FgIo, EverySharedFileRoundTripsLosslessly) {
  NSFG_REQUIRE_SHARED_DATA();
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(NSFG_SHARED_DATA)) {
    if (entry.path().extension() != ".fg") continue;
    const Problem p = ReadFgFile(entry.path().string());
    const std::string once = Write(p);
    const Problem q = Read(once);
    EXPECT_EQ(Write(q), once) << entry.path();
    EXPECT_EQ(p.graph.LogPosterior(p.ground_truth), q.graph.LogPosterior(q.ground_truth))
        << entry.path();
    ++files;
  }
  EXPECT_GE(files, 16);
}

}  // namespace
}  // namespace nsfg
