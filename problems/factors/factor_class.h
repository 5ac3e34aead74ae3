// The factor-class table: one entry per .fg class name, each with how to read
// the class's .fg line, how to build it as a mixture component, and example
// lines that the table tests run through every capability. The class writes
// its own line (Factor::FgFields) and provides its MAP cost
// (Factor::MapResidual); the .fg reader (problems/fg_io.cc), the mixtures'
// "Binary" field (MakeBinaryFactor) and the tests read this table only.
//
// To add a class: its header under problems/factors/ (the class and a
// static FgClasses() returning its entries) and one line in FactorClasses()
// (problems/factors/factor_class.cc); see docs/ARCHITECTURE.md.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "problems/factor.h"
#include "problems/internal/text_parse.h"

namespace nsfg {

// One tokenised .fg line "Factor <Class> <fields...>" (token 0 "Factor",
// token 1 the class) and the helpers that report errors against it as
// "path:line: message".
class FgLine : public internal::TokenLine {
 public:
  using TokenLine::TokenLine;

  // Requires exactly n fields after the first two tokens ("Factor Class").
  void ExpectFields(int n, const std::string& usage) const {
    if (size() - 2 != n)
      Fail((*this)[1] + " needs " + std::to_string(n) + " fields (" + usage + "), got " +
           std::to_string(size() - 2));
  }

  void Keyword(int i, const std::string& expected) const {
    if (i >= size() || (*this)[i] != expected)
      Fail("expected keyword \"" + expected + "\", got \"" + (i < size() ? (*this)[i] : "") + "\"");
  }

  template <int N>
  Eigen::Matrix<double, N, N> Matrix(int first, const std::string& field) const {
    Eigen::Matrix<double, N, N> m;
    for (int r = 0; r < N; ++r)
      for (int c = 0; c < N; ++c)
        m(r, c) = Number(first + N * r + c,
                         field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    return m;
  }

  // Index of `keyword` at or after `from`, or -1.
  int Find(const std::string& keyword, int from) const {
    for (int i = from; i < size(); ++i)
      if ((*this)[i] == keyword) return i;
    return -1;
  }
};

// Builds the binary factor between key1 and key2 with measurement z and
// noise `sigma` (one standard deviation, or n*n row-major covariance numbers
// for an n-dimensional measurement), as the mixture factors' "Binary" field
// does (docs/FORMATS.md §2.3).
using MakeComponentFn = std::unique_ptr<Factor> (*)(const Key& key1, const Key& key2,
                                                    const std::vector<double>& z,
                                                    const std::vector<double>& sigma);

struct FactorClass {
  // The .fg class name; Factor::TypeName() of what `parse` builds.
  const char* name;
  // Builds the factor of a line whose token 1 is `name`. Throws through
  // FgLine::Fail, or InputError naming the field (the reader adds path:line).
  FactorPtr (*parse)(const FgLine& line);
  // Null if the class cannot be a mixture component.
  MakeComponentFn make_component;
  // Field lists (after "Factor <name>") of valid lines over the variables of
  // kFactorExampleVariables, at least one per class and one per variant
  // (covariance / information, observed / unobserved, ...). The gradient,
  // MAP-cost and writer tests run every one of them.
  std::vector<std::string> examples;
};

// The variables the examples refer to (.fg Variable lines).
inline constexpr const char* kFactorExampleVariables =
    "Variable Pose SE2 X0 0 0 0.1\n"
    "Variable Pose SE2 X1 2 0.5 0.5\n"
    "Variable Pose SE2 X2 -1 2 -2.5\n"
    "Variable Landmark R2 L0 3 3\n"
    "Variable Landmark R2 L1 -2 4\n"
    "Variable Landmark R2 L2 5 -1\n"
    "Variable Landmark R2 L3 0 -4\n"
    "Variable Landmark R2 L4 -3 -2\n";

// Every class the .fg reader knows, one entry per name.
const std::vector<FactorClass>& FactorClasses();
// The entry named `name`, or nullptr.
const FactorClass* FindFactorClass(const std::string& name);

// The component of class `type_name` (its entry's make_component). Throws
// InputError naming the field for a class that cannot be a component
// ("unknown Binary factor class") or wrong field sizes.
std::unique_ptr<Factor> MakeBinaryFactor(const std::string& type_name, const Key& key1,
                                         const Key& key2, const std::vector<double>& z,
                                         const std::vector<double>& sigma);

namespace internal {

// Field checks shared by the classes' constructors: InputError
// "<field> must be positive and finite, got v" / "<field> must be finite".
void RequirePositive(double value, const char* field);
void RequireFinite(double value, const char* field);

// The sizes of a component's Observation (nz numbers) and Sigma (1 or
// nz * nz numbers, `what` says which); throws InputError naming the class.
void CheckComponentFields(const std::string& type_name, const std::vector<double>& z,
                          const std::vector<double>& sigma, std::size_t nz, const char* what);

// A component's covariance from its Sigma field: sigma^2 I for one number,
// else the row-major N x N matrix (validated by GaussianNoise).
template <int N>
Eigen::Matrix<double, N, N> ComponentCovariance(const std::vector<double>& sigma) {
  Eigen::Matrix<double, N, N> cov = Eigen::Matrix<double, N, N>::Identity();
  if (sigma.size() == 1) {
    RequirePositive(sigma[0], "Sigma");
    cov *= sigma[0] * sigma[0];
  } else {
    cov = Eigen::Map<const Eigen::Matrix<double, N, N, Eigen::RowMajor>>(sigma.data());
  }
  return cov;
}

}  // namespace internal

}  // namespace nsfg
