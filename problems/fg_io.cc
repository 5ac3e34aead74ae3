#include "problems/fg_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "problems/factors.h"
#include "problems/internal/format.h"
#include "problems/internal/text_parse.h"
#include "problems/point_observation_factor.h"

namespace nsfg {
namespace {

using internal::FormatDouble;

// One tokenised .fg line and the helpers that report errors against it.
class Line : public internal::TokenLine {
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
      Fail("expected keyword \"" + expected + "\", got \"" + (i < size() ? (*this)[i] : "") +
           "\"");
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

using internal::Tokenize;

// The fields of the two mixture classes (docs/FORMATS.md §2.3), located by
// keyword: Observer o Observed v.. Weights w.. Binary C Observation z..
// Sigma s.. [NullSigmaScale k].
struct MixtureFields {
  Key observer;
  std::vector<Key> observed;
  std::vector<double> weights;
  std::string binary;
  std::vector<double> z, sigma;
  double null_scale = 0.0;
};

MixtureFields ParseMixture(const Line& line, bool null_hypo) {
  const std::vector<std::string> order =
      null_hypo ? std::vector<std::string>{"Observer", "Observed", "Weights", "Binary",
                                           "Observation", "Sigma", "NullSigmaScale"}
                : std::vector<std::string>{"Observer", "Observed", "Weights", "Binary",
                                           "Observation", "Sigma"};
  std::vector<int> at;
  int from = 2;
  for (const std::string& k : order) {
    const int i = line.Find(k, from);
    if (i < 0) line.Fail(line[1] + " is missing the keyword \"" + k + "\"");
    at.push_back(i);
    from = i + 1;
  }
  at.push_back(line.size());
  auto span = [&](int k) { return std::pair<int, int>(at[k] + 1, at[k + 1]); };
  MixtureFields m;
  if (at[0] != 2) line.Fail("expected keyword \"Observer\" first, got \"" + line[2] + "\"");
  auto [o0, o1] = span(0);
  if (o1 - o0 != 1) line.Fail("Observer needs exactly 1 variable, got " + std::to_string(o1 - o0));
  m.observer = line[o0];
  auto [v0, v1] = span(1);
  for (int i = v0; i < v1; ++i) m.observed.push_back(line[i]);
  if (m.observed.empty()) line.Fail("Observed needs at least 1 variable");
  if (m.observed.size() + 1 > static_cast<std::size_t>(kMaxFactorKeys))
    line.Fail("Observed has " + std::to_string(m.observed.size()) + " variables, at most " +
              std::to_string(kMaxFactorKeys - 1) + " are supported");
  if (null_hypo && m.observed.size() != 1)
    line.Fail("Observed of BinaryFactorWithNullHypo needs exactly 1 variable, got " +
              std::to_string(m.observed.size()));
  auto [w0, w1] = span(2);
  for (int i = w0; i < w1; ++i) m.weights.push_back(line.Number(i, "Weights"));
  const std::size_t num_weights = null_hypo ? 2 : m.observed.size();
  if (m.weights.size() != num_weights)
    line.Fail("Weights needs " + std::to_string(num_weights) + " numbers, got " +
              std::to_string(m.weights.size()));
  auto [b0, b1] = span(3);
  if (b1 - b0 != 1) line.Fail("Binary needs exactly 1 class name, got " + std::to_string(b1 - b0));
  m.binary = line[b0];
  auto [z0, z1] = span(4);
  for (int i = z0; i < z1; ++i) m.z.push_back(line.Number(i, "Observation"));
  if (m.z.empty()) line.Fail("Observation needs at least 1 number");
  auto [s0, s1] = span(5);
  for (int i = s0; i < s1; ++i) m.sigma.push_back(line.Number(i, "Sigma"));
  const std::size_t n = m.z.size();
  if (!(m.sigma.size() == 1 || m.sigma.size() == n * n) || (n == 1 && m.sigma.size() != 1))
    line.Fail("Sigma needs " + (n == 1 ? std::string("1 number") : "1 or " + std::to_string(n * n) + " numbers") +
              ", got " + std::to_string(m.sigma.size()));
  if (null_hypo) {
    auto [k0, k1] = span(6);
    if (k1 - k0 != 1) line.Fail("NullSigmaScale needs exactly 1 number, got " + std::to_string(k1 - k0));
    m.null_scale = line.Number(k0, "NullSigmaScale");
  }
  return m;
}

FactorPtr ParseFactor(const Line& line) {
  if (line.size() < 2) line.Fail("expected a factor class after \"Factor\"");
  const std::string& type = line[1];
  // The list is the reader's contract: a class parsed below but missing from
  // it is rejected, so every readable class is listed (and covered by the
  // tests that iterate over FgFactorClassNames()).
  const std::vector<std::string>& known = FgFactorClassNames();
  if (std::find(known.begin(), known.end(), type) == known.end())
    line.Fail("unknown factor class \"" + type + "\"");
  if (type == "UnarySE2ApproximateGaussianPriorFactor") {
    line.ExpectFields(14, "var x y theta covariance|information <9 numbers>");
    const std::string& kw = line[6];
    if (kw != "covariance" && kw != "information")
      line.Fail("expected keyword \"covariance\" or \"information\", got \"" + kw + "\"");
    return std::make_shared<SE2PriorFactor>(
        line[2], Eigen::Vector3d(line.Number(3, "x"), line.Number(4, "y"), line.Number(5, "theta")),
        kw, line.Matrix<3>(7, kw));
  }
  if (type == "SE2RelativeGaussianLikelihoodFactor") {
    line.ExpectFields(15, "var1 var2 dx dy dtheta covariance <9 numbers>");
    line.Keyword(7, "covariance");
    return std::make_shared<SE2BetweenFactor>(
        line[2], line[3],
        Eigen::Vector3d(line.Number(4, "dx"), line.Number(5, "dy"), line.Number(6, "dtheta")),
        line.Matrix<3>(8, "covariance"));
  }
  if (type == "SE2R2RangeGaussianLikelihoodFactor" ||
      type == "SE2SE2RangeGaussianLikelihoodFactor" || type == "R2RangeGaussianLikelihoodFactor") {
    line.ExpectFields(4, "var1 var2 r sigma");
    const RangeFactor::Kind kind = type[2] == 'R' ? RangeFactor::Kind::kR2R2
                                   : type[3] == 'R' ? RangeFactor::Kind::kSE2R2
                                                    : RangeFactor::Kind::kSE2SE2;
    return std::make_shared<RangeFactor>(kind, line[2], line[3], line.Number(4, "r"),
                                         line.Number(5, "sigma"));
  }
  if (type == "R2RelativeGaussianLikelihoodFactor") {
    line.ExpectFields(9, "var1 var2 dx dy covariance|precision <4 numbers>");
    const std::string& kw = line[6];
    if (kw != "covariance" && kw != "precision")
      line.Fail("expected keyword \"covariance\" or \"precision\", got \"" + kw + "\"");
    return std::make_shared<R2BetweenFactor>(
        line[2], line[3], Eigen::Vector2d(line.Number(4, "dx"), line.Number(5, "dy")), kw,
        line.Matrix<2>(7, kw));
  }
  if (type == "UnaryR2GaussianPriorFactor") {
    line.ExpectFields(8, "var mx my covariance|precision <4 numbers>");
    const std::string& kw = line[5];
    if (kw != "covariance" && kw != "precision")
      line.Fail("expected keyword \"covariance\" or \"precision\", got \"" + kw + "\"");
    return std::make_shared<R2PriorFactor>(
        line[2], Eigen::Vector2d(line.Number(3, "mx"), line.Number(4, "my")), kw,
        line.Matrix<2>(6, kw));
  }
  if (type == "UncertainUnaryR2RangeGaussianPriorFactor") {
    line.ExpectFields(12, "var center cx cy mu y sigma s observed_flag w unobserved_sigma R");
    line.Keyword(3, "center");
    line.Keyword(6, "mu");
    line.Keyword(8, "sigma");
    line.Keyword(10, "observed_flag");
    line.Keyword(12, "unobserved_sigma");
    const double w = line.Number(11, "observed_flag");
    if (w != 0.0 && w != 1.0) line.Fail("observed_flag must be 0 or 1, got \"" + line[11] + "\"");
    return std::make_shared<SensorRangeFactor>(
        line[2], Eigen::Vector2d(line.Number(4, "cx"), line.Number(5, "cy")),
        line.Number(7, "mu"), line.Number(9, "sigma"), static_cast<int>(w),
        line.Number(13, "unobserved_sigma"));
  }
  if (type == "UncertainR2RangeGaussianLikelihoodFactor") {
    line.ExpectFields(6, "var1 var2 y sigma observed_flag unobserved_sigma");
    const double w = line.Number(6, "observed_flag");
    if (w != 0.0 && w != 1.0) line.Fail("observed_flag must be 0 or 1, got \"" + line[6] + "\"");
    return std::make_shared<SensorRangeFactor>(line[2], line[3], line.Number(4, "y"),
                                               line.Number(5, "sigma"), static_cast<int>(w),
                                               line.Number(7, "unobserved_sigma"));
  }
  if (type == "SE2BearingLikelihoodFactor") {
    if (line.size() - 2 < 4 || line.size() - 2 > 6)
      line.Fail(type + " needs 4 to 6 fields (var1 var2 b sigma [min_range [max_range]]), got " +
                std::to_string(line.size() - 2));
    const int extra = line.size() - 6;
    return std::make_shared<SE2BearingFactor>(
        line[2], line[3], line.Number(4, "b"), line.Number(5, "sigma"),
        extra >= 1 ? line.Number(6, "min_range") : 0.1,
        extra >= 2 ? line.Number(7, "max_range") : 1.0, extra);
  }
  if (type == "UnaryR2RangeGaussianPriorFactor") {
    line.ExpectFields(5, "var cx cy mu sigma");
    return std::make_shared<R2RangePriorFactor>(
        line[2], Eigen::Vector2d(line.Number(3, "cx"), line.Number(4, "cy")),
        line.Number(5, "mu"), line.Number(6, "sigma"));
  }
  if (type == SE2PointObservationFactor::kTypeName) {
    line.ExpectFields(9, "pose landmark dx dy covariance <4 numbers>");
    line.Keyword(6, "covariance");
    return std::make_shared<SE2PointObservationFactor>(
        line[2], line[3], Eigen::Vector2d(line.Number(4, "dx"), line.Number(5, "dy")),
        line.Matrix<2>(7, "covariance"));
  }
  if (type == "AmbiguousDataAssociationFactor") {
    MixtureFields m = ParseMixture(line, false);
    return std::make_shared<DataAssociationFactor>(m.observer, m.observed, m.weights, m.binary,
                                                   m.z, m.sigma);
  }
  if (type == "BinaryFactorWithNullHypo") {
    MixtureFields m = ParseMixture(line, true);
    return std::make_shared<NullHypothesisFactor>(m.observer, m.observed[0], m.weights[0],
                                                  m.weights[1], m.binary, m.z, m.sigma,
                                                  m.null_scale);
  }
  NSFG_CHECK(false) << "factor class " << type << " is listed but has no parser";
  return nullptr;
}

}  // namespace

const std::vector<std::string>& FgFactorClassNames() {
  static const std::vector<std::string> names = {
      "UnarySE2ApproximateGaussianPriorFactor",
      "SE2RelativeGaussianLikelihoodFactor",
      "SE2R2RangeGaussianLikelihoodFactor",
      "SE2SE2RangeGaussianLikelihoodFactor",
      "R2RangeGaussianLikelihoodFactor",
      "R2RelativeGaussianLikelihoodFactor",
      "UnaryR2GaussianPriorFactor",
      "UncertainUnaryR2RangeGaussianPriorFactor",
      "UncertainR2RangeGaussianLikelihoodFactor",
      "SE2BearingLikelihoodFactor",
      "UnaryR2RangeGaussianPriorFactor",
      SE2PointObservationFactor::kTypeName,
      "AmbiguousDataAssociationFactor",
      "BinaryFactorWithNullHypo",
  };
  return names;
}

Problem ReadFg(std::istream& in, const std::string& path) {
  Problem problem;
  std::string text;
  int number = 0;
  int records = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    std::vector<std::string> tokens = Tokenize(text);
    if (tokens.empty()) continue;
    if (tokens[0][0] == '#') {
      if (tokens[0] == "#" && tokens.size() >= 2 && tokens[1] == "nsfg-metadata") {
        const std::size_t brace = text.find('{');
        if (brace != std::string::npos) {
          try {
            problem.metadata = nlohmann::json::parse(text.substr(brace));
          } catch (const nlohmann::json::exception& e) {
            throw InputError(path + ":" + std::to_string(number) +
                             ": nsfg-metadata is not valid JSON: " + e.what());
          }
        }
      }
      continue;
    }
    Line line(path, number, std::move(tokens));
    if (line[0] == "Variable") {
      if (line.size() < 4)
        line.Fail("a Variable line needs <Kind> <Space> <name> <values>, got " +
                  std::to_string(line.size() - 1) + " fields");
      Variable v;
      v.key = line[3];
      if (!ParseVariableKind(line[1], &v.kind))
        line.Fail("unknown variable kind \"" + line[1] + "\" (expected Pose, Landmark or Measurement)");
      if (!ParseSpace(line[2], &v.space))
        line.Fail("unknown variable space \"" + line[2] + "\" (expected SE2, R2, R1 or Bearing2D)");
      const int d = v.dimension();
      if (line.size() - 4 != d)
        line.Fail("variable " + v.key + " of space " + line[2] + " needs " + std::to_string(d) +
                  " ground-truth values, got " + std::to_string(line.size() - 4));
      Eigen::VectorXd truth(d);
      const std::vector<std::string> names = CoordinateNames(v.space);
      for (int i = 0; i < d; ++i) truth[i] = line.Number(4 + i, v.key + "." + names[i]);
      if (problem.graph.HasVariable(v.key)) line.Fail("duplicate variable name " + v.key);
      problem.graph.AddVariable(v);
      problem.ground_truth.Set(v.key, truth);
    } else if (line[0] == "Factor") {
      FactorPtr factor;
      try {
        factor = ParseFactor(line);
        problem.graph.AddFactor(factor);
      } catch (const InputError& e) {
        const std::string msg = e.what();
        if (msg.rfind(path + ":", 0) == 0) throw;
        line.Fail(msg);
      }
    } else {
      line.Fail("expected a record type Variable or Factor, got \"" + line[0] + "\"");
    }
    ++records;
  }
  if (in.bad()) throw InputError(path + ": read error");
  if (records == 0) throw InputError(path + ": the file is empty (no Variable or Factor lines)");
  if (!problem.metadata.is_object()) problem.metadata = nlohmann::json::object();
  problem.metadata["source"] = path;
  return problem;
}

Problem ReadFgFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  return ReadFg(in, path);
}

void WriteFg(const Problem& problem, std::ostream& out) {
  nlohmann::json meta = problem.metadata;
  meta.erase("source");
  if (!meta.empty()) out << "# nsfg-metadata " << meta.dump() << "\n";
  for (const Variable& v : problem.graph.variables()) {
    NSFG_CHECK(problem.ground_truth.Has(v.key)) << "variable " << v.key << " has no ground truth";
    const Eigen::VectorXd& truth = problem.ground_truth.At(v.key);
    out << "Variable " << VariableKindName(v.kind) << " " << SpaceName(v.space) << " " << v.key;
    for (int i = 0; i < truth.size(); ++i) out << " " << FormatDouble(truth[i]);
    out << "\n";
  }
  for (const FactorPtr& f : problem.graph.factors())
    out << "Factor " << f->TypeName() << " " << f->FgFields() << "\n";
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot write (cannot create " + tmp + ")");
    out << contents;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot rename the temporary file into place");
  }
}

void WriteFgFile(const Problem& problem, const std::string& path) {
  std::ostringstream out;
  WriteFg(problem, out);
  WriteFileAtomically(path, out.str());
}

}  // namespace nsfg
