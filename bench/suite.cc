#include "bench/suite.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "bench/external_solver.h"
#include "bench/reference_store.h"
#include "problems/generators.h"
#include "problems/json_fields.h"
#include "problems/linear_gaussian.h"
#include "problems/plaza1.h"
#include "problems/problem_file.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "results/record.h"
#include "solvers/registry.h"

namespace nsfg {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A name for messages: JSON-quoted, so control characters show escaped.
std::string Quoted(const std::string& s) {
  return json(s).dump(-1, ' ', false, json::error_handler_t::replace);
}

// Rethrows an Options::Validate error with the suite position.
template <typename Options>
void ValidateAt(const Options& o, const std::string& where) {
  try {
    o.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(where + ": " + e.what());
  }
}

// A generator's params (Options::FromJson, next to the generator) validated
// and generated.
template <typename Options, typename Generate>
Problem Generated(const json& params, const std::string& where, Generate generate) {
  const Options o = Options::FromJson(params, where);
  ValidateAt(o, where);
  return generate(o);
}

Problem GenerateFromParams(const std::string& kind, const json& params, std::uint64_t seed,
                           const std::string& data_dir, const std::string& where) {
  auto with_seed = [seed](auto generator) {
    return [generator, seed](const auto& o) { return generator(o, seed); };
  };
  if (kind == kPoseGraphKind)
    return Generated<PoseGraphOptions>(params, where, with_seed(GeneratePoseGraph));
  if (kind == kRangeOnlyKind)
    return Generated<RangeOnlyOptions>(params, where, with_seed(GenerateRangeOnly));
  if (kind == kMultiRobotRangeKind)
    return Generated<MultiRobotRangeOptions>(params, where, with_seed(GenerateMultiRobotRange));
  if (kind == kSensorNetworkKind)
    return Generated<SensorNetworkOptions>(params, where, with_seed(GenerateSensorNetwork));
  if (kind == kAmbiguousRangeKind)
    return Generated<AmbiguousRangeOptions>(params, where, with_seed(GenerateAmbiguousRange));
  if (kind == kLinearGaussianKind)
    return Generated<LinearGaussianOptions>(params, where, with_seed(GenerateLinearGaussian));
  if (kind == kPlaza1Kind) {
    return Generated<Plaza1Options>(params, where, [&](Plaza1Options o) {
      o.raw_dir = (data_dir.empty() ? std::string("../shared/data") : data_dir) + "/Plaza1/raw";
      // Name the missing file before the reader does, with the way to fix it.
      for (const char* name :
           {"Plaza1_DR.txt", "Plaza1_GT.txt", "Plaza1_TD.txt", "Plaza1_TL.txt"}) {
        const std::string path = o.raw_dir + "/" + name;
        if (!fs::exists(path))
          throw InputError(path +
                           ": missing (the plaza1 problems need the Plaza1 raw data; "
                           "pass --data DIR with DIR/Plaza1/raw/" +
                           name + ")");
      }
      return GeneratePlaza1(o, seed);
    });
  }
  throw InputError(where + ": unknown generator kind \"" + kind +
                   "\" (expected pose-graph, range-only, multi-robot-range, sensor-network, "
                   "ambiguous-range, linear-gaussian or plaza1)");
}

// Merges `over` into `base` (objects recursively, other values replaced).
json Merge(json base, const json& over) {
  if (!base.is_object() || !over.is_object()) return over;
  for (const auto& [k, v] : over.items()) base[k] = base.contains(k) ? Merge(base[k], v) : v;
  return base;
}

// Checks a label's options by mapping them and validating them (an
// external label: its definition).
void CheckOptions(const std::string& name, const json& options, const std::string& where) {
  if (name == kExternalSolverName) {
    ExternalSolverSpec::FromJson(options, where);
    return;
  }
  ValidateAt(SolverOptionsFromJson(name, options, where), where);
}

}  // namespace

