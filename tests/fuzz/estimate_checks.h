// Shared by the estimate-reader fuzz targets (bench/estimate_io.h): the
// layout every input is aligned to, input splitting and the checks of a
// successful read.
#pragma once

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "bench/estimate_io.h"
#include "problems/math.h"
#include "tests/fuzz/fuzz_target.h"

namespace nsfg::fuzz {

// X0, X1 (SE2) and L0 (R2): columns X0.x X0.y X0.theta X1.x ... L0.x L0.y.
inline const Layout& FuzzLayout() {
  static const Layout layout = [] {
    std::vector<Variable> v(3);
    v[0].key = "X0";
    v[1].key = "X1";
    v[2].key = "L0";
    v[0].space = v[1].space = Space::kSE2;
    v[2].space = Space::kR2;
    v[2].kind = VariableKind::kLandmark;
    return Layout(v);
  }();
  return layout;
}

// The input split at NUL bytes into at most `n` parts (the last part keeps
// any further NULs), so one fuzz input can hold several files.
inline std::vector<std::string_view> SplitInput(const std::uint8_t* data, std::size_t size, int n) {
  std::string_view all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> parts;
  while (static_cast<int>(parts.size()) < n - 1) {
    const std::size_t nul = all.find('\0');
    if (nul == std::string_view::npos) break;
    parts.push_back(all.substr(0, nul));
    all.remove_prefix(nul + 1);
  }
  parts.push_back(all);
  return parts;
}

// A read estimate matches the layout and holds only finite numbers.
inline void ExpectUsableEstimate(const cli::Estimate& e) {
  const int d = FuzzLayout().dimension();
  if (e.samples) {
    if (e.samples->samples.cols() != d) Fail("samples with the wrong column count");
    if (!e.samples->samples.allFinite()) Fail("samples with a non-finite entry were accepted");
  }
  if (e.gaussian) {
    if (e.gaussian->mean.size() != d || e.gaussian->covariance.rows() != d ||
        e.gaussian->covariance.cols() != d)
      Fail("a Gaussian of the wrong size");
    if (!e.gaussian->mean.allFinite() || !e.gaussian->covariance.allFinite())
      Fail("a Gaussian with a non-finite entry was accepted");
  }
  if (e.point) {
    if (e.point->size() != d) Fail("a point of the wrong size");
    if (!e.point->allFinite()) Fail("a point estimate with a non-finite entry was accepted");
  }
  if (!e.samples && !e.gaussian && !e.point) Fail("an estimate without content");
}

}  // namespace nsfg::fuzz
