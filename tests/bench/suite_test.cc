// Suite parsing, expansion (ids, order, seeds, references) and sharding.
#include "bench/suite.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "bench/reference_store.h"
#include "problems/core.h"
#include "problems/fg_io.h"

namespace nsfg {
namespace {

using nlohmann::json;

struct Expanded {
  Suite suite;
  std::vector<ProblemFacts> facts;
  std::vector<Job> jobs;
};

Expanded Expand(const json& j) {
  Expanded e{ParseSuite(j, "test.json"), {}, {}};
  for (const SuiteProblem& p : e.suite.problems)
    e.facts.push_back(FactsOf(BuildSuiteProblem(p, "")));
  e.jobs = ExpandJobs(e.suite, e.facts);
  return e;
}

json Minimal() {
  return {{"name", "t"},
          {"seed", 5},
          {"solvers",
           {{"nsfg", json::object()}, {"smc", {{"options", {{"smc", {{"num_particles", 50}}}}}}}}},
          {"problems",
           {{{"generator", {{"kind", "range-only"}, {"seed", 3}, {"params", {{"num_poses", 3}}}}},
             {"steps", "all"},
             {"repetitions", 2}}}}};
}

std::string ErrorOf(const json& j) {
  try {
    ParseSuite(j, "test.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Suite, ExpandsIdsInOrderWithReferenceFirst) {
  const Expanded e = Expand(Minimal());
  // 3 steps x 2 labels x 2 repetitions.
  ASSERT_EQ(e.jobs.size(), 12u);
  EXPECT_EQ(e.suite.problems[0].id, "range-only-s03");
  EXPECT_EQ(e.jobs[0].id, "range-only-s03.0.nsfg.r0");
  EXPECT_EQ(e.jobs[1].id, "range-only-s03.0.nsfg.r1");
  EXPECT_EQ(e.jobs[2].id, "range-only-s03.0.smc.r0");
  EXPECT_EQ(e.jobs[11].id, "range-only-s03.2.smc.r1");
  std::map<std::string, int> index;
  for (std::size_t i = 0; i < e.jobs.size(); ++i) {
    EXPECT_EQ(e.jobs[i].index, static_cast<int>(i));
    index[e.jobs[i].id] = static_cast<int>(i);
  }
  EXPECT_EQ(index.size(), e.jobs.size());  // unique ids
  // One reference per step, built with the reference label's options; every
  // job of the step (the label's own included) points at it.
  const std::vector<SuiteReference> refs = ExpandReferences(e.suite, e.facts);
  ASSERT_EQ(refs.size(), 3u);
  std::set<std::string> addresses;
  for (const SuiteReference& r : refs) {
    EXPECT_EQ(r.label, "nsfg");
    EXPECT_EQ(r.graph_sha256, e.facts[0].steps[r.step].graph_sha256);
    EXPECT_EQ(r.address, ReferenceAddress(r.graph_sha256, r.options));
    EXPECT_FALSE(r.options.contains("threads"));
    EXPECT_EQ(r.options["seed"],
              JobSeed(5, "range-only-s03." + std::to_string(r.step) + ".reference"));
    addresses.insert(r.address);
  }
  EXPECT_EQ(addresses.size(), 3u);
  for (const Job& j : e.jobs) EXPECT_EQ(j.reference_address, refs[j.step].address) << j.id;
  EXPECT_EQ(e.jobs[2].options["smc"]["num_particles"], 50);
  // reference_options change the references (not the jobs); no reference
  // label, no references.
  json k = Minimal();
  k["reference_options"] = {{"nlive", 321}};
  const Expanded g = Expand(k);
  const std::vector<SuiteReference> grefs = ExpandReferences(g.suite, g.facts);
  EXPECT_EQ(grefs[0].solver_options["nlive"], 321);
  EXPECT_NE(grefs[0].address, refs[0].address);
  EXPECT_EQ(g.jobs[0].options, e.jobs[0].options);
  k["problems"][0]["reference"] = nullptr;
  const Expanded none = Expand(k);
  EXPECT_TRUE(ExpandReferences(none.suite, none.facts).empty());
  for (const Job& j : none.jobs) EXPECT_EQ(j.reference_address, "");
}

TEST(Suite, SeedsDependOnSuiteSeedAndJobIdOnly) {
  const Expanded e = Expand(Minimal());
  std::set<std::uint64_t> seeds;
  for (const Job& j : e.jobs) {
    EXPECT_EQ(j.seed, JobSeed(5, j.id));
    EXPECT_LT(j.seed, 1ULL << 53);
    seeds.insert(j.seed);
  }
  EXPECT_EQ(seeds.size(), e.jobs.size());
  EXPECT_NE(JobSeed(5, "a.0.nsfg.r0"), JobSeed(6, "a.0.nsfg.r0"));
  EXPECT_EQ(JobSeed(5, "a.0.nsfg.r0"), JobSeed(5, std::string("a.0.nsfg.r0")));
  // Adding a problem in front changes no other job's seed or id.
  json j = Minimal();
  j["problems"].insert(
      j["problems"].begin(),
      json{{"generator", {{"kind", "pose-graph"}, {"seed", 1}, {"params", {{"num_poses", 3}}}}}});
  const Expanded f = Expand(j);
  std::map<std::string, std::uint64_t> by_id;
  for (const Job& k : f.jobs) by_id[k.id] = k.seed;
  for (const Job& k : e.jobs) EXPECT_EQ(by_id.at(k.id), k.seed);
}

// Issue 15: the sensor network's reference is the hybrid NSFG on the
// authors' box (its unreached sensor on the box), not NS(UnifPr).
TEST(Suite, PaperSensorNetworkReferenceIsTheHybridNsfg) {
  const Expanded e = Expand(BuiltinSuiteJson("paper"));
  bool found = false;
  for (const SuiteProblem& p : e.suite.problems) {
    if (p.id != "sensor-network-s00") continue;
    found = true;
    EXPECT_EQ(p.reference, "nsfg");
    const SolverOptions o = SolverOptionsFromJson("nsfg", p.options.at("nsfg"), "test");
    EXPECT_EQ(o.unreached_prior, "box");
    EXPECT_TRUE(o.box_given);
    EXPECT_EQ(o.box.x_min, -1.2);
    EXPECT_EQ(o.box.y_max, 1.8);
  }
  EXPECT_TRUE(found);
}

TEST(Suite, ShardsPartitionTheJobsByProblem) {
  const Expanded e = Expand(BuiltinSuiteJson("paper"));
  // Fig. 6: 10 + 10 problems, range-only-s01 at 4 steps, sensor network,
  // ambiguous association; 5 solvers each, but no nuts on the sensor
  // network (its flat-prior target is improper).
  EXPECT_EQ(e.suite.problems.size(), 22u);
  EXPECT_EQ(e.jobs.size(), (10 + 9 + 4 + 1 + 1) * 5u - 1);
  for (int n = 1; n <= 5; ++n) {
    std::map<std::string, int> shard_of_job;
    std::map<int, std::set<int>> shards_of_problem;
    for (int i = 1; i <= n; ++i)
      for (const Job& j : e.jobs)
        if (ShardOf(j.problem, n) == i) {
          EXPECT_TRUE(shard_of_job.emplace(j.id, i).second) << j.id << " in two shards";
          shards_of_problem[j.problem].insert(i);
        }
    EXPECT_EQ(shard_of_job.size(), e.jobs.size()) << n << " shards";
    for (const auto& [p, s] : shards_of_problem) EXPECT_EQ(s.size(), 1u);
    // A reference is built in the shard of its problem, where its jobs run.
    for (const SuiteReference& r : ExpandReferences(e.suite, e.facts))
      for (const Job& j : e.jobs)
        if (j.reference_address == r.address) {
          EXPECT_EQ(ShardOf(r.problem, n), ShardOf(j.problem, n));
        }
    // Round-robin: every shard gets a problem when n <= 22.
    std::set<int> used;
    for (const auto& [id, s] : shard_of_job) used.insert(s);
    EXPECT_EQ(used.size(), static_cast<std::size_t>(n));
  }
}

TEST(Suite, BuiltinsParse) {
  for (const std::string& name : BuiltinSuiteNames()) {
    const Suite s = ParseSuite(BuiltinSuiteJson(name), name);
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.problems.empty());
  }
  EXPECT_THROW(BuiltinSuiteJson("nope"), InputError);
  EXPECT_THROW(LoadSuite("nope"), InputError);
  const Suite plaza = LoadSuite("plaza1");
  ASSERT_EQ(plaza.problems.size(), 4u);
  EXPECT_EQ(plaza.problems[2].id, "plaza1-ada40");
  EXPECT_EQ(plaza.problems[2].repetitions, 6);
  EXPECT_TRUE(plaza.problems[2].all_steps);
}

TEST(Suite, ParseShard) {
  EXPECT_EQ(ParseShard("2/3"), (std::pair<int, int>{2, 3}));
  EXPECT_EQ(ParseShard("1/1"), (std::pair<int, int>{1, 1}));
  for (const char* bad : {"0/0", "3/2", "0/2", "1/0", "a/b", "1/2x", "12", "", "-1/2"})
    EXPECT_THROW(ParseShard(bad), InputError) << bad;
}

TEST(Suite, MalformedInputNamesTheField) {
  // Generator params are checked when the problem is built.
  json j = Minimal();
  j["problems"][0]["generator"]["params"]["num_pose"] = 3;
  {
    const Suite s = ParseSuite(j, "test.json");
    try {
      BuildSuiteProblem(s.problems[0], "");
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(
          std::string(e.what()).find("range-only-s03: generator.params.num_pose: unknown field"),
          std::string::npos)
          << e.what();
    }
  }
  j = Minimal();
  j["problems"][0]["generator"]["params"]["num_poses"] = "three";
  {
    const Suite s = ParseSuite(j, "test.json");
    try {
      BuildSuiteProblem(s.problems[0], "");
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("params.num_poses: expected an integer"),
                std::string::npos)
          << e.what();
    }
  }
  j = Minimal();
  j["solvers"]["nsfg"]["options"] = {{"nlive", 10}, {"nlve", 3}};
  EXPECT_NE(ErrorOf(j).find("solvers.nsfg.options.nlve: unknown field"), std::string::npos)
      << ErrorOf(j);
  j = Minimal();
  j["solvers"]["nsfg"]["options"] = {{"nlive", -4}};
  EXPECT_NE(ErrorOf(j).find("nlive"), std::string::npos) << ErrorOf(j);
  j = Minimal();
  j["problems"][0]["solvers"] = {"nsfg", "nut"};
  EXPECT_NE(ErrorOf(j).find("problems[0].solvers: unknown label \"nut\""), std::string::npos)
      << ErrorOf(j);
  j = Minimal();
  j["solvers"]["x"] = {{"name", "magic"}};
  EXPECT_NE(ErrorOf(j).find("solvers.x.name: unknown solver \"magic\""), std::string::npos)
      << ErrorOf(j);
  j = Minimal();
  j["problems"][0]["steps"] = "last";
  EXPECT_NE(ErrorOf(j).find("problems[0].steps: expected"), std::string::npos) << ErrorOf(j);
  j = Minimal();
  j.erase("problems");
  EXPECT_NE(ErrorOf(j).find("test.json.problems: missing"), std::string::npos) << ErrorOf(j);
  j = Minimal();
  j["problems"][0]["generator"]["kind"] = "torus";
  {
    const Suite s = ParseSuite(j, "test.json");
    EXPECT_THROW(BuildSuiteProblem(s.problems[0], ""), InputError);
  }
  j = Minimal();
  j["problems"][0]["steps"] = {7};
  EXPECT_THROW(Expand(j), InputError);
  j = Minimal();
  j["problems"].push_back(j["problems"][0]);
  EXPECT_NE(ErrorOf(j).find("duplicate problem id"), std::string::npos) << ErrorOf(j);
}

TEST(Suite, StepsFinalAndFromTheEnd) {
  json j = Minimal();
  j["problems"][0]["steps"] = {-1, 0, -1};
  j["problems"][0]["repetitions"] = 1;
  const Expanded e = Expand(j);
  ASSERT_EQ(e.jobs.size(), 4u);
  EXPECT_EQ(e.jobs[0].step, 0);
  EXPECT_EQ(e.jobs[2].step, 2);
  j["problems"][0].erase("steps");
  const Expanded f = Expand(j);
  ASSERT_EQ(f.jobs.size(), 2u);
  EXPECT_EQ(f.jobs[0].id, "range-only-s03.2.nsfg.r0");
}

TEST(Suite, OptionsMapOntoSolverOptions) {
  const json o = {{"nlive", 321},
                  {"dlogz", 0.2},
                  {"sampler", "slice"},
                  {"box", {-1, 2, -3, 4}},
                  {"smc", {{"num_particles", 77}}},
                  {"map_laplace", {{"num_starts", 3}}},
                  {"nuts", {{"chains", 2}, {"tune", 10}, {"draws", 20}, {"target_accept", 0.8}}}};
  const SolverOptions s = SolverOptionsFromJson("smc", o, "x");
  EXPECT_EQ(s.solver, "smc");
  EXPECT_EQ(s.nested.nlive, 321);
  EXPECT_DOUBLE_EQ(s.nested.dlogz, 0.2);
  EXPECT_EQ(s.sampler, "slice");
  EXPECT_DOUBLE_EQ(s.box.x_min, -1);
  EXPECT_DOUBLE_EQ(s.box.y_max, 4);
  EXPECT_EQ(s.smc.num_particles, 77);
  EXPECT_EQ(s.map_laplace.num_starts, 3);
  EXPECT_THROW(SolverOptionsFromJson("smc", json{{"smc", {{"particles", 3}}}}, "x"), InputError);
  EXPECT_THROW(SolverOptionsFromJson("smc", json{{"box", {1, 2}}}, "x"), InputError);
  EXPECT_THROW(SolverOptionsFromJson("nuts", json{{"nuts", {{"chain", 2}}}}, "x"), InputError);
  // Per-problem overrides merge into the label's options.
  json j = Minimal();
  j["problems"][0]["options"] = {{"smc", {{"smc", {{"ess_fraction", 0.7}}}}}};
  j["problems"][0]["repetitions"] = 1;
  const Expanded e = Expand(j);
  EXPECT_EQ(e.jobs[1].options["smc"]["num_particles"], 50);
  EXPECT_EQ(e.jobs[1].options["smc"]["ess_fraction"], 0.7);
}

TEST(Suite, FileProblemsAreRelativeToTheSuite) {
  const std::string dir = ::testing::TempDir() + "/nsfg_suite_file_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::create_directories(dir + "/graphs");
  WriteFileAtomically(dir + "/graphs/tiny.fg",
                      "Variable Pose SE2 X0 0 0 0\n"
                      "Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 0.01 0 0 "
                      "0 0.01 0 0 0 0.0004\n");
  json j = Minimal();
  j["problems"] = {{{"file", "graphs/tiny.fg"}}};
  const Suite s = ParseSuite(j, dir + "/suite.json");
  EXPECT_EQ(s.problems[0].id, "tiny");
  EXPECT_EQ(s.problems[0].source, "file");
  const Problem p = BuildSuiteProblem(s.problems[0], "");
  EXPECT_EQ(p.graph.num_variables(), 1);
  j["problems"] = {{{"file", "graphs/missing.fg"}}};
  const Suite t = ParseSuite(j, dir + "/suite.json");
  EXPECT_THROW(BuildSuiteProblem(t.problems[0], ""), InputError);
}

}  // namespace
}  // namespace nsfg
