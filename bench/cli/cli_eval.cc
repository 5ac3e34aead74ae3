// `nsfg eval`: score an estimate (samples, a Gaussian or a MAP point)
// against reference samples and the problem's ground truth.
#include "bench/cli/cli_eval.h"

#include <Eigen/Cholesky>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "bench/cli/cli_common.h"
#include "bench/estimate_io.h"
#include "bench/reference_store.h"
#include "bench/sample_metrics.h"
#include "metrics/association.h"
#include "metrics/c2st.h"
#include "metrics/distances.h"
#include "metrics/gaussian.h"
#include "metrics/rmse.h"
#include "problems/fg_io.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "results/context.h"
#include "solvers/solver.h"

namespace nsfg::cli {
namespace {

namespace fs = std::filesystem;

struct EvalCli {
  std::string problem;
  int step = -1;
  std::string reference;
  std::string candidate;
  bool json = false;
  std::string out;
  std::uint64_t seed = 0;
  int max_points = 2000;
  int gaussian_samples = 5000;
  bool no_c2st = false;
  int c2st_max_samples = C2stOptions().max_samples_per_class;
  std::string landmarks;           // TUM candidate: CSV name,x,y of the R2 variables
  std::string tum_prefix;          // TUM candidate: pose-name prefix ("" = inferred)
  bool tum = false;                // read the candidate as TUM whatever its suffix
  bool allow_uncertified = false;  // accept a reference directory that is not certified
};

// The reference's certificate status (README "nsfg eval"): a reference
// directory (bench/reference_store.h) gives its certificate; anything else
// is a single run, not certified. Refuses (InputError, exit 2) an
// uncertified reference directory unless `allow_uncertified`.
nlohmann::json ReferenceCertificateStatus(const std::string& path, bool allow_uncertified) {
  if (!fs::is_directory(path) || !IsReferenceDirectory(path))
    return {{"reference_directory", false},
            {"certified", false},
            {"failed_checks", nlohmann::json::array()},
            {"note", "reference not certified (a single run)"}};
  const nlohmann::json cert = ReadCertificate(path);
  const bool certified = cert.at("certified").get<bool>();
  const nlohmann::json failed = cert.value("failed_checks", nlohmann::json::array());
  if (!certified && !allow_uncertified) {
    std::string names;
    for (const nlohmann::json& c : failed)
      names += (names.empty() ? "" : ", ") + c.get<std::string>();
    throw InputError(path + "/certificate.json: the reference is not certified (failed checks: " +
                     (names.empty() ? "none listed" : names) +
                     "); pass --allow-uncertified to score against it anyway");
  }
  return {{"reference_directory", true},
          {"certified", certified},
          {"failed_checks", failed},
          {"note",
           certified ? "certified reference" : "reference NOT certified (--allow-uncertified)"}};
}

nlohmann::json RmseJson(const RmseReport& r) {
  nlohmann::json vars = nlohmann::json::object();
  for (const VariableError& v : r.variables) {
    vars[v.key] = {{"translation_error", v.translation_error}};
    if (std::isfinite(v.heading_error_radians))
      vars[v.key]["heading_error_radians"] = v.heading_error_radians;
  }
  nlohmann::json j = {{"rmse", r.rmse}, {"variables", vars}};
  if (std::isfinite(r.heading_rmse_radians)) j["heading_rmse_radians"] = r.heading_rmse_radians;
  return j;
}

int Report(const EvalCli& cli, const nlohmann::json& j);

int RunEval(const EvalCli& cli) {
  const Problem problem = ReadProblemFile(cli.problem);
  const StepPlan plan = PlanSteps(problem.graph);
  FactorGraph graph = problem.graph;
  if (cli.step >= 0) {
    if (cli.step >= plan.num_steps())
      throw InputError(cli.problem + ": --step " + std::to_string(cli.step) +
                       " is out of range: the file has " + std::to_string(plan.num_steps()) +
                       " step(s), 0.." + std::to_string(plan.num_steps() - 1));
    graph = StepGraph(problem.graph, plan, cli.step);
  }
  const Layout layout = graph.MakeLayout();
  const nlohmann::json certificate =
      ReferenceCertificateStatus(cli.reference, cli.allow_uncertified);
  const Estimate ref = ReadEstimate(cli.reference, layout);
  if (!ref.samples) throw InputError(cli.reference + ": the reference must hold samples");
  const bool tum = cli.tum || fs::path(cli.candidate).extension() == ".tum";
  if (!tum && (!cli.landmarks.empty() || !cli.tum_prefix.empty()))
    throw InputError(
        "--landmarks and --tum-prefix apply to a TUM candidate only (suffix .tum or "
        "--tum)");
  const Estimate cand = tum ? ReadTumEstimate(cli.candidate, cli.landmarks, layout, cli.tum_prefix)
                            : ReadEstimate(cli.candidate, layout);

  DistanceOptions dopt;
  dopt.seed = cli.seed;
  dopt.max_points = cli.max_points;
  const Eigen::MatrixXd ref_rows =
      ref.samples->equal_weights()
          ? ref.samples->samples
          : ResampleEqualWeights(*ref.samples, ref.samples->size(), cli.seed);

  nlohmann::json j;
  j["context"] = ContextBlock();
  j["problem"] = {{"file", cli.problem},
                  {"step", cli.step >= 0 ? nlohmann::json(cli.step) : nlohmann::json(nullptr)},
                  {"dimension", layout.dimension()}};
  j["reference"] = {{"path", cli.reference},
                    {"num_samples", ref.samples->size()},
                    {"rmse", RmseJson(Rmse(*ref.samples, problem.ground_truth))},
                    {"certificate", certificate}};
  j["candidate"] = {{"path", cli.candidate}, {"kind", cand.kind}};
  j["seed"] = cli.seed;

  Eigen::MatrixXd cand_rows;
  if (cand.samples) {
    j["candidate"]["num_samples"] = cand.samples->size();
    j["candidate"]["rmse"] = RmseJson(Rmse(*cand.samples, problem.ground_truth));
    cand_rows = cand.samples->equal_weights()
                    ? cand.samples->samples
                    : ResampleEqualWeights(*cand.samples, cand.samples->size(), cli.seed);
  }
  if (cand.gaussian) {
    const GaussianEstimate& g = *cand.gaussian;
    j["candidate"]["rmse"] = RmseJson(RmseOfPoint(g.mean, layout, problem.ground_truth));
    const NeesReport nees = Nees(g.mean, g.covariance, layout, problem.ground_truth);
    j["gaussian"] = {
        {"nees", nees.nees},
        {"nees_dof", nees.dof},
        {"nees_lower_95", nees.lower},
        {"nees_upper_95", nees.upper},
        {"nees_consistent", nees.consistent},
        {"reference_mean_log_density", MeanLogDensity(*ref.samples, g.mean, g.covariance)},
        {"moment_matched_kl", MomentMatchedKl(*ref.samples, g.mean, g.covariance)}};
    if (!cand.samples) {
      cand_rows = DrawGaussian(g, layout, cli.gaussian_samples, cli.seed);
      j["candidate"]["num_samples"] = cli.gaussian_samples;
      j["candidate"]["samples_drawn_from_gaussian"] = true;
    }
  }
  if (cand.point) {
    // A point estimate (MAP trajectory): RMSE, its unnormalised log
    // posterior density (sum of the step's factor log-likelihoods) and where
    // that density ranks among the reference samples' (by weight).
    const Eigen::VectorXd& x = *cand.point;
    j["candidate"]["rmse"] = RmseJson(RmseOfPoint(x, layout, problem.ground_truth));
    const FlatEvaluator eval(graph, layout);
    const double lp = eval.LogPosterior(x.data());
    const Eigen::VectorXd w = ref.samples->NormalizedWeights();
    double mass_below = 0.0, ref_max = -std::numeric_limits<double>::infinity();
    int rows_below = 0;
    for (int i = 0; i < ref.samples->size(); ++i) {
      const Eigen::VectorXd row = ref.samples->samples.row(i);
      const double lpi = eval.LogPosterior(row.data());
      ref_max = std::max(ref_max, lpi);
      if (lpi < lp) {
        mass_below += w[i];
        ++rows_below;
      }
    }
    j["point"] = {{"log_posterior", lp},
                  {"reference_max_log_posterior", ref_max},
                  {"reference_rows_below", rows_below},
                  {"reference_mass_below", mass_below}};
    cand_rows = x.transpose();
  }
  // Association weights of a point estimate are its responsibilities.
  const nlohmann::json association =
      AssociationWeightErrorWithFloor(graph, layout, cand_rows, ref_rows, cli.seed);
  if (!association.is_null()) j["association_weights"] = association;
  if (cand.point) {
    j["distances"] = nullptr;
    j["distances_note"] = "not defined for a point estimate";
    j["c2st"] = nullptr;
    return Report(cli, j);
  }
  // Distribution distances, each beside its noise floor (the reference
  // split in two halves).
  const std::vector<std::pair<std::string, SampleMetric>> metrics = {
      {"mmd2", [&](const Eigen::MatrixXd& a,
                   const Eigen::MatrixXd& b) { return Mmd(a, b, layout, dopt).mmd2; }},
      {"energy_distance",
       [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
         return EnergyDistance(a, b, layout, dopt);
       }},
      {"sliced_w2_squared",
       [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
         return SlicedWasserstein2Squared(a, b, layout, dopt);
       }},
      {"max_marginal_ks",
       [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
         double m = 0.0;
         for (const KsResult& k : MarginalKs(a, b, layout)) m = std::max(m, k.statistic);
         return m;
       }},
  };
  nlohmann::json distances = nlohmann::json::object();
  for (const auto& [name, metric] : metrics) {
    distances[name] = {{"value", metric(cand_rows, ref_rows)},
                       {"noise_floor", NoiseFloor(ref_rows, metric, cli.seed)}};
  }
  j["distances"] = distances;
  nlohmann::json ks = nlohmann::json::array();
  for (const KsResult& k : MarginalKs(cand_rows, ref_rows, layout))
    ks.push_back({{"column", k.column}, {"statistic", k.statistic}, {"p_value", k.p_value}});
  j["marginal_ks"] = ks;

  if (cli.no_c2st) {
    j["c2st"] = nullptr;
  } else {
    C2stOptions copt;
    copt.seed = cli.seed;
    copt.max_samples_per_class = cli.c2st_max_samples;
    j["c2st"] = C2stWithFloor(cand_rows, ref_rows, layout, copt);
  }
  j["ksd"] = KsdWithFloor(graph, layout, cand_rows, ref_rows, cli.seed, cli.max_points);
  return Report(cli, j);
}

// Writes --out, then prints the JSON or the table.
int Report(const EvalCli& cli, const nlohmann::json& j) {
  if (!cli.out.empty()) WriteFileAtomically(cli.out, j.dump(2) + "\n");
  if (cli.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  const nlohmann::json& cert = j["reference"]["certificate"];
  std::string failed;
  for (const nlohmann::json& c : cert["failed_checks"])
    failed += (failed.empty() ? "" : ", ") + c.get<std::string>();
  std::printf("Reference %s: %s%s\n\n", j["reference"]["path"].get<std::string>().c_str(),
              cert["note"].get<std::string>().c_str(),
              failed.empty() ? "" : (" (failed checks: " + failed + ")").c_str());
  std::printf("| metric | candidate | reference / noise floor |\n| --- | --- | --- |\n");
  std::printf("| RMSE (translation) | %.4g | %.4g |\n",
              j["candidate"]["rmse"]["rmse"].get<double>(),
              j["reference"]["rmse"]["rmse"].get<double>());
  if (j["distances"].is_null()) {
    std::printf("| distribution distances, C2ST | %s | |\n",
                j["distances_note"].get<std::string>().c_str());
  } else {
    for (const auto& [name, v] : j["distances"].items())
      std::printf("| %s | %.4g | %.4g |\n", name.c_str(), v["value"].get<double>(),
                  v["noise_floor"].get<double>());
  }
  if (j["c2st"].is_object()) {
    const auto& c = j["c2st"];
    std::printf("| C2ST accuracy (0.5 = indistinguishable, binomial sd %.2g) | %.4g | %.4g |\n",
                c["binomial_sd"].get<double>(), c["accuracy"].get<double>(),
                c["noise_floor"].get<double>());
  }
  if (j.contains("ksd") && j["ksd"].contains("ksd2_u")) {
    const auto& k = j["ksd"];
    std::printf("| kernel Stein discrepancy KSD^2 (U; null sd %.2g) | %.4g | %.4g |\n",
                k["null_standard_error"].get<double>(), k["ksd2_u"].get<double>(),
                k["reference_ksd2_u"].get<double>());
  } else if (j.contains("ksd")) {
    std::printf("| kernel Stein discrepancy | %s | |\n",
                j["ksd"]["error"].get<std::string>().c_str());
  }
  if (j.contains("association_weights")) {
    const auto& a = j["association_weights"];
    std::printf("| association weights: max total variation (%zu factors) | %.4g | %.4g |\n",
                a["factors"].size(), a["max_total_variation"].get<double>(),
                a["noise_floor_max_total_variation"].get<double>());
  }
  if (j.contains("point")) {
    const auto& p = j["point"];
    std::printf("| NEES | not available for a point estimate | |\n");
    std::printf("| log posterior density at the estimate | %.6g | max over reference %.6g |\n",
                p["log_posterior"].get<double>(), p["reference_max_log_posterior"].get<double>());
    std::printf("| reference mass with a lower density | %.4g | |\n",
                p["reference_mass_below"].get<double>());
  }
  if (j.contains("gaussian")) {
    const auto& g = j["gaussian"];
    std::printf("| NEES (dof %d) | %.4g | 95%% bounds [%.4g, %.4g] |\n", g["nees_dof"].get<int>(),
                g["nees"].get<double>(), g["nees_lower_95"].get<double>(),
                g["nees_upper_95"].get<double>());
    std::printf("| mean log-density of reference samples | %.4g | |\n",
                g["reference_mean_log_density"].get<double>());
    std::printf("| KL(moment-matched reference || candidate) | %.4g | |\n",
                g["moment_matched_kl"].get<double>());
  }
  return 0;
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto cli = std::make_shared<EvalCli>();
  CLI::App* eval = app.add_subcommand(
      "eval", "Score an estimate (samples or a Gaussian) against reference samples");
  eval->add_option("--problem", cli->problem, "The problem's factor-graph file (ground truth)")
      ->required();
  eval->add_option("--step", cli->step, "Time step K of the problem")
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--reference", cli->reference,
                   "Reference samples: a reference directory (`nsfg reference`, or a suite's "
                   "references/<address>), a result directory, .csv, or the authors' FILE + "
                   "FILE_ordering")
      ->required();
  eval->add_flag("--allow-uncertified", cli->allow_uncertified,
                 "Accept a reference directory whose certificate failed (refused otherwise)");
  eval->add_option("--candidate", cli->candidate,
                   "The estimate: a result directory, samples (.csv, authors' pair), a Gaussian "
                   ".json {variables, mean, covariance} or a TUM trajectory (.tum)")
      ->required();
  eval->add_flag("--json", cli->json, "Print JSON instead of the table");
  eval->add_option("--out", cli->out, "Also write the JSON to this file");
  eval->add_option("--seed", cli->seed, "Seed for subsampling and projections")
      ->capture_default_str();
  eval->add_option("--max-points", cli->max_points, "Rows used by the O(n^2) distances")
      ->capture_default_str();
  eval->add_flag("--no-c2st", cli->no_c2st,
                 "Skip the classifier two-sample test (its MLP costs ~1 s)");
  eval->add_option("--c2st-max-samples", cli->c2st_max_samples, "Rows per class used by the C2ST")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  eval->add_flag("--tum", cli->tum, "Read CAND as a TUM trajectory (automatic for .tum)");
  eval->add_option("--landmarks", cli->landmarks,
                   "TUM candidate: CSV with header name,x,y for the R2 variables");
  eval->add_option(
      "--tum-prefix", cli->tum_prefix,
      "TUM candidate: timestamp k is pose PREFIXk (default: the poses' common prefix)");
  eval->callback([cli]() {
    const int code = RunEval(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
