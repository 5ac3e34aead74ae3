// AD gradients of the factors' log-likelihoods (Factor::LogLikelihoodAndGradient)
// and of whole graphs (FlatEvaluator::LogPosteriorAndGradient) against
// central finite differences, for every factor class the .fg reader knows
// (a class without an example in its table entry fails
// FactorGradient.EveryClassHasACase),
// at random points of a fixed seed; the value agrees with LogLikelihood;
// the -inf and non-differentiable conventions.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/math.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

constexpr const char* kVariables = kFactorExampleVariables;

// Factor lines by class (several for classes with variants): the examples of
// the factor-class table (problems/factors/factor_class.h), where each class
// lists its own.
const std::map<std::string, std::vector<std::string>>& Cases() {
  static const std::map<std::string, std::vector<std::string>> cases = [] {
    std::map<std::string, std::vector<std::string>> out;
    for (const FactorClass& c : FactorClasses())
      if (!c.examples.empty()) out[c.name] = c.examples;
    return out;
  }();
  return cases;
}

Problem Parse(const std::string& type, const std::string& fields) {
  std::istringstream in(std::string(kVariables) + "Factor " + type + " " + fields + "\n");
  return ReadFg(in, "gradient_test.fg");
}

struct Eval {
  double value;
  std::vector<std::vector<double>> gradient;
};

Eval AdGradient(const Factor& f, const std::vector<std::vector<double>>& x) {
  std::vector<const double*> p;
  Eval e;
  for (const auto& v : x) {
    p.push_back(v.data());
    e.gradient.emplace_back(v.size(), std::nan(""));
  }
  std::vector<double*> g;
  for (auto& v : e.gradient) g.push_back(v.data());
  e.value = f.LogLikelihoodAndGradient(p.data(), g.data());
  return e;
}

double Value(const Factor& f, const std::vector<std::vector<double>>& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  return f.LogLikelihood(p.data());
}

// Central difference with step h; error O(h^2 f''') + O(eps |f| / h).
double CentralDifference(const Factor& f, std::vector<std::vector<double>> x, int i, int j,
                         double h) {
  const double x0 = x[i][j];
  x[i][j] = x0 + h;
  const double up = Value(f, x);
  x[i][j] = x0 - h;
  const double down = Value(f, x);
  return (up - down) / (2.0 * h);
}

// Random coordinates around the variables' listed values: scale 1 in the
// plane and 0.5 rad in heading (most points), or 6 and pi (far points).
std::vector<std::vector<double>> RandomPoint(const Problem& p, const Factor& f, Rng* rng,
                                             bool far) {
  std::vector<std::vector<double>> x;
  for (const Key& k : f.keys()) {
    const Eigen::VectorXd& v = p.ground_truth.At(k);
    std::vector<double> c(v.data(), v.data() + v.size());
    for (std::size_t j = 0; j < c.size(); ++j)
      c[j] += (j == 2 ? (far ? kPi : 0.5) : (far ? 6.0 : 1.0)) * rng->Normal();
    x.push_back(c);
  }
  return x;
}

TEST(FactorGradient, EveryClassHasACase) {
  for (const std::string& type : FgFactorClassNames())
    EXPECT_TRUE(Cases().count(type)) << "no gradient test case for factor class " << type;
  for (const auto& [type, lines] : Cases()) {
    bool known = false;
    for (const std::string& t : FgFactorClassNames()) known = known || t == type;
    EXPECT_TRUE(known) << type << " is not a class the reader knows";
  }
}

