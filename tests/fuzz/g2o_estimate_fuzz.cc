// g2o files of optimised vertices as estimates (bench/estimate_io.h
// ReadG2oEstimate: VERTEX_SE2 / VERTEX2 / VERTEX_XY, optional
// COVARIANCE_SE2 / COVARIANCE_XY). InputError naming the file, or a finite
// point (no covariances) or Gaussian (one per vertex) over the layout with
// headings in [-pi, pi) and a symmetric covariance.
#include "tests/fuzz/estimate_checks.h"

NSFG_FUZZ_TARGET(g2o_estimate) {
  using namespace nsfg;
  const std::string path =
      fuzz::WriteScratch("estimate.g2o", {reinterpret_cast<const char*>(data), size});
  cli::Estimate e;
  if (!fuzz::ParseOrInputError(path, [&] { e = cli::ReadG2oEstimate(path, fuzz::FuzzLayout()); }))
    return;
  fuzz::ExpectUsableEstimate(e);
  if (e.samples) fuzz::Fail("a g2o estimate read as samples");
  const Eigen::VectorXd& v = e.gaussian ? e.gaussian->mean : *e.point;
  for (int o : {2, 5})
    if (!(v[o] >= -kPi && v[o] < kPi)) fuzz::Fail("g2o heading not wrapped");
  if (e.gaussian) {
    const Eigen::MatrixXd& c = e.gaussian->covariance;
    if (!(c - c.transpose()).isZero(0.0)) fuzz::Fail("a g2o covariance that is not symmetric");
    if (!(c.diagonal().array() > 0.0).all()) fuzz::Fail("a g2o covariance with a variance <= 0");
  }
}
