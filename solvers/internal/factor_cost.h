// The Ceres cost of one factor: its MAP residual (Factor::MapResidual), whose
// values and Jacobians the factor computes from its templated error function
// by forward AD (problems/factors/factor_impl.h). This adapter is the only
// place where a factor meets the Ceres library; nsfg::problems uses only the
// header-only ceres::Jet (docs/ARCHITECTURE.md, "The factor seam").
#pragma once

#include <ceres/cost_function.h>

#include <memory>
#include <string>

#include "problems/core.h"
#include "problems/factor.h"

namespace nsfg::internal {

// Parameter blocks in key order, one per key, of the key's dimension.
// Borrows the factor, which must outlive the cost (the graph owns it).
class FactorCost final : public ceres::CostFunction {
 public:
  explicit FactorCost(const Factor& factor) : factor_(factor) {
    NSFG_CHECK(factor.MapResidualDimension() > 0) << factor.TypeName() << " has no MAP cost";
    set_num_residuals(factor.MapResidualDimension());
    for (Space s : factor.KeySpaces())
      mutable_parameter_block_sizes()->push_back(SpaceDimension(s));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return factor_.MapResidual(parameters, residuals, jacobians);
  }

 private:
  const Factor& factor_;
};

// The cost of `factor`; throws InputError for a class without a MAP cost.
inline std::unique_ptr<ceres::CostFunction> MakeFactorCost(const Factor& factor) {
  if (factor.MapResidualDimension() == 0)
    throw InputError(std::string("map-laplace: factor class ") + factor.TypeName() +
                     " has no MAP cost");
  return std::make_unique<FactorCost>(factor);
}

}  // namespace nsfg::internal
