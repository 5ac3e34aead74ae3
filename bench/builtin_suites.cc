// The built-in suites of `nsfg bench` (see README "nsfg bench"). They are
// written as suite JSON, so they go through the same parser as suite files
// and `DIR/suite.json` shows exactly what ran.
//
// Budgets (measured on the 2-core development machine, `--threads 2`; see
// the README for the numbers and the deviations from the paper):
//  * smoke: 10 small jobs, well under a minute.
//  * paper: Fig. 6 (10 pose graphs, 30-D; 10 range-only problems, 14-D;
//    final step each, plus steps 0-3 of range-only-s01) and the sensor
//    network and ambiguous-association problems, solvers nsfg, ns-uniform,
//    map-laplace, nuts, smc; under 15 minutes. The paper's nested-sampling
//    settings (nlive 1000, dlogz 0.01) and PyMC's sample sizes do not fit
//    that budget; the settings below are the largest that do.
//  * plaza1: Fig. 11, NSFG over all 29 steps of Plaza1 with 0/20/40/60 %
//    ambiguous ranges (the authors' ambiguous pose sets), 6 seeds each.
#include <cmath>
#include <string>
#include <vector>

#include "bench/suite.h"
#include "problems/core.h"
#include "results/record.h"

namespace nsfg {
namespace {
using nlohmann::json;

json Generated(const std::string& problem_class, const std::string& kind, int seed,
               json params = json::object()) {
  return {{"class", problem_class},
          {"generator", {{"kind", kind}, {"seed", seed}, {"params", std::move(params)}}}};
}

json SmokeSuite() {
  json problems = json::array();
  json ro = Generated("range-only", "range-only", 1, {{"num_poses", 3}});
  problems.push_back(ro);
  json pg = Generated("pose-graph", "pose-graph", 1, {{"num_poses", 4}});
  pg["options"] = {{"ns-uniform", {{"box", {-30, 70, -30, 70}}}},
                   {"smc", {{"box", {-30, 70, -30, 70}}}}};
  problems.push_back(pg);
  // A third problem, so that a 3-task Slurm array gives every task work.
  json ro2 = Generated("range-only", "range-only", 2, {{"num_poses", 3}});
  ro2["solvers"] = {"nsfg", "map-laplace"};
  // Its reference is starved on purpose, so that the smoke suite exercises
  // the uncertified path deterministically: its runs stop at the call
  // budget (check `converged` fails). A statistically broken sampler (one-
  // step walks) failed the checks with one version of the slice walks and
  // passed them with the next, so it did not make a reliable fixture.
  ro2["reference_options"] = {{"max_calls", 20000}};
  problems.push_back(ro2);
  return {{"schema", kSuiteSchema},
          {"name", "smoke"},
          {"description", "a few small jobs (under a minute): the tests' suite"},
          {"seed", 1},
          {"time_limit_seconds", 120},
          // The references get more live points than the nsfg jobs: at nlive
          // 100 the runs disagree in their marginal KS check. Measured: with
          // these settings range-only-s01's and pose-graph-s01's references
          // are certified; range-only-s02's is starved on purpose (below), so
          // the smoke suite exercises both paths.
          {"reference_options", {{"nlive", 400}, {"dlogz", 0.05}}},
          {"solvers",
           {{"nsfg", {{"options", {{"nlive", 100}, {"dlogz", 0.1}}}}},
            {"ns-uniform", {{"options", {{"nlive", 100}, {"dlogz", 0.1}}}}},
            {"map-laplace", {{"options", {{"map_laplace", {{"num_samples", 1000}}}}}}},
            {"smc", {{"options", {{"smc", {{"num_particles", 300}}}}}}}}},
          {"problems", problems}};
}

// The paper's solver settings scaled to the budget (README lists them).
json PaperSolvers() {
  return {{"nsfg", {{"options", {{"nlive", 1000}, {"dlogz", 0.05}, {"adaptive_work", false}}}}},
          {"ns-uniform", {{"options", {{"nlive", 250}, {"dlogz", 0.1}, {"adaptive_work", false}}}}},
          {"map-laplace", {{"options", {{"map_laplace", {{"num_samples", 5000}}}}}}},
          {"nuts",
           {{"options",
             {{"nuts", {{"chains", 4}, {"tune", 500}, {"draws", 500}, {"target_accept", 0.9}}}}}}},
          {"smc", {{"options", {{"smc", {{"num_particles", 1000}}}}}}}};
}

json PaperSuite() {
  json problems = json::array();
  // Fig. 6a: 10 pose graphs (10 poses, 30-D). The box of NS(UnifPr) and SMC
  // covers the grid {0, 20, 40}^2 with a margin (the paper does not record
  // theirs, docs/MODEL.md §7.1).
  for (int s = 0; s < 10; ++s) {
    json p = Generated("pose-graph", "pose-graph", s);
    p["options"] = {{"ns-uniform", {{"box", {-30, 70, -30, 70}}}},
                    {"smc", {{"box", {-30, 70, -30, 70}}}}};
    problems.push_back(p);
  }
  // Fig. 6b: 10 range-only problems (4 poses, 1 landmark, 14-D), box
  // [-100, 250]^2 as the authors'. Seed 1 also at every step (the scatter
  // plots of Fig. 7 draw samples per step).
  for (int s = 0; s < 10; ++s) {
    json p = Generated("range-only", "range-only", s);
    if (s == 1) p["steps"] = "all";
    problems.push_back(p);
  }
  // Sensor network (Tak et al.'s layout, 8-D), solved by the authors with
  // NS(UnifPr) on the box [-1.2, 1.8]^2, nlive 1000, dlogz 0.01
  // (docs/MODEL.md §7.1); ns-uniform runs at those settings. Its reference is
  // the hybrid NSFG (solvers/tree_split.h UnreachedPrior): the anchors'
  // detected ranges root the spanning tree, and a sensor it cannot reach
  // (seed 0: sensor "3" has only "unobserved" w = 0 relations, which cannot
  // generate it) gets the uniform prior on the same box, so its evidence
  // plus the box's log volume over the unreached sensors is NS(UnifPr)'s
  // log Z plus its box_log_volume (README "Hybrid NSFG"). map-laplace (10
  // starts) starts from uniform draws in the box. nuts is not run: its
  // target (all factors, flat prior, §13.2) is improper here, as a sensor
  // with only "unobserved" relations can drift away for ever (measured:
  // RMSE 5e10); the box is a prior for nsfg's unreached sensors, ns-uniform
  // and smc only.
  json snl = Generated("sensor-network", "sensor-network", 0);
  snl["reference"] = "nsfg";
  snl["options"] = {
      {"nsfg", {{"box", {-1.2, 1.8, -1.2, 1.8}}, {"unreached_prior", "box"}}},
      {"ns-uniform", {{"box", {-1.2, 1.8, -1.2, 1.8}}, {"nlive", 1000}, {"dlogz", 0.01}}},
      {"smc", {{"box", {-1.2, 1.8, -1.2, 1.8}}}},
      {"map-laplace",
       {{"box", {-1.2, 1.8, -1.2, 1.8}}, {"map_laplace", {{"init", "box"}, {"num_starts", 10}}}}}};
  snl["solvers"] = {"ns-uniform", "nsfg", "map-laplace", "smc"};
  problems.push_back(snl);
  // The ambiguous-association problem (the authors' octagon, 28-D).
  json da = Generated("ambiguous-association", "ambiguous-range", 0);
  da["options"] = {{"ns-uniform", {{"box", {-30, 50, -30, 60}}}},
                   {"smc", {{"box", {-30, 50, -30, 60}}}}};
  problems.push_back(da);
  return {{"schema", kSuiteSchema},
          {"name", "paper"},
          {"description",
           "the paper's Fig. 6 (pose graphs, range-only) plus the sensor network and the "
           "ambiguous-association problem, final steps (range-only-s01: every step)"},
          {"seed", 2024},
          {"time_limit_seconds", 300},
          // The certified references (4 runs each) with nlive 500 per run (a
          // pooled 2000 live points), to keep the suite within 15 minutes on
          // 2 cores, at the default (adaptive) work per point: with the slice
          // sweeps and the leave-one-out metric a 30-D pose-graph reference
          // takes ~25 s on 2 cores and is certified (with dynesty's fixed
          // rule all ten failed marginal_ks). adaptive_work is set here
          // because reference options start from the nsfg job's, which keep
          // the paper's fixed rule.
          {"reference_options", {{"nlive", 500}, {"adaptive_work", true}}},
          {"solvers", PaperSolvers()},
          {"problems", problems}};
}

json Plaza1Suite() {
  // The authors' ambiguous pose sets (problems/plaza1.h).
  const std::vector<std::pair<std::string, std::vector<int>>> variants = {
      {"0", {}},
      {"0.2", {8, 15, 24}},
      {"0.4", {4, 8, 11, 12, 15, 18, 19, 24}},
      {"0.6", {1, 2, 3, 4, 8, 10, 11, 12, 15, 18, 19, 21, 24}}};
  json problems = json::array();
  for (const auto& [fraction, poses] : variants) {
    json params = {{"ambiguous_fraction", std::stod(fraction)}};
    if (!poses.empty()) params["ambiguous_poses"] = poses;
    json p = Generated("plaza1", "plaza1", 0, params);
    // Ids by percentage (plaza1-ada00 ... plaza1-ada60), so that job ids
    // such as plaza1-ada20.5.nsfg.r0 read unambiguously.
    const int percent = static_cast<int>(std::lround(100.0 * std::stod(fraction)));
    p["id"] = std::string("plaza1-ada") + (percent < 10 ? "0" : "") + std::to_string(percent);
    p["steps"] = "all";
    p["repetitions"] = 6;
    problems.push_back(p);
  }
  return {{"schema", kSuiteSchema},
          {"name", "plaza1"},
          {"description",
           "the paper's Fig. 11: NSFG runtime and RMSE against dimension over the 29 Plaza1 "
           "steps, 0/20/40/60 % ambiguous ranges, 6 seeds"},
          {"seed", 2024},
          {"time_limit_seconds", 3600},
          // The authors' Plaza1 settings: nlive 1000, dlogz 0.05, sampler auto.
          {"solvers", {{"nsfg", {{"options", {{"nlive", 1000}, {"dlogz", 0.05}}}}}}},
          {"problems", problems}};
}

}  // namespace

std::vector<std::string> BuiltinSuiteNames() { return {"paper", "plaza1", "smoke"}; }

nlohmann::json BuiltinSuiteJson(const std::string& name) {
  if (name == "paper") return PaperSuite();
  if (name == "plaza1") return Plaza1Suite();
  if (name == "smoke") return SmokeSuite();
  throw InputError("unknown suite \"" + name +
                   "\": expected paper, plaza1, smoke or a suite JSON file");
}

}  // namespace nsfg