TEST(FactorGradient, AdAgreesWithCentralDifferencesForEveryClass) {
  Rng rng(20240613, 1);
  int checked = 0;
  for (const std::string& type : FgFactorClassNames()) {
    if (!Cases().count(type)) continue;  // reported by EveryClassHasACase
    for (const std::string& fields : Cases().at(type)) {
      const Problem p = Parse(type, fields);
      const Factor& f = *p.graph.factors().back();
      ASSERT_EQ(std::string(f.TypeName()), type);
      for (int trial = 0; trial < 40; ++trial) {
        const auto x = RandomPoint(p, f, &rng, trial % 4 == 3);
        const Eval e = AdGradient(f, x);
        const double v = Value(f, x);
        ASSERT_TRUE(std::isfinite(v)) << type << " " << fields;
        EXPECT_NEAR(e.value, v, 1e-12 * std::max(1.0, std::abs(v))) << type;
        for (std::size_t i = 0; i < x.size(); ++i)
          for (std::size_t j = 0; j < x[i].size(); ++j) {
            const double h = 1e-5 * std::max(1.0, std::abs(x[i][j]));
            const double fd = CentralDifference(f, x, static_cast<int>(i), static_cast<int>(j), h);
            const double ad = e.gradient[i][j];
            // FD error: truncation ~h^2 |f'''| plus rounding ~1e-16 |f| / h.
            const double tol = 1e-5 * std::max(1.0, std::abs(ad)) + 1e-10 * std::abs(v) / h;
            EXPECT_NEAR(ad, fd, tol) << type << " [" << fields << "] key " << f.keys()[i]
                                     << " coordinate " << j << " trial " << trial;
            ++checked;
          }
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(FactorGradient, MinusInfinityAndNonDifferentiablePointsGiveZeroGradient) {
  // Unobserved sensor at distance 0 from its anchor: l = log(1 - 1) = -inf.
  {
    const Problem p = Parse("UncertainUnaryR2RangeGaussianPriorFactor",
                            "L0 center 1 1 mu 3 sigma 0.5 observed_flag 0 unobserved_sigma 4");
    const Eval e = AdGradient(*p.graph.factors().back(), {{1.0, 1.0}});
    EXPECT_EQ(e.value, kNegInf);
    EXPECT_EQ(e.gradient[0][0], 0.0);
    EXPECT_EQ(e.gradient[0][1], 0.0);
  }
  // Range between coincident points: finite value, |t1 - t2| has no
  // derivative there; the gradient is set to 0, not NaN.
  {
    const Problem p = Parse("R2RangeGaussianLikelihoodFactor", "L0 L1 4 0.7");
    const Factor& f = *p.graph.factors().back();
    const Eval e = AdGradient(f, {{2.0, 3.0}, {2.0, 3.0}});
    EXPECT_DOUBLE_EQ(e.value, Value(f, {{2.0, 3.0}, {2.0, 3.0}}));
    for (const auto& g : e.gradient)
      for (double v : g) EXPECT_EQ(v, 0.0);
  }
  // Overflow at finite inputs: -inf (as LogLikelihood), gradient 0.
  {
    const Problem p = Parse("UnaryR2GaussianPriorFactor", "L0 1 2 covariance 0.5 0.1 0.1 0.6");
    const Eval e = AdGradient(*p.graph.factors().back(), {{1e300, -1e300}});
    EXPECT_EQ(e.value, kNegInf);
    EXPECT_EQ(e.gradient[0][0], 0.0);
    EXPECT_EQ(e.gradient[0][1], 0.0);
  }
}

TEST(FactorGradient, HeadingGradientIsPeriodic) {
  const Problem p = Parse("SE2RelativeGaussianLikelihoodFactor",
                          "X0 X1 2 0.5 0.4 covariance 0.2 0.01 0 0.01 0.3 0 0 0 0.04");
  const Factor& f = *p.graph.factors().back();
  const std::vector<std::vector<double>> a = {{0.1, 0.2, 0.3}, {2.0, 0.9, 0.8}};
  std::vector<std::vector<double>> b = a;
  b[0][2] += 4 * kPi;
  b[1][2] -= 2 * kPi;
  const Eval ea = AdGradient(f, a), eb = AdGradient(f, b);
  EXPECT_NEAR(ea.value, eb.value, 1e-9);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(ea.gradient[i][j], eb.gradient[i][j], 1e-7);
}

// Whole-graph gradient against central differences of LogPosterior.
void CheckGraphGradient(const FactorGraph& graph, const Eigen::VectorXd& center, double scale,
                        int trials, std::uint64_t seed) {
  const Layout layout = graph.MakeLayout();
  const FlatEvaluator eval(graph, layout);
  Rng rng(seed, 7);
  const int d = layout.dimension();
  for (int t = 0; t < trials; ++t) {
    Eigen::VectorXd x = center;
    for (int j = 0; j < d; ++j)
      x[j] += (layout.IsCircularCoordinate(j) ? 0.05 : scale) * rng.Normal();
    Eigen::VectorXd g(d);
    const double v = eval.LogPosteriorAndGradient(x.data(), g.data());
    const double v_ref = eval.LogPosterior(x.data());
    ASSERT_TRUE(std::isfinite(v_ref));
    EXPECT_NEAR(v, v_ref, 1e-9 * std::max(1.0, std::abs(v_ref)));
    for (int j = 0; j < d; ++j) {
      const double h = 1e-5 * std::max(1.0, std::abs(x[j]));
      Eigen::VectorXd up = x, down = x;
      up[j] += h;
      down[j] -= h;
      const double fd = (eval.LogPosterior(up.data()) - eval.LogPosterior(down.data())) / (2 * h);
      const double tol = 1e-5 * std::max(1.0, std::abs(g[j])) + 1e-10 * std::abs(v_ref) / h;
      EXPECT_NEAR(g[j], fd, tol) << layout.ColumnNames()[j] << " trial " << t;
    }
  }
}

TEST(GraphGradient, RangeOnlySeed1AgreesWithCentralDifferences) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg"));
  const Layout layout = p.graph.MakeLayout();
  CheckGraphGradient(p.graph, layout.Flatten(p.ground_truth), 1.0, 5, 1);
  // A time step (a subgraph) too.
  const StepPlan plan = PlanSteps(p.graph);
  const FactorGraph step2 = StepGraph(p.graph, plan, 2);
  CheckGraphGradient(step2, step2.MakeLayout().Flatten(p.ground_truth), 3.0, 5, 2);
}

TEST(GraphGradient, Plaza1AmbiguousAssociationAgreesWithCentralDifferences) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("Plaza1/Plaza1ADA0.2EFG/factor_graph_trim.fg"));
  ASSERT_GT(p.graph.FactorCounts().at("AmbiguousDataAssociationFactor"), 0);
  const Layout layout = p.graph.MakeLayout();
  CheckGraphGradient(p.graph, layout.Flatten(p.ground_truth), 0.3, 3, 3);
}

TEST(GraphGradient, MinusInfinityGivesZeroGradient) {
  std::istringstream in(std::string(kVariables) +
                        "Factor UnaryR2GaussianPriorFactor L0 1 2 covariance 0.5 0.1 0.1 0.6\n"
                        "Factor UncertainUnaryR2RangeGaussianPriorFactor L1 center 1 1 mu 3 "
                        "sigma 0.5 observed_flag 0 unobserved_sigma 4\n");
  const Problem p = ReadFg(in, "inf.fg");
  const Layout layout = p.graph.MakeLayout();
  const FlatEvaluator eval(p.graph, layout);
  Eigen::VectorXd x = layout.Flatten(p.ground_truth);
  const int l1 = layout.OffsetOf("L1");
  x[l1] = 1.0;
  x[l1 + 1] = 1.0;  // on the anchor: -inf
  Eigen::VectorXd g = Eigen::VectorXd::Constant(layout.dimension(), 7.0);
  EXPECT_EQ(eval.LogPosteriorAndGradient(x.data(), g.data()), kNegInf);
  EXPECT_TRUE(g.isZero(0.0));
}

}  // namespace
}  // namespace nsfg