bool IsSafePathComponent(const std::string& name, std::size_t max_length) {
  return !name.empty() && name.size() <= max_length && name[0] != '.' &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
         });
}

bool SuiteSolver::external() const { return name == kExternalSolverName; }

const SuiteSolver& Suite::solver(const std::string& label) const {
  for (const SuiteSolver& s : solvers)
    if (s.label == label) return s;
  throw InputError("suite " + name + ": no solver labelled \"" + label + "\"");
}

Suite ParseSuite(const json& j, const std::string& origin) {
  Suite s;
  s.definition = j;
  JsonFields top(j, origin);
  std::string schema = kSuiteSchema;
  top.String("schema", &schema);
  if (schema != kSuiteSchema)
    throw InputError(top.Where("schema") + ": expected \"" + kSuiteSchema + "\", got \"" + schema +
                     "\"");
  top.String("name", &s.name);
  if (!IsSafePathComponent(s.name))
    throw InputError(top.Where("name") + ": " + Quoted(s.name) + " needs a non-empty name of " +
                     kSafeNameRule);
  top.String("description", &s.description);
  top.U64("seed", &s.seed);
  int repetitions = 1;
  double time_limit = 600.0;
  top.Int("repetitions", &repetitions);
  top.Double("time_limit_seconds", &time_limit);
  json reference_options = json::object();
  if (top.Has("reference_options")) reference_options = top.Raw("reference_options");
  if (!reference_options.is_object())
    throw InputError(top.Where("reference_options") + ": expected an object of solver options");
  if (!top.Has("solvers")) throw InputError(top.Where("solvers") + ": missing");
  const json& solvers = top.Raw("solvers");
  if (!solvers.is_object() || solvers.empty())
    throw InputError(top.Where("solvers") + ": expected a non-empty object of labels");
  for (const auto& [label, def] : solvers.items()) {
    if (!IsSafePathComponent(label))
      throw InputError(top.Where("solvers") + ": label " + Quoted(label) + " needs " +
                       kSafeNameRule);
    const std::string where = top.Where("solvers") + "." + label;
    SuiteSolver sv{label, label, json::object()};
    if (def.is_object() && def.contains("command")) {
      // An external estimator: the definition is its "options" (merged
      // per problem like a built-in label's), checked by CheckOptions.
      sv.name = kExternalSolverName;
      sv.options = def;
      CheckOptions(sv.name, sv.options, where);
      s.solvers.push_back(sv);
      continue;
    }
    JsonFields f(def, where);
    f.String("name", &sv.name);
    if (f.Has("options")) sv.options = f.Raw("options");
    f.Done();
    if (!FindSolverEntry(sv.name))
      throw InputError(where + ".name: unknown solver \"" + sv.name + "\" (expected " +
                       SolverNamesText() + ", or an external estimator with \"command\")");
    CheckOptions(sv.name, sv.options, where + ".options");
    s.solvers.push_back(sv);
  }
  // nlohmann's object keeps keys sorted; the definition order of labels
  // does not matter (problems list theirs).
  if (!top.Has("problems")) throw InputError(top.Where("problems") + ": missing");
  const json& problems = top.Raw("problems");
  if (!problems.is_array() || problems.empty())
    throw InputError(top.Where("problems") + ": expected a non-empty list");
  top.Done();
  if (repetitions < 1) throw InputError(origin + ".repetitions: must be >= 1");
  if (!(time_limit > 0)) throw InputError(origin + ".time_limit_seconds: must be > 0");
  const fs::path base = fs::path(origin).parent_path();
  std::set<std::string> ids;
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const std::string where = origin + ".problems[" + std::to_string(i) + "]";
    JsonFields f(problems[i], where);
    SuiteProblem p;
    p.where = where;
    p.repetitions = repetitions;
    p.time_limit_seconds = time_limit;
    f.String("id", &p.id);
    f.String("class", &p.problem_class);
    if (f.Has("generator") && f.Has("file"))
      throw InputError(where + ": give either generator or file, not both");
    if (f.Has("generator")) {
      p.source = "generated";
      JsonFields g(f.Raw("generator"), f.Where("generator"));
      g.String("kind", &p.kind);
      if (p.kind.empty()) throw InputError(g.Where("kind") + ": missing");
      g.U64("seed", &p.generator_seed);
      if (g.Has("params")) p.params = g.Raw("params");
      if (!p.params.is_object()) throw InputError(g.Where("params") + ": expected an object");
      g.Done();
      if (p.problem_class.empty()) p.problem_class = p.kind;
      if (p.id.empty()) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "-s%02llu",
                      static_cast<unsigned long long>(p.generator_seed));
        p.id = p.problem_class + buf;
      }
    } else if (f.Has("file")) {
      p.source = "file";
      f.String("file", &p.file);
      p.resolved_file = fs::path(p.file).is_absolute() ? p.file : (base / p.file).string();
      if (p.problem_class.empty()) p.problem_class = "file";
      if (p.id.empty()) p.id = fs::path(p.file).stem().string();
    } else {
      throw InputError(where + ": needs a generator or a file");
    }
    if (!IsSafePathComponent(p.id))
      throw InputError(where + ".id: " + Quoted(p.id) + " needs " + kSafeNameRule);
    if (!ids.insert(p.id).second)
      throw InputError(where + ".id: duplicate problem id \"" + p.id + "\"");
    if (f.Has("steps")) {
      const json& st = f.Raw("steps");
      if (st == "final") {
        p.steps = {-1};
      } else if (st == "all") {
        p.all_steps = true;
        p.steps.clear();
      } else if (st.is_array() && !st.empty() &&
                 std::all_of(st.begin(), st.end(),
                             [](const json& x) { return x.is_number_integer(); })) {
        p.steps = st.get<std::vector<int>>();
      } else {
        f.Fail("steps", "\"final\", \"all\" or a non-empty list of step indices", st);
      }
    }
    if (f.Has("solvers")) {
      const json& sl = f.Raw("solvers");
      if (!sl.is_array() || sl.empty()) f.Fail("solvers", "a non-empty list of labels", sl);
      for (const json& l : sl) {
        if (!l.is_string()) f.Fail("solvers", "a non-empty list of labels", sl);
        p.solvers.push_back(l.get<std::string>());
      }
    } else {
      for (const SuiteSolver& sv : s.solvers) p.solvers.push_back(sv.label);
    }
    std::set<std::string> seen;
    for (const std::string& l : p.solvers) {
      bool known = false;
      for (const SuiteSolver& sv : s.solvers) known = known || sv.label == l;
      if (!known) throw InputError(where + ".solvers: unknown label \"" + l + "\"");
      if (!seen.insert(l).second)
        throw InputError(where + ".solvers: duplicate label \"" + l + "\"");
    }
    if (f.Has("options")) {
      const json& ov = f.Raw("options");
      if (!ov.is_object()) f.Fail("options", "an object of label -> options", ov);
      for (const auto& [label, o] : ov.items()) {
        if (!seen.count(label))
          throw InputError(where + ".options." + label + ": the problem does not solve this label");
        p.options[label] = o;
      }
    }
    const bool has_nsfg = seen.count("nsfg") > 0;
    p.reference = has_nsfg ? "nsfg" : "";
    if (problems[i].contains("reference")) {
      const json& r = f.Raw("reference");
      if (r.is_null())
        p.reference = "";
      else if (r.is_string())
        p.reference = r.get<std::string>();
      else
        f.Fail("reference", "a solver label, \"\" or null", r);
      if (!p.reference.empty() && !seen.count(p.reference))
        throw InputError(where + ".reference: \"" + p.reference +
                         "\" is not among the problem's solvers");
    }
    if (!p.reference.empty() && s.solver(p.reference).external())
      throw InputError(where + ".reference: \"" + p.reference +
                       "\" is an external estimator; a certified reference needs a built-in "
                       "nested-sampling label (bench/reference.h)");
    p.reference_options = reference_options;
    if (f.Has("reference_options")) {
      const json& ro = f.Raw("reference_options");
      if (!ro.is_object())
        throw InputError(f.Where("reference_options") + ": expected an object of solver options");
      p.reference_options = Merge(p.reference_options, ro);
    }
    f.Int("repetitions", &p.repetitions);
    f.Double("time_limit_seconds", &p.time_limit_seconds);
    f.Done();
    if (!p.reference.empty()) {
      const SuiteSolver& sv = s.solver(p.reference);
      const json base =
          p.options.count(p.reference) ? Merge(sv.options, p.options[p.reference]) : sv.options;
      CheckOptions(sv.name, Merge(base, p.reference_options), where + ".reference_options");
    }
    if (p.repetitions < 1) throw InputError(where + ".repetitions: must be >= 1");
    if (!(p.time_limit_seconds > 0)) throw InputError(where + ".time_limit_seconds: must be > 0");
    for (const std::string& l : p.solvers) {
      const SuiteSolver& sv = s.solver(l);
      const json merged = p.options.count(l) ? Merge(sv.options, p.options[l]) : sv.options;
      CheckOptions(sv.name, merged, where + ".options." + l);
    }
    s.problems.push_back(p);
  }
  return s;
}

