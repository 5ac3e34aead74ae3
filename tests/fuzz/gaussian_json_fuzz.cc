// Gaussian estimates as JSON (bench/estimate_io.h ReadEstimate on *.json:
// {"variables", "mean", "covariance"}). InputError naming the file (also
// for JSON of the wrong shape or types), or a finite Gaussian of the
// layout's size.
#include "tests/fuzz/estimate_checks.h"

NSFG_FUZZ_TARGET(gaussian_json) {
  using namespace nsfg;
  const std::string path =
      fuzz::WriteScratch("gaussian.json", {reinterpret_cast<const char*>(data), size});
  cli::Estimate e;
  if (fuzz::ParseOrInputError(path, [&] { e = cli::ReadEstimate(path, fuzz::FuzzLayout()); }))
    fuzz::ExpectUsableEstimate(e);
}
