#include "metrics/association.h"

#include <gtest/gtest.h>

#include "problems/core.h"

namespace nsfg {
namespace {

std::vector<HypothesisWeights> Reference() {
  return {{3, "X1", {"L0", "L1", "L2"}, {0.5, 0.3, 0.2}}, {7, "X2", {"L0", "L1"}, {1.0, 0.0}}};
}

TEST(AssociationWeights, ExactErrors) {
  std::vector<HypothesisWeights> cand = {{7, "X2", {"L0", "L1"}, {0.9, 0.1}},
                                         {3, "X1", {"L0", "L1", "L2"}, {0.2, 0.3, 0.5}}};
  const AssociationWeightError e = CompareAssociationWeights(cand, Reference());
  ASSERT_EQ(e.factors.size(), 2u);
  EXPECT_EQ(e.factors[0].factor, 3);  // reference order
  EXPECT_EQ(e.factors[0].observer, "X1");
  EXPECT_NEAR(e.factors[0].max_abs_difference, 0.3, 1e-15);
  EXPECT_NEAR(e.factors[0].total_variation, 0.3, 1e-15);  // (0.3 + 0 + 0.3) / 2
  EXPECT_NEAR(e.factors[1].max_abs_difference, 0.1, 1e-15);
  EXPECT_NEAR(e.factors[1].total_variation, 0.1, 1e-15);
  EXPECT_NEAR(e.max_abs_difference, 0.3, 1e-15);
  EXPECT_NEAR(e.max_total_variation, 0.3, 1e-15);
  EXPECT_NEAR(e.mean_total_variation, 0.2, 1e-15);
}

TEST(AssociationWeights, TotalVariationDiffersFromMaxForThreeHypotheses) {
  const std::vector<HypothesisWeights> ref = {{0, "X0", {"A", "B", "C"}, {0.6, 0.2, 0.2}}};
  const std::vector<HypothesisWeights> cand = {{0, "X0", {"A", "B", "C"}, {0.2, 0.4, 0.4}}};
  const AssociationWeightError e = CompareAssociationWeights(cand, ref);
  EXPECT_NEAR(e.max_abs_difference, 0.4, 1e-15);
  EXPECT_NEAR(e.max_total_variation, 0.4, 1e-15);  // (0.4 + 0.2 + 0.2) / 2
  const std::vector<HypothesisWeights> cand2 = {{0, "X0", {"A", "B", "C"}, {0.5, 0.2, 0.3}}};
  const AssociationWeightError e2 = CompareAssociationWeights(cand2, ref);
  EXPECT_NEAR(e2.max_abs_difference, 0.1, 1e-15);
  EXPECT_NEAR(e2.max_total_variation, 0.1, 1e-15);
}

TEST(AssociationWeights, IdenticalAndEmptyAreZero) {
  const AssociationWeightError e = CompareAssociationWeights(Reference(), Reference());
  EXPECT_EQ(e.max_abs_difference, 0.0);
  EXPECT_EQ(e.mean_total_variation, 0.0);
  const AssociationWeightError none = CompareAssociationWeights({}, {});
  EXPECT_TRUE(none.factors.empty());
  EXPECT_EQ(none.max_total_variation, 0.0);
}

void ExpectError(const std::vector<HypothesisWeights>& cand, const std::string& text) {
  try {
    CompareAssociationWeights(cand, Reference());
    ADD_FAILURE() << "no error, expected " << text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(AssociationWeights, MismatchesAreErrors) {
  std::vector<HypothesisWeights> c = Reference();
  c.pop_back();
  ExpectError(c, "the candidate has 1 data-association factors, the reference 2");
  c = Reference();
  c[1].factor = 8;
  ExpectError(c, "reference factor 7 (observer X2) has no candidate weights");
  c = Reference();
  c[0].observed = {"L0", "L2", "L1"};
  ExpectError(c, "factor 3 (observer X1) has different observer or hypotheses");
  c = Reference();
  c[0].weights = {0.5, 0.3, 0.3};
  ExpectError(c, "candidate factor 3 (observer X1): weights sum to 1.1");
  c = Reference();
  c[1].weights = {1.0};
  ExpectError(c, "candidate factor 7 (observer X2): 1 weights for 2 hypotheses");
  c = Reference();
  c[1].weights = {1.5, -0.5};
  ExpectError(c, "weights must be finite and >= 0");
}

}  // namespace
}  // namespace nsfg