Suite ReadSuiteFile(const std::string& path) {
  if (!fs::exists(path)) throw InputError(path + ": no such suite file");
  return ParseSuite(ReadJsonFile(path), path);
}

Suite LoadSuite(const std::string& name_or_path) {
  const std::vector<std::string> names = BuiltinSuiteNames();
  if (std::find(names.begin(), names.end(), name_or_path) != names.end())
    return ParseSuite(BuiltinSuiteJson(name_or_path), "suite " + name_or_path);
  if (fs::exists(name_or_path) || name_or_path.find('/') != std::string::npos ||
      (name_or_path.size() > 5 && name_or_path.substr(name_or_path.size() - 5) == ".json"))
    return ReadSuiteFile(name_or_path);
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown suite \"" + name_or_path + "\": expected a built-in (" + known +
                   ") or a suite JSON file");
}

Problem BuildSuiteProblem(const SuiteProblem& p, const std::string& data_dir) {
  if (p.source == "file") {
    // As every `nsfg` verb reads files (problems/problem_file.h).
    const std::string& path = p.resolved_file;
    if (!fs::is_regular_file(path))
      throw InputError(path + ": no such file (problem " + p.id + ")");
    return ReadProblemFile(path);
  }
  return GenerateFromParams(p.kind, p.params, p.generator_seed, data_dir,
                            "problem " + p.id + ": generator.params");
}

