#include "problems/factor.h"

#include <Eigen/Core>

#include "problems/core.h"

namespace nsfg {

double Factor::LogLikelihood(const Values& values) const {
  std::vector<const double*> pointers;
  std::vector<Eigen::VectorXd> copies;
  copies.reserve(keys_.size());
  for (const Key& key : keys_) copies.push_back(values.At(key));
  for (const auto& c : copies) pointers.push_back(c.data());
  return LogLikelihood(pointers.data());
}

void Factor::Residual(const double* const*, double*) const {
  NSFG_CHECK(false) << TypeName() << " has no least-squares residual";
}

bool Factor::MapResidual(const double* const*, double*, double* const*) const {
  NSFG_CHECK(false) << TypeName() << " has no MAP cost";
  return false;
}

void Factor::Generate(int child, const double*, const double* const*, double*) const {
  NSFG_CHECK(false) << TypeName() << " cannot generate variable slot " << child;
}

void Factor::GenerateFromNormals(int child, const double*, const double* const*, double*) const {
  NSFG_CHECK(false) << TypeName() << " has no normal-space rule for slot " << child;
}

}  // namespace nsfg
