// Every class in the factor-class table has a MAP cost (Factor::MapResidual
// through the Ceres adapter solvers/internal/factor_cost.h): for every
// example of every entry, the cost builds, evaluates to finite residuals,
// its Jacobian (forward AD inside the factor) agrees with central
// differences of its residuals, and the residual is what the factor's
// density says it is (the whitened residual of Gaussian factors, 0.5 r^2 =
// -l for the sensor network's unobserved term).
#include "solvers/internal/factor_cost.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/random.h"

namespace nsfg {
namespace {

using Point = std::vector<std::vector<double>>;

Problem ReadExample(const std::string& name, const std::string& fields) {
  std::istringstream in(std::string(kFactorExampleVariables) + "Factor " + name + " " + fields +
                        "\n");
  return ReadFg(in, "example.fg");
}

std::vector<const double*> Pointers(const Point& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  return p;
}

std::vector<double> Residuals(const ceres::CostFunction& cost, const Point& x) {
  std::vector<double> r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(Pointers(x).data(), r.data(), nullptr));
  return r;
}

// The example's variables near their listed values (scale 1 in the plane,
// 0.3 rad in heading).
Point RandomPoint(const Problem& p, const Factor& f, Rng* rng) {
  Point x;
  for (const Key& k : f.keys()) {
    const Eigen::VectorXd& v = p.ground_truth.At(k);
    std::vector<double> c(v.data(), v.data() + v.size());
    for (std::size_t j = 0; j < c.size(); ++j) c[j] += (j == 2 ? 0.3 : 1.0) * rng->Normal();
    x.push_back(c);
  }
  return x;
}

TEST(FactorCost, EveryTableClassHasAMapCostWithCorrectJacobian) {
  Rng rng(77, 3);
  int checked = 0;
  for (const FactorClass& c : FactorClasses()) {
    ASSERT_FALSE(c.examples.empty()) << c.name;
    for (const std::string& fields : c.examples) {
      const Problem p = ReadExample(c.name, fields);
      const Factor& f = *p.graph.factors()[0];
      ASSERT_GT(f.MapResidualDimension(), 0) << c.name << " has no MAP cost";
      const std::unique_ptr<ceres::CostFunction> cost = internal::MakeFactorCost(f);
      ASSERT_EQ(cost->num_residuals(), f.MapResidualDimension());
      ASSERT_EQ(cost->parameter_block_sizes().size(), f.keys().size());
      const int m = cost->num_residuals();
      for (int trial = 0; trial < 20; ++trial) {
        const Point x = RandomPoint(p, f, &rng);
        std::vector<double> r(m);
        std::vector<std::vector<double>> jac;
        std::vector<double*> jac_ptr;
        for (const auto& v : x) jac.emplace_back(m * v.size(), std::nan(""));
        for (auto& v : jac) jac_ptr.push_back(v.data());
        ASSERT_TRUE(cost->Evaluate(Pointers(x).data(), r.data(), jac_ptr.data())) << c.name;
        const std::vector<double> r0 = Residuals(*cost, x);
        for (int i = 0; i < m; ++i) {
          ASSERT_TRUE(std::isfinite(r[i])) << c.name << " [" << fields << "]";
          // The value with and without Jacobians agrees (AD's value part).
          EXPECT_NEAR(r[i], r0[i], 1e-12 * std::max(1.0, std::abs(r0[i]))) << c.name;
        }
        for (std::size_t b = 0; b < x.size(); ++b)
          for (std::size_t j = 0; j < x[b].size(); ++j) {
            const double h = 1e-6 * std::max(1.0, std::abs(x[b][j]));
            Point up = x, down = x;
            up[b][j] += h;
            down[b][j] -= h;
            const std::vector<double> ru = Residuals(*cost, up);
            const std::vector<double> rd = Residuals(*cost, down);
            for (int i = 0; i < m; ++i) {
              const double fd = (ru[i] - rd[i]) / (2.0 * h);
              const double ad = jac[b][i * x[b].size() + j];
              EXPECT_NEAR(ad, fd, 1e-5 * std::max(1.0, std::abs(ad)))
                  << c.name << " [" << fields << "] key " << f.keys()[b] << " coordinate " << j
                  << " residual " << i;
              ++checked;
            }
          }
      }
    }
  }
  EXPECT_GT(checked, 2000);
}

// Gaussian factors (ResidualDimension() > 0): the MAP residual is the
// whitened residual. The unobserved sensor term: 0.5 r^2 = -l.
TEST(FactorCost, MapResidualIsTheFactorsLeastSquaresForm) {
  Rng rng(78, 3);
  int gaussian = 0, unobserved = 0;
  for (const FactorClass& c : FactorClasses())
    for (const std::string& fields : c.examples) {
      const Problem p = ReadExample(c.name, fields);
      const Factor& f = *p.graph.factors()[0];
      const auto* sensor = dynamic_cast<const SensorRangeFactor*>(&f);
      for (int trial = 0; trial < 10; ++trial) {
        const Point x = RandomPoint(p, f, &rng);
        std::vector<double> r(f.MapResidualDimension());
        ASSERT_TRUE(f.MapResidual(Pointers(x).data(), r.data(), nullptr));
        if (f.ResidualDimension() > 0) {
          ASSERT_EQ(f.ResidualDimension(), f.MapResidualDimension()) << c.name;
          std::vector<double> w(f.ResidualDimension());
          f.Residual(Pointers(x).data(), w.data());
          EXPECT_EQ(r, w) << c.name;
          ++gaussian;
        } else if (sensor != nullptr && !sensor->observed()) {
          const double l = f.LogLikelihood(Pointers(x).data());
          EXPECT_NEAR(0.5 * r[0] * r[0], -l, 1e-12 * std::max(1.0, -l));
          ++unobserved;
        }
      }
    }
  EXPECT_GT(gaussian, 100);
  EXPECT_GT(unobserved, 10);
}

// Mixtures: the max-mixture picks the best component, r = [r_k*; pad;
// offset]; the offset row is 0 for the component with the largest
// log-weight-normaliser.
TEST(FactorCost, MaxMixtureResidualIsTheBestComponents) {
  const Problem p = ReadExample("AmbiguousDataAssociationFactor",
                                "Observer X0 Observed L0 L1 Weights 0.5 0.5 Binary "
                                "SE2R2RangeGaussianLikelihoodFactor Observation 4 Sigma 0.8");
  const auto& da = dynamic_cast<const DataAssociationFactor&>(*p.graph.factors()[0]);
  ASSERT_EQ(da.MapResidualDimension(), 2);
  // X0 at (0, 0): L0 = (3, 3) is 4.24 away, L1 = (-2, 4) 4.47: L0 wins.
  const Point x = {{0.0, 0.0, 0.1}, {3.0, 3.0}, {-2.0, 4.0}};
  std::vector<double> r(2);
  ASSERT_TRUE(da.MapResidual(Pointers(x).data(), r.data(), nullptr));
  EXPECT_DOUBLE_EQ(r[0], (std::sqrt(18.0) - 4.0) / 0.8);
  EXPECT_EQ(r[1], 0.0);  // equal weights and noise: no offset
}

// A minimal factor outside the table, without a MAP residual.
class NoCost : public FactorImpl<NoCost> {
 public:
  NoCost() : FactorImpl({"A"}) {}
  const char* TypeName() const override { return "NoCost"; }
  FactorRole Role() const override { return FactorRole::kUnary; }
  std::vector<Space> KeySpaces() const override { return {Space::kR2}; }
  template <typename T>
  T Evaluate(const T* const* x) const {
    return -x[0][0] * x[0][0];
  }
  std::string FgFields() const override { return "A"; }
};

TEST(FactorCost, AClassWithoutAMapCostIsRefusedByName) {
  const NoCost f;
  EXPECT_EQ(f.MapResidualDimension(), 0);
  try {
    internal::MakeFactorCost(f);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "map-laplace: factor class NoCost has no MAP cost");
  }
}

}  // namespace
}  // namespace nsfg