ProblemFacts FactsOf(const Problem& problem) {
  ProblemFacts f;
  const StepPlan plan = PlanSteps(problem.graph);
  f.num_steps = plan.num_steps();
  for (int k = 0; k < f.num_steps; ++k) {
    const FactorGraph g = StepGraph(problem.graph, plan, k);
    f.steps.push_back(
        {g.dimension(), g.num_variables(), g.num_factors(), GraphSha256(g, problem.ground_truth)});
  }
  return f;
}

std::uint64_t JobSeed(std::uint64_t suite_seed, const std::string& job_id) {
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a 64
  for (unsigned char c : job_id) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  std::uint64_t state = h ^ suite_seed;
  return SplitMix64(&state) & ((1ULL << 53) - 1);
}

std::pair<int, int> ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  auto bad = [&]() {
    return InputError("--shard: expected I/N with 1 <= I <= N (e.g. 2/3), got \"" + text + "\"");
  };
  if (slash == std::string::npos) throw bad();
  int i = 0, n = 0;
  try {
    std::size_t a = 0, b = 0;
    i = std::stoi(text.substr(0, slash), &a);
    n = std::stoi(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1) throw bad();
  } catch (const std::logic_error&) {
    throw bad();
  }
  if (n < 1 || i < 1 || i > n) throw bad();
  return {i, n};
}

