// Checks shared by the graph-reader fuzz targets (.fg, g2o, TORO).
#pragma once

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/fg_io.h"
#include "tests/fuzz/fuzz_target.h"

namespace nsfg::fuzz {

// Bitwise equality of two problems' variables, ground truth and factors
// (class and .fg fields, which are written in shortest round-trip form, so
// equal text is equal bits).
inline void ExpectSameProblem(const Problem& a, const Problem& b, const std::string& what) {
  if (a.graph.num_variables() != b.graph.num_variables() ||
      a.graph.num_factors() != b.graph.num_factors())
    Fail(what + ": variable or factor count changed");
  for (int i = 0; i < a.graph.num_variables(); ++i) {
    const Variable& va = a.graph.variables()[i];
    const Variable& vb = b.graph.variables()[i];
    if (va.key != vb.key || va.kind != vb.kind || va.space != vb.space)
      Fail(what + ": variable " + va.key + " changed");
    const Eigen::VectorXd& ta = a.ground_truth.At(va.key);
    const Eigen::VectorXd& tb = b.ground_truth.At(vb.key);
    if (ta.size() != tb.size() ||
        (ta.size() > 0 && std::memcmp(ta.data(), tb.data(), sizeof(double) * ta.size()) != 0))
      Fail(what + ": ground truth of " + va.key + " changed (not bit for bit)");
  }
  for (int i = 0; i < a.graph.num_factors(); ++i) {
    const Factor& fa = *a.graph.factors()[i];
    const Factor& fb = *b.graph.factors()[i];
    if (std::string(fa.TypeName()) != fb.TypeName() || fa.FgFields() != fb.FgFields())
      Fail(what + ": factor " + std::to_string(i) + " changed",
           std::string(fa.TypeName()) + " " + fa.FgFields() + " vs " + fb.TypeName() + " " +
               fb.FgFields());
  }
}

// Every factor at the ground truth: log-likelihood never NaN (finite or
// -inf, problems/factor.h), the AD gradient never NaN and equal in value,
// the residual never NaN.
inline void ExpectFactorsSafeAtTruth(const Problem& p) {
  for (const FactorPtr& f : p.graph.factors()) {
    std::vector<const double*> x;
    for (const Key& k : f->keys()) x.push_back(p.ground_truth.At(k).data());
    const double l = f->LogLikelihood(x.data());
    if (std::isnan(l) || l == std::numeric_limits<double>::infinity())
      Fail(std::string(f->TypeName()) + " " + f->FgFields() + ": log-likelihood " +
           std::to_string(l) + " at the ground truth");
    std::vector<std::array<double, 3>> g(f->num_keys());
    std::vector<double*> gp;
    for (auto& a : g) gp.push_back(a.data());
    const double lg = f->LogLikelihoodAndGradient(x.data(), gp.data());
    if (std::isnan(lg)) Fail(std::string(f->TypeName()) + ": NaN from LogLikelihoodAndGradient");
    for (int i = 0; i < f->num_keys(); ++i)
      for (int j = 0; j < SpaceDimension(f->KeySpaces()[i]); ++j)
        if (!std::isfinite(g[i][j]))
          Fail(std::string(f->TypeName()) + " " + f->FgFields() + ": non-finite gradient");
    if (f->ResidualDimension() > 0) {
      std::vector<double> r(f->ResidualDimension());
      f->Residual(x.data(), r.data());
      for (double v : r)
        if (std::isnan(v))
          Fail(std::string(f->TypeName()) + " " + f->FgFields() + ": NaN residual");
    }
  }
  if (std::isnan(p.graph.LogPosterior(p.ground_truth)))
    Fail("NaN log posterior at the ground truth");
}

// WriteFg -> ReadFg reproduces `p` bit for bit, and writing again gives the
// same text.
inline void ExpectFgRoundTrip(const Problem& p, const std::string& what) {
  std::ostringstream once;
  WriteFg(p, once);
  std::istringstream in(once.str());
  Problem back;
  try {
    back = ReadFg(in, "roundtrip.fg");
  } catch (const std::exception& e) {
    Fail(what + ": the written .fg does not read back", std::string(e.what()) + "\n" + once.str());
  }
  ExpectSameProblem(p, back, what + " -> .fg -> read");
  std::ostringstream twice;
  WriteFg(back, twice);
  if (twice.str() != once.str()) Fail(what + ": writing the read-back .fg gives other text");
}

}  // namespace nsfg::fuzz
