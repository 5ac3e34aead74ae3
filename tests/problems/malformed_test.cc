// A corpus of malformed .fg files (tests/data/malformed), each with the exact
// error text users see: path:line, the field, what was expected.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "problems/fg_io.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

struct Case {
  const char* file;
  const char* message;  // after "<path>:"
};

const std::vector<Case> kCases = {
    {"empty.fg", " the file is empty (no Variable or Factor lines)"},
    {"blank_only.fg", " the file is empty (no Variable or Factor lines)"},
    {"nonnumeric_sigma.fg", "3: expected a number for sigma, got \"abc\""},
    {"negative_sigma.fg", "3: sigma must be positive and finite, got -2"},
    {"nan_range.fg", "3: r must be finite, got \"nan\""},
    {"missing_field.fg",
     "3: SE2R2RangeGaussianLikelihoodFactor needs 4 fields (var1 var2 r sigma), got 3"},
    {"extra_field.fg",
     "3: SE2R2RangeGaussianLikelihoodFactor needs 4 fields (var1 var2 r sigma), got 5"},
    {"undeclared_variable.fg",
     "3: SE2R2RangeGaussianLikelihoodFactor names undeclared variable L9"},
    {"duplicate_variable.fg", "3: duplicate variable name X0"},
    {"unknown_space.fg", "2: unknown variable space \"SE3\" (expected SE2, R2, R1 or Bearing2D)"},
    {"unknown_kind.fg",
     "2: unknown variable kind \"Robot\" (expected Pose, Landmark or Measurement)"},
    {"unknown_factor.fg", "3: unknown factor class \"SE2R2BogusFactor\""},
    {"unknown_record.fg", "2: expected a record type Variable or Factor, got \"Variabel\""},
    {"not_positive_definite.fg", "2: covariance is not positive definite"},
    {"not_symmetric.fg", "2: covariance is not symmetric"},
    {"weights_not_normalized.fg", "4: Weights must sum to 1, got a sum of 1.1"},
    {"weights_negative.fg", "4: Weights must be non-negative and finite, got -0.5"},
    {"mixture_missing_keyword.fg",
     "3: AmbiguousDataAssociationFactor is missing the keyword \"Weights\""},
    {"truth_field_count.fg", "1: variable X0 of space SE2 needs 3 ground-truth values, got 2"},
    {"truth_infinite.fg", "1: X0.y must be finite, got \"inf\""},
    {"between_keyword.fg", "3: expected keyword \"covariance\", got \"information\""},
    {"wrong_space.fg",
     "3: SE2R2RangeGaussianLikelihoodFactor needs variable L0 to be SE2, but it is R2"},
    {"observed_flag.fg", "2: observed_flag must be 0 or 1, got \"2\""},
};

TEST(Malformed, CorpusHasAtLeastFifteenFiles) { EXPECT_GE(kCases.size(), 15u); }

TEST(Malformed, EachFileGivesItsExactError) {
  for (const Case& c : kCases) {
    const std::string path = testing::TestData(std::string("malformed/") + c.file);
    try {
      ReadFgFile(path);
      ADD_FAILURE() << c.file << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), path + ":" + c.message) << c.file;
    }
  }
}

TEST(Malformed, MissingFileNamesThePath) {
  try {
    ReadFgFile("/nonexistent/graph.fg");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/graph.fg: cannot open the file");
  }
}

}  // namespace
}  // namespace nsfg