namespace {

// The steps of problem `p` (ascending, unique); throws for one out of range.
std::vector<int> StepsOf(const SuiteProblem& p, int n) {
  std::vector<int> steps;
  if (p.all_steps) {
    for (int k = 0; k < n; ++k) steps.push_back(k);
  } else {
    for (int k : p.steps) {
      const int s = k < 0 ? n + k : k;
      if (s < 0 || s >= n)
        throw InputError(p.where + ".steps: step " + std::to_string(k) +
                         " is out of range (problem " + p.id + " has " + std::to_string(n) +
                         " step(s))");
      steps.push_back(s);
    }
  }
  std::sort(steps.begin(), steps.end());
  steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
  return steps;
}

json LabelOptions(const Suite& suite, const SuiteProblem& p, const std::string& label) {
  const SuiteSolver& sv = suite.solver(label);
  auto it = p.options.find(label);
  return it != p.options.end() ? Merge(sv.options, it->second) : sv.options;
}

}  // namespace

ReferenceOptions SuiteReferenceOptions(const std::string& solver_name, const json& solver_options,
                                       std::uint64_t seed, double time_limit_seconds,
                                       const std::string& where) {
  ReferenceOptions o;
  o.solver = SolverOptionsFromJson(solver_name, solver_options, where);
  o.seed = seed;
  o.time_limit_seconds = time_limit_seconds;
  return o;
}

json ReferenceAddressOptions(const ReferenceOptions& options) {
  json j = options.ToJson();
  j.erase("threads");
  return j;
}

std::vector<SuiteReference> ExpandReferences(const Suite& suite,
                                             const std::vector<ProblemFacts>& facts) {
  std::vector<SuiteReference> out;
  for (std::size_t pi = 0; pi < suite.problems.size(); ++pi) {
    const SuiteProblem& p = suite.problems[pi];
    if (p.reference.empty()) continue;
    for (int step : StepsOf(p, facts.at(pi).num_steps)) {
      SuiteReference r;
      r.problem = static_cast<int>(pi);
      r.step = step;
      r.label = p.reference;
      r.solver_name = suite.solver(p.reference).name;
      r.solver_options = Merge(LabelOptions(suite, p, p.reference), p.reference_options);
      const std::string name = p.id + "." + std::to_string(step) + ".reference";
      r.seed = JobSeed(suite.seed, name);
      const ReferenceOptions defaults;
      r.time_limit_seconds = defaults.runs * p.time_limit_seconds;
      r.graph_sha256 = facts.at(pi).steps.at(step).graph_sha256;
      r.options = ReferenceAddressOptions(SuiteReferenceOptions(
          r.solver_name, r.solver_options, r.seed, r.time_limit_seconds, name + ": options"));
      r.address = ReferenceAddress(r.graph_sha256, r.options);
      out.push_back(std::move(r));
    }
  }
  return out;
}

