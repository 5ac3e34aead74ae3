// Micro-benchmarks of the model's hot kernels: one factor's log-likelihood
// per factor type, and the whole-graph log posterior (and log posterior +
// AD gradient, BM_GraphGradient_*) on flat vectors for the graphs of the
// paper (range-only 14-D, pose graph 30-D, Plaza1 95-D).
//
// Whole-graph cases read ../shared/data when present (NSFG_SHARED_DATA env
// var or the default relative path); absent files skip those cases.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "problems/factor_graph.h"
#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/math.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "solvers/tree_split.h"

namespace nsfg {
namespace {

std::string SharedData() {
  const char* env = std::getenv("NSFG_SHARED_DATA");
  return env ? env : "../shared/data";
}

// Evaluates `factor` at jittered copies of `point` (so branch prediction and
// caches see realistic inputs).
void RunFactor(benchmark::State& state, const Factor& factor,
               const std::vector<std::vector<double>>& point) {
  Rng rng(1);
  constexpr int kPoints = 256;
  std::vector<std::vector<std::vector<double>>> inputs(kPoints, point);
  for (auto& in : inputs)
    for (auto& var : in)
      for (double& c : var) c += 0.1 * rng.Normal();
  std::vector<std::vector<const double*>> pointers(kPoints);
  for (int i = 0; i < kPoints; ++i)
    for (auto& var : inputs[i]) pointers[i].push_back(var.data());
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(factor.LogLikelihood(pointers[i].data()));
    i = (i + 1) & (kPoints - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_SE2Prior(benchmark::State& state) {
  SE2PriorFactor f("X0", Eigen::Vector3d(80, 40, 1.57), "covariance",
                   Eigen::Vector3d(0.01, 0.01, 0.0004).asDiagonal().toDenseMatrix());
  RunFactor(state, f, {{80, 40, 1.57}});
}
BENCHMARK(BM_SE2Prior);

void BM_SE2Between(benchmark::State& state) {
  SE2BetweenFactor f("X0", "X1", Eigen::Vector3d(20, 0, 0),
                     Eigen::Vector3d(0.04, 0.0016, 0.0004).asDiagonal().toDenseMatrix());
  RunFactor(state, f, {{80, 40, 1.57}, {80, 60, 1.57}});
}
BENCHMARK(BM_SE2Between);

void BM_SE2R2Range(benchmark::State& state) {
  RangeFactor f(RangeFactor::Kind::kSE2R2, "X0", "L0", 89.4, 2.0);
  RunFactor(state, f, {{80, 40, 1.57}, {0, 0}});
}
BENCHMARK(BM_SE2R2Range);

void BM_DataAssociation4(benchmark::State& state) {
  DataAssociationFactor f("X1", {"L0", "L1", "L2", "L3"}, {0.25, 0.25, 0.25, 0.25},
                          "SE2R2RangeGaussianLikelihoodFactor", {32.9}, {0.54});
  RunFactor(state, f, {{0, 0, 0.3}, {-46.6, 11.0}, {11.0, -7.0}, {22.0, 23.8}, {10.0, 30.0}});
}
BENCHMARK(BM_DataAssociation4);

void BM_SensorUnobserved(benchmark::State& state) {
  SensorRangeFactor f("0", "1", 0.0, 0.02, 0, 0.3);
  RunFactor(state, f, {{0.57, 0.91}, {0.1, 0.37}});
}
BENCHMARK(BM_SensorUnobserved);

// The paper's graphs: the shared data files when present, else generated
// problems of the same shape (range-only 14-D, pose graph 30-D).
Problem LoadGraph(const std::string& relative, int fallback) {
  const std::string path = SharedData() + "/" + relative;
  if (std::filesystem::exists(path)) return ReadFgFile(path);
  if (fallback == 0) return GenerateRangeOnly(RangeOnlyOptions(), 1);
  if (fallback == 1) return GeneratePoseGraph(PoseGraphOptions(), 1);
  return Problem();
}

const char* kRangeOnly = "SingleRobotRangeOnly/seed1/factor_graph.fg";
const char* kPoseGraph =
    "PoseGraphs/test_0/simEnvironment_grid2x2_rowCorner1_colCorner1_cellScale200_"
    "rangeProb05_rangeRadius40_falseRangeProb00_outlierProb00_loopClosureProb10_"
    "loopClosureRadius9999_falseLoopClosureProb00_timestep9.fg";
const char* kPlaza1 = "Plaza1/Plaza1EFG/factor_graph_trim.fg";
const char* kPlaza1Ada = "Plaza1/Plaza1ADA0.6EFG/factor_graph_trim.fg";

// Whole-graph log posterior (all factors) on a flat vector at jittered
// ground truth; with `gradient`, the log posterior and its AD gradient
// (FlatEvaluator::LogPosteriorAndGradient, what NUTS calls).
void RunGraph(benchmark::State& state, const std::string& relative, int fallback,
              bool gradient = false) {
  const Problem p = LoadGraph(relative, fallback);
  if (p.graph.num_variables() == 0) {
    state.SkipWithError(("missing " + SharedData() + "/" + relative).c_str());
    return;
  }
  const Layout layout = p.graph.MakeLayout();
  const FlatEvaluator eval(p.graph, layout);
  const Eigen::VectorXd truth = layout.Flatten(p.ground_truth);
  Rng rng(2);
  constexpr int kPoints = 64;
  std::vector<Eigen::VectorXd> xs(kPoints, truth);
  for (auto& x : xs)
    for (int i = 0; i < x.size(); ++i) x[i] += 0.05 * rng.Normal();
  Eigen::VectorXd g(layout.dimension());
  int i = 0;
  for (auto _ : state) {
    if (gradient) {
      benchmark::DoNotOptimize(eval.LogPosteriorAndGradient(xs[i].data(), g.data()));
      benchmark::DoNotOptimize(g.data());
    } else {
      benchmark::DoNotOptimize(eval.LogPosterior(xs[i].data()));
    }
    i = (i + 1) & (kPoints - 1);
  }
  state.counters["dim"] = layout.dimension();
  state.counters["factors"] = eval.num_factors();
  state.SetItemsProcessed(state.iterations());
}

// NSFG's hypercube transform (the spanning tree), its Gaussian-space
// transform (the Gaussian tree factors take their latent normals z, the
// other coordinates u = Phi(z); NsfgModel::PriorTransformFromNormals, what
// a solve in the Gaussian space calls) and likelihood (the rest, with the
// exact-target corrections) on the whole graph.
enum class NsfgPart { kTransform, kTransformFromNormals, kLikelihood };
void RunNsfg(benchmark::State& state, const std::string& relative, int fallback, NsfgPart part) {
  const Problem p = LoadGraph(relative, fallback);
  if (p.graph.num_variables() == 0) {
    state.SkipWithError(("missing " + SharedData() + "/" + relative).c_str());
    return;
  }
  const NsfgModel model(p.graph, NsfgTarget::kExact);
  const int d = model.dimension();
  Rng rng(3);
  constexpr int kPoints = 64;
  std::vector<std::vector<double>> us(kPoints, std::vector<double>(d)), xs = us, vs = us;
  for (int k = 0; k < kPoints; ++k) {
    for (double& v : us[k]) v = rng.UniformOpen();
    model.PriorTransform(us[k].data(), xs[k].data());
    vs[k] = us[k];
    for (int c : model.NormalCoordinates()) vs[k][c] = NormalQuantile(us[k][c]);
  }
  std::vector<double> out(d);
  int i = 0;
  for (auto _ : state) {
    switch (part) {
      case NsfgPart::kTransform:
        model.PriorTransform(us[i].data(), out.data());
        benchmark::DoNotOptimize(out.data());
        break;
      case NsfgPart::kTransformFromNormals:
        model.PriorTransformFromNormals(vs[i].data(), out.data());
        benchmark::DoNotOptimize(out.data());
        break;
      case NsfgPart::kLikelihood:
        benchmark::DoNotOptimize(model.LogLikelihood(xs[i].data()));
        break;
    }
    i = (i + 1) & (kPoints - 1);
  }
  state.counters["dim"] = d;
  state.counters["tree"] = model.split().num_tree_factors();
  state.counters["likelihood"] = static_cast<double>(model.split().likelihood.size());
  state.SetItemsProcessed(state.iterations());
}

void BM_Graph_RangeOnly14(benchmark::State& s) { RunGraph(s, kRangeOnly, 0); }
void BM_Graph_PoseGraph30(benchmark::State& s) { RunGraph(s, kPoseGraph, 1); }
void BM_Graph_Plaza1_95(benchmark::State& s) { RunGraph(s, kPlaza1, -1); }
void BM_Graph_Plaza1ADA06_95(benchmark::State& s) { RunGraph(s, kPlaza1Ada, -1); }
BENCHMARK(BM_Graph_RangeOnly14);
BENCHMARK(BM_Graph_PoseGraph30);
BENCHMARK(BM_Graph_Plaza1_95);
BENCHMARK(BM_Graph_Plaza1ADA06_95);

void BM_GraphGradient_RangeOnly14(benchmark::State& s) { RunGraph(s, kRangeOnly, 0, true); }
void BM_GraphGradient_PoseGraph30(benchmark::State& s) { RunGraph(s, kPoseGraph, 1, true); }
void BM_GraphGradient_Plaza1_95(benchmark::State& s) { RunGraph(s, kPlaza1, -1, true); }
void BM_GraphGradient_Plaza1ADA06_95(benchmark::State& s) { RunGraph(s, kPlaza1Ada, -1, true); }
BENCHMARK(BM_GraphGradient_RangeOnly14);
BENCHMARK(BM_GraphGradient_PoseGraph30);
BENCHMARK(BM_GraphGradient_Plaza1_95);
BENCHMARK(BM_GraphGradient_Plaza1ADA06_95);

// BM_NsfgTransform_*, BM_NsfgTransformFromNormals_* and BM_NsfgLikelihood_*
// on each graph (the likelihood also on the ambiguous Plaza1 variant).
const bool kNsfgBenchmarksRegistered = [] {
  struct Graph {
    const char* name;
    const char* file;
    int fallback;
    bool transform;  // also the two transforms
  };
  const Graph graphs[] = {{"RangeOnly14", kRangeOnly, 0, true},
                          {"PoseGraph30", kPoseGraph, 1, true},
                          {"Plaza1_95", kPlaza1, -1, true},
                          {"Plaza1ADA06_95", kPlaza1Ada, -1, false}};
  const std::pair<const char*, NsfgPart> parts[] = {
      {"BM_NsfgTransform_", NsfgPart::kTransform},
      {"BM_NsfgTransformFromNormals_", NsfgPart::kTransformFromNormals},
      {"BM_NsfgLikelihood_", NsfgPart::kLikelihood}};
  for (const auto& [prefix, part] : parts) {
    for (const Graph& g : graphs) {
      if (part != NsfgPart::kLikelihood && !g.transform) continue;
      benchmark::RegisterBenchmark(
          (std::string(prefix) + g.name).c_str(),
          [g, part = part](benchmark::State& s) { RunNsfg(s, g.file, g.fallback, part); });
    }
  }
  return true;
}();

}  // namespace
}  // namespace nsfg
