// Micro-benchmarks of the nested-sampling engine: whole runs on a cheap 14-D
// Gaussian (the sampler's own overhead per likelihood call), the bound fit,
// and the random-number kernels of the random walk.
//
// Counters: calls = likelihood calls per run, iterations = dead points,
// ns_per_call = wall time per likelihood call (sampler overhead + a ~20 ns
// likelihood), log_z_error = log Z - exact.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "problems/math.h"
#include "problems/random.h"
#include "solvers/internal/ellipsoid.h"
#include "solvers/internal/lrps.h"
#include "solvers/internal/ziggurat.h"
#include "solvers/nested_sampler.h"

namespace nsfg {
namespace {

// N(0, I) likelihood under a uniform prior on [-10, 10]^dim; log Z exact.
NestedSamplerProblem Gaussian(int dim) {
  NestedSamplerProblem p;
  p.dim = dim;
  p.prior_transform = [dim](const double* u, double* x) {
    for (int k = 0; k < dim; ++k) x[k] = -10.0 + 20.0 * u[k];
  };
  p.log_likelihood = [dim](const double* x) {
    double s = 0.0;
    for (int k = 0; k < dim; ++k) s += x[k] * x[k];
    return -0.5 * s - 0.5 * dim * kLogTwoPi;
  };
  return p;
}

// Args: dim, nlive, method (0 rwalk, 1 slice), threads.
void BM_NestedSamplerGaussian(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  const NestedSamplerProblem problem = Gaussian(dim);
  NestedSamplerOptions o;
  o.nlive = static_cast<int>(state.range(1));
  o.method = state.range(2) == 0 ? LrpsMethod::kRwalk : LrpsMethod::kSlice;
  o.threads = static_cast<int>(state.range(3));
  std::uint64_t seed = 1;
  double calls = 0, iterations = 0, error = 0, seconds = 0;
  for (auto _ : state) {
    o.seed = seed++;
    const NestedSamplerResult r = RunNestedSampler(problem, o);
    benchmark::DoNotOptimize(r.log_evidence);
    calls += r.num_calls;
    iterations += r.num_iterations;
    error += r.log_evidence + dim * std::log(20.0);
    seconds += r.wall_seconds;
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["calls"] = calls / runs;
  state.counters["iterations"] = iterations / runs;
  state.counters["log_z_error"] = error / runs;
  state.counters["ns_per_call"] = 1e9 * seconds / calls;
}
BENCHMARK(BM_NestedSamplerGaussian)
    ->ArgNames({"dim", "nlive", "slice", "threads"})
    ->Args({14, 1000, 0, 1})
    ->Args({14, 1000, 1, 1})
    ->Args({14, 1000, 0, 2})
    ->Args({30, 500, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// Multi-ellipsoid fit of nlive points uniform in a 14-D ball (one refit).
void BM_BoundingEllipsoids(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  Rng rng(3);
  Eigen::MatrixXd points(dim, n);
  for (int j = 0; j < n; ++j) {
    internal::RandomInBall(dim, &rng, points.col(j).data());
    points.col(j) = (points.col(j) * 0.05).array() + 0.5;
  }
  internal::MultiEllipsoidOptions mo;
  mo.log_point_volume =
      internal::LogUnitBallVolume(dim) + dim * std::log(0.05) - std::log(static_cast<double>(n));
  mo.shrink_correlations = true;
  for (auto _ : state) {
    benchmark::DoNotOptimize(internal::BoundingEllipsoids(points, mo));
  }
}
BENCHMARK(BM_BoundingEllipsoids)->Args({14, 1000})->Args({30, 500});

void BM_RandomInBall(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  Rng rng(5);
  std::vector<double> out(dim);
  for (auto _ : state) {
    internal::RandomInBall(dim, &rng, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RandomInBall)->Arg(14)->Arg(30);

void BM_ZigguratNormal(benchmark::State& state) {
  Rng rng(7);
  for (auto _ : state) benchmark::DoNotOptimize(internal::ZigguratNormal(&rng));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ZigguratNormal);

void BM_PolarNormal(benchmark::State& state) {
  Rng rng(7);
  for (auto _ : state) benchmark::DoNotOptimize(rng.Normal());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PolarNormal);

}  // namespace
}  // namespace nsfg
