// Issue 12, item 3: every factor class of the .fg reader's table
// (FgFactorClassNames, problems/fg_io.cc) is numerically safe at random and
// extreme inputs, and every text reader rejects non-finite numbers with
// path:line.
//
// Factors are built by reading .fg lines (the reader is the only way users
// create them), with extreme parameters: sigma at the smallest normal double
// and at 1e300, ranges 0 and 1e300, near-singular and tiny/huge covariances.
// Each is evaluated at coincident points, coordinates up to +-DBL_MAX,
// headings at and around +-pi and far outside it, and random points. The
// contract (problems/factor.h):
//  * LogLikelihood is finite or -inf, never NaN or +inf;
//  * LogLikelihoodAndGradient: the value is never NaN and -inf exactly when
//    LogLikelihood is; the gradient is always finite (0 where l = -inf);
//  * Residual (factors with a least-squares form) is never NaN, and where a
//    residual entry is infinite the log-likelihood is -inf.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "problems/fg_io.h"
#include "problems/g2o_io.h"
#include "problems/math.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

constexpr double kMinNormal = DBL_MIN;  // 2.2250738585072014e-308

std::string Num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// Parameters of one factor line.
struct Params {
  double sigma = 1.0;
  double range = 1.0;
  std::string cov2 = "1 0 0 1";            // 2x2 covariance
  std::string cov3 = "1 0 0 0 1 0 0 0 1";  // 3x3 covariance
  double heading = 0.0;                    // measured heading / bearing / mean heading
};

// The .fg factor line of each class over X0, X1 (SE2) and L0, L1 (R2). A
// class missing here fails the completeness test below.
const std::map<std::string, std::function<std::string(const Params&)>>& Lines() {
  static const std::map<std::string, std::function<std::string(const Params&)>> lines = {
      {"UnarySE2ApproximateGaussianPriorFactor",
       [](const Params& p) { return "X0 1 2 " + Num(p.heading) + " covariance " + p.cov3; }},
      {"SE2RelativeGaussianLikelihoodFactor",
       [](const Params& p) {
         return "X0 X1 " + Num(p.range) + " 0 " + Num(p.heading) + " covariance " + p.cov3;
       }},
      {"SE2R2RangeGaussianLikelihoodFactor",
       [](const Params& p) { return "X0 L0 " + Num(p.range) + " " + Num(p.sigma); }},
      {"SE2SE2RangeGaussianLikelihoodFactor",
       [](const Params& p) { return "X0 X1 " + Num(p.range) + " " + Num(p.sigma); }},
      {"R2RangeGaussianLikelihoodFactor",
       [](const Params& p) { return "L0 L1 " + Num(p.range) + " " + Num(p.sigma); }},
      {"R2RelativeGaussianLikelihoodFactor",
       [](const Params& p) { return "L0 L1 " + Num(p.range) + " -1 covariance " + p.cov2; }},
      {"UnaryR2GaussianPriorFactor",
       [](const Params& p) { return "L0 " + Num(p.range) + " 3 covariance " + p.cov2; }},
      {"UncertainUnaryR2RangeGaussianPriorFactor",
       [](const Params& p) {
         return "L0 center 0 0 mu " + Num(p.range) + " sigma " + Num(p.sigma) +
                " observed_flag 1 unobserved_sigma " + Num(p.sigma);
       }},
      {"UncertainR2RangeGaussianLikelihoodFactor",
       [](const Params& p) {
         return "L0 L1 " + Num(p.range) + " " + Num(p.sigma) + " 0 " + Num(p.sigma);
       }},
      {"SE2BearingLikelihoodFactor",
       [](const Params& p) {
         return "X0 X1 " + Num(p.heading) + " " + Num(p.sigma) + " 0.1 " +
                Num(std::max(1.0, p.range));
       }},
      {"UnaryR2RangeGaussianPriorFactor",
       [](const Params& p) { return "L0 0 0 " + Num(p.range) + " " + Num(p.sigma); }},
      {"SE2R2RelativeGaussianLikelihoodFactor",
       [](const Params& p) { return "X0 L0 " + Num(p.range) + " 2 covariance " + p.cov2; }},
      {"AmbiguousDataAssociationFactor",
       [](const Params& p) {
         return "Observer X0 Observed L0 L1 Weights 0.5 0.5 Binary "
                "SE2R2RangeGaussianLikelihoodFactor Observation " +
                Num(p.range) + " Sigma " + Num(p.sigma);
       }},
      {"BinaryFactorWithNullHypo",
       [](const Params& p) {
         return "Observer X0 Observed X1 Weights 0.9 0.1 Binary "
                "SE2RelativeGaussianLikelihoodFactor Observation " +
                Num(p.range) + " 0 " + Num(p.heading) + " Sigma " + p.cov3 + " NullSigmaScale 10";
       }},
  };
  return lines;
}