std::vector<Job> ExpandJobs(const Suite& suite, const std::vector<ProblemFacts>& facts) {
  const std::vector<SuiteReference> references = ExpandReferences(suite, facts);
  std::vector<Job> jobs;
  for (std::size_t pi = 0; pi < suite.problems.size(); ++pi) {
    const SuiteProblem& p = suite.problems[pi];
    const std::vector<int> steps = StepsOf(p, facts.at(pi).num_steps);
    std::vector<std::string> labels;
    if (!p.reference.empty()) labels.push_back(p.reference);
    for (const std::string& l : p.solvers)
      if (l != p.reference) labels.push_back(l);
    for (int step : steps) {
      const std::string prefix = p.id + "." + std::to_string(step) + ".";
      std::string address;
      for (const SuiteReference& ref : references)
        if (ref.problem == static_cast<int>(pi) && ref.step == step) address = ref.address;
      for (const std::string& label : labels) {
        for (int r = 0; r < p.repetitions; ++r) {
          Job j;
          j.index = static_cast<int>(jobs.size());
          j.id = prefix + label + ".r" + std::to_string(r);
          j.problem = static_cast<int>(pi);
          j.step = step;
          j.label = label;
          j.repetition = r;
          j.seed = JobSeed(suite.seed, j.id);
          j.time_limit_seconds = p.time_limit_seconds;
          j.reference_address = address;
          j.options = LabelOptions(suite, p, label);
          // An external label's own time limit replaces the problem's.
          if (suite.solver(label).external()) {
            const ExternalSolverSpec spec = ExternalSolverSpec::FromJson(j.options, j.id);
            if (spec.time_limit_seconds > 0) j.time_limit_seconds = spec.time_limit_seconds;
          }
          jobs.push_back(std::move(j));
        }
      }
    }
  }
  return jobs;
}

json ExpandedSuiteJson(const Suite& suite, const std::vector<ProblemFacts>& facts,
                       const std::vector<Job>& jobs,
                       const std::vector<SuiteReference>& references) {
  json problems = json::array();
  for (std::size_t i = 0; i < suite.problems.size(); ++i) {
    const SuiteProblem& p = suite.problems[i];
    json steps = json::array();
    for (const StepFacts& s : facts[i].steps)
      steps.push_back({{"dimension", s.dimension},
                       {"num_variables", s.num_variables},
                       {"num_factors", s.num_factors},
                       {"graph_sha256", s.graph_sha256}});
    json pj = {
        {"id", p.id},
        {"class", p.problem_class},
        {"source", p.source},
        {"generator", p.source == "generated"
                          ? json{{"kind", p.kind}, {"seed", p.generator_seed}, {"params", p.params}}
                          : json(nullptr)},
        {"source_file", p.source == "file" ? json(p.file) : json(nullptr)},
        {"file", "problems/" + p.id + ".fg"},
        {"num_steps", facts[i].num_steps},
        {"steps", steps},
        {"reference", p.reference.empty() ? json(nullptr) : json(p.reference)},
        {"repetitions", p.repetitions},
        {"time_limit_seconds", p.time_limit_seconds},
        {"shard_position", i}};
    problems.push_back(pj);
  }
  json solvers = json::object();
  for (const SuiteSolver& s : suite.solvers)
    solvers[s.label] = {{"name", s.name}, {"options", s.options}};
  json refs = json::array();
  for (const SuiteReference& r : references)
    refs.push_back({{"problem", suite.problems[r.problem].id},
                    {"step", r.step},
                    {"label", r.label},
                    {"solver", r.solver_name},
                    {"solver_options", r.solver_options},
                    {"seed", r.seed},
                    {"time_limit_seconds", r.time_limit_seconds},
                    {"graph_sha256", r.graph_sha256},
                    {"options", r.options},
                    {"address", r.address}});
  json js = json::array();
  for (const Job& j : jobs)
    js.push_back(
        {{"index", j.index},
         {"id", j.id},
         {"problem", suite.problems[j.problem].id},
         {"step", j.step},
         {"solver", j.label},
         {"repetition", j.repetition},
         {"seed", j.seed},
         {"time_limit_seconds", j.time_limit_seconds},
         {"reference", j.reference_address.empty() ? json(nullptr) : json(j.reference_address)},
         {"options", j.options}});
  return {{"schema", kSuiteSchema},
          {"name", suite.name},
          {"description", suite.description},
          {"seed", suite.seed},
          {"sharding", "problems round-robin: problem p (0-based) is in shard p mod N + 1 of N"},
          {"definition", suite.definition},
          {"solvers", solvers},
          {"problems", problems},
          {"references", refs},
          {"jobs", js}};
}

}  // namespace nsfg