std::vector<Params> ParameterSets() {
  std::vector<Params> sets;
  const std::vector<double> sigmas = {1.0, kMinNormal, 4 * kMinNormal, 1e-300, 1e300};
  const std::vector<double> ranges = {0.0, 1.0, 1e300, 1.7976931348623157e308};
  const std::vector<std::string> cov2 = {"1 0 0 1", "1 0.999999999999 0.999999999999 1",
                                         "2.2250738585072014e-308 0 0 2.2250738585072014e-308",
                                         "1e300 0 0 1e300", "1e-300 0 0 1e300"};
  const std::vector<std::string> cov3 = {
      "1 0 0 0 1 0 0 0 1", "1 0.999999999999 0 0.999999999999 1 0 0 0 1",
      "2.2250738585072014e-308 0 0 0 2.2250738585072014e-308 0 0 0 2.2250738585072014e-308",
      "1e300 0 0 0 1e300 0 0 0 1e300", "1 0 0 0 1 0 0 0 1e-300"};
  const std::vector<double> headings = {0.0, kPi, -kPi, std::nextafter(kPi, 0.0), 1e300};
  for (std::size_t i = 0; i < 25; ++i) {
    Params p;
    p.sigma = sigmas[i % sigmas.size()];
    p.range = ranges[(i / 5) % ranges.size()];
    p.cov2 = cov2[i % cov2.size()];
    p.cov3 = cov3[(i / 5) % cov3.size()];
    p.heading = headings[(i + i / 5) % headings.size()];
    sets.push_back(p);
  }
  return sets;
}

const char* kVariables =
    "Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 1 0 0\n"
    "Variable Landmark R2 L0 0 1\nVariable Landmark R2 L1 1 1\n";

// Extreme and random coordinates for 4 variables (X0, X1: x y theta; L0, L1:
// x y), as a flat list of 10 numbers per point.
std::vector<std::vector<double>> Points() {
  const double big = DBL_MAX;
  const std::vector<double> positions = {0.0,    1e-300, -1.0,   1.0, 1e150,
                                         -1e150, 1e300,  -1e300, big, -big};
  const std::vector<double> headings = {
      0.0, kPi, -kPi, std::nextafter(kPi, 0.0), std::nextafter(-kPi, 0.0), 3 * kPi, 1e300, -big};
  std::vector<std::vector<double>> points;
  // Coincident: every variable at the same point.
  for (double p : positions)
    for (double h : headings) points.push_back({p, p, h, p, p, h, p, p, p, p});
  // Two clusters: X0 and L0 at a, X1 and L1 at b.
  for (double a : positions)
    for (double b : positions) points.push_back({a, a, 0.0, b, -b, kPi, a, a, b, -b});
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  std::uniform_int_distribution<int> pick(0, 3);
  for (int k = 0; k < 250; ++k) {
    std::vector<double> x(10);
    for (int i = 0; i < 10; ++i) {
      const bool heading = i == 2 || i == 5;
      const int mode = pick(rng);
      if (mode == 0) {
        x[i] = heading ? headings[rng() % headings.size()] : positions[rng() % positions.size()];
      } else {
        x[i] = u(rng) * (mode == 3 ? 1e-6 : 1.0);
      }
    }
    points.push_back(x);
  }
  return points;
}

// The coordinates of key `k` within a point.
const double* At(const std::vector<double>& x, const Key& k) {
  if (k == "X0") return &x[0];
  if (k == "X1") return &x[3];
  if (k == "L0") return &x[6];
  return &x[8];
}

TEST(NumericSafety, EveryReaderFactorClassHasAnExtremeCase) {
  for (const std::string& name : FgFactorClassNames())
    EXPECT_TRUE(Lines().count(name)) << name << " has no case in numeric_safety_test.cc";
  EXPECT_EQ(Lines().size(), FgFactorClassNames().size());
}

TEST(NumericSafety, EveryFactorIsFiniteOrMinusInfNeverNan) {
  const std::vector<std::vector<double>> points = Points();
  int built = 0, evaluated = 0;
  for (const auto& [name, line] : Lines()) {
    int built_of_class = 0;
    for (const Params& params : ParameterSets()) {
      const std::string text =
          std::string(kVariables) + "Factor " + name + " " + line(params) + "\n";
      std::istringstream in(text);
      Problem p;
      try {
        p = ReadFg(in, "extreme.fg");
      } catch (const InputError& e) {
        // Rejected parameters (e.g. a covariance that is not positive
        // definite in double precision) must be rejected with the line.
        EXPECT_THAT(e.what(), ::testing::StartsWith("extreme.fg:5: ")) << text;
        continue;
      }
      ++built;
      ++built_of_class;
      const Factor& f = *p.graph.factors().at(0);
      for (const std::vector<double>& x : points) {
        std::vector<const double*> ptrs;
        for (const Key& k : f.keys()) ptrs.push_back(At(x, k));
        std::ostringstream where;
        where << name << " " << f.FgFields() << " at";
        for (double v : x) where << " " << Num(v);
        const double l = f.LogLikelihood(ptrs.data());
        ASSERT_FALSE(std::isnan(l)) << where.str();
        ASSERT_NE(l, std::numeric_limits<double>::infinity()) << where.str();
        double g[4][3];
        double* gp[4] = {g[0], g[1], g[2], g[3]};
        const double lg = f.LogLikelihoodAndGradient(ptrs.data(), gp);
        ASSERT_FALSE(std::isnan(lg)) << where.str();
        ASSERT_EQ(lg == kNegInf, l == kNegInf) << where.str() << ": l " << l << ", AD " << lg;
        const std::vector<Space> spaces = f.KeySpaces();
        for (std::size_t i = 0; i < spaces.size(); ++i)
          for (int j = 0; j < SpaceDimension(spaces[i]); ++j)
            ASSERT_TRUE(std::isfinite(g[i][j]))
                << where.str() << ": d/dx[" << i << "][" << j << "] = " << g[i][j];
        if (f.ResidualDimension() > 0) {
          std::vector<double> r(f.ResidualDimension());
          f.Residual(ptrs.data(), r.data());
          for (double v : r) {
            ASSERT_FALSE(std::isnan(v)) << where.str() << ": residual";
            if (std::isinf(v)) {
              ASSERT_EQ(l, kNegInf) << where.str() << ": infinite residual";
            }
          }
        }
        ++evaluated;
      }
    }
    EXPECT_GT(built_of_class, 0) << name << ": no parameter set was accepted";
  }
  EXPECT_GT(built, 14 * 10);
  EXPECT_GT(evaluated, 100000);
}

// --- Readers reject non-finite numbers with path:line. ---

struct NonFiniteCase {
  const char* format;
  std::function<std::string(const std::string& bad)> text;  // the file with `bad` on line 2
  std::function<void(const std::string& path)> read;
};

std::string WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(NumericSafety, TextReadersRejectNonFiniteNumbersWithPathAndLine) {
  const std::string dir = testing::FreshTestDir("nonfinite");
  const std::vector<NonFiniteCase> cases = {
      {"fg",
       [](const std::string& bad) {
         return "Variable Pose SE2 X0 0 0 0\nVariable Landmark R2 L0 " + bad + " 1\n";
       },
       [](const std::string& path) { ReadFgFile(path); }},
      {"fg-factor",
       [](const std::string& bad) {
         return "Variable Pose SE2 X0 0 0 0\nFactor UnarySE2ApproximateGaussianPriorFactor X0 0 " +
                bad + " 0 covariance 1 0 0 0 1 0 0 0 1\n";
       },
       [](const std::string& path) { ReadFgFile(path); }},
      {"g2o",
       [](const std::string& bad) { return "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 " + bad + " 0 0\n"; },
       [](const std::string& path) { ReadG2oFile(path, G2oOptions{G2oFormat::kG2o}); }},
      {"g2o-edge",
       [](const std::string& bad) {
         return "VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 1 1 0 0 " + bad +
                " 0 0 1 0 1\nVERTEX_SE2 1 1 0 0\n";
       },
       [](const std::string& path) { ReadG2oFile(path, G2oOptions{G2oFormat::kG2o}); }},
      {"toro",
       [](const std::string& bad) { return "VERTEX2 0 0 0 0\nVERTEX2 1 1 " + bad + " 0\n"; },
       [](const std::string& path) { ReadG2oFile(path, G2oOptions{G2oFormat::kToro}); }},
  };
  for (const std::string bad : {"nan", "NaN", "inf", "-inf", "Infinity", "1e999", "-1e400"}) {
    for (const NonFiniteCase& c : cases) {
      const std::string path = WriteText(dir + "/" + c.format + ".txt", c.text(bad));
      try {
        c.read(path);
        ADD_FAILURE() << c.format << " accepted " << bad;
      } catch (const InputError& e) {
        EXPECT_THAT(e.what(), ::testing::StartsWith(path + ":2: ")) << c.format << " " << bad;
      }
    }
  }
}

}  // namespace
}  // namespace nsfg
