#include "bench/suite.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "bench/reference_store.h"
#include "problems/fg_io.h"
#include "problems/g2o_io.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/plaza1.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "results/record.h"

namespace nsfg {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string Dump(const json& j) {
  std::string s = j.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

// Reads the fields of one JSON object, remembering which were used, so
// that Done() can name the first unknown key.
class Fields {
 public:
  Fields(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    if (!j_.is_object()) throw InputError(where_ + ": expected an object, got " + Dump(j_));
  }
  bool Has(const std::string& key) const { return j_.contains(key) && !j_[key].is_null(); }
  std::string Where(const std::string& key) const { return where_ + "." + key; }
  const json& Raw(const std::string& key) {
    used_.insert(key);
    return j_[key];
  }
  void Int(const std::string& key, int* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_number_integer()) Fail(key, "an integer", v);
    *out = v.get<int>();
  }
  void Int64(const std::string& key, std::int64_t* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_number_integer()) Fail(key, "an integer", v);
    *out = v.get<std::int64_t>();
  }
  void U64(const std::string& key, std::uint64_t* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
      Fail(key, "a non-negative integer", v);
    *out = v.get<std::uint64_t>();
  }
  void Double(const std::string& key, double* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_number()) Fail(key, "a number", v);
    *out = v.get<double>();
  }
  void Bool(const std::string& key, bool* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_boolean()) Fail(key, "true or false", v);
    *out = v.get<bool>();
  }
  void String(const std::string& key, std::string* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_string()) Fail(key, "a string", v);
    *out = v.get<std::string>();
  }
  void Vec3(const std::string& key, Eigen::Vector3d* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_array() || v.size() != 3 || !std::all_of(v.begin(), v.end(), [](const json& x) {
          return x.is_number();
        }))
      Fail(key, "3 numbers [x, y, theta]", v);
    *out = Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  }
  void Box(const std::string& key, UniformBox* out) {
    if (!Has(key)) return Mark(key);
    const json& v = Raw(key);
    if (!v.is_array() || v.size() != 4 || !std::all_of(v.begin(), v.end(), [](const json& x) {
          return x.is_number();
        }))
      Fail(key, "4 numbers [x_min, x_max, y_min, y_max]", v);
    *out = UniformBox{v[0].get<double>(), v[1].get<double>(), v[2].get<double>(),
                      v[3].get<double>()};
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& expected, const json& got) {
    throw InputError(Where(key) + ": expected " + expected + ", got " + Dump(got));
  }
  void Done() const {
    for (const auto& [k, v] : j_.items())
      if (!used_.count(k)) throw InputError(Where(k) + ": unknown field");
  }

 private:
  void Mark(const std::string& key) { used_.insert(key); }
  const json j_;  // a copy: callers may pass temporaries
  std::string where_;
  std::set<std::string> used_;
};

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

Problem GenerateFromParams(const std::string& kind, const json& params, std::uint64_t seed,
                           const std::string& data_dir, const std::string& where) {
  Fields f(params, where);
  Problem p;
  if (kind == kPoseGraphKind) {
    PoseGraphOptions o;
    f.Int("num_poses", &o.num_poses);
    f.Int("grid_size", &o.grid_size);
    f.Double("cell_scale", &o.cell_scale);
    f.Double("loop_closure_probability", &o.loop_closure_probability);
    f.Vec3("prior_sigmas", &o.prior_sigmas);
    f.Vec3("odometry_sigmas", &o.odometry_sigmas);
    f.Bool("noise_free", &o.noise_free);
    f.Done();
    ValidateAt(o, where);
    p = GeneratePoseGraph(o, seed);
  } else if (kind == kRangeOnlyKind) {
    RangeOnlyOptions o;
    f.Int("num_poses", &o.num_poses);
    f.Int("num_landmarks", &o.num_landmarks);
    f.Int("first_vertex", &o.first_vertex);
    f.Int("area_vertices", &o.area_vertices);
    f.Double("cell_scale", &o.cell_scale);
    f.Double("range_probability", &o.range_probability);
    f.Double("range_sigma", &o.range_sigma);
    f.Vec3("odometry_sigmas", &o.odometry_sigmas);
    f.Vec3("prior_sigmas", &o.prior_sigmas);
    f.Bool("noise_free", &o.noise_free);
    f.Done();
    ValidateAt(o, where);
    p = GenerateRangeOnly(o, seed);
  } else if (kind == kMultiRobotRangeKind) {
    MultiRobotRangeOptions o;
    f.Int("num_robots", &o.num_robots);
    f.Int("num_poses", &o.num_poses);
    f.Int("grid_size", &o.grid_size);
    f.Double("cell_scale", &o.cell_scale);
    f.Double("range_probability", &o.range_probability);
    f.Double("range_sigma", &o.range_sigma);
    f.Vec3("prior_sigmas", &o.prior_sigmas);
    f.Vec3("odometry_sigmas", &o.odometry_sigmas);
    f.Bool("noise_free", &o.noise_free);
    f.Done();
    ValidateAt(o, where);
    p = GenerateMultiRobotRange(o, seed);
  } else if (kind == kSensorNetworkKind) {
    SensorNetworkOptions o;
    f.Int("num_unknown", &o.num_unknown);
    f.Int("num_anchors", &o.num_anchors);
    f.Bool("random_layout", &o.random_layout);
    f.Double("range_sigma", &o.range_sigma);
    f.Double("detection_scale", &o.detection_scale);
    f.Bool("noise_free", &o.noise_free);
    f.Done();
    ValidateAt(o, where);
    p = GenerateSensorNetwork(o, seed);
  } else if (kind == kAmbiguousRangeKind) {
    AmbiguousRangeOptions o;
    std::string selection = "first", order = "landmark";
    f.Int("num_poses", &o.num_poses);
    f.Double("side_length", &o.side_length);
    f.Double("turn_radians", &o.turn_radians);
    if (f.Has("landmarks")) {
      const json& v = f.Raw("landmarks");
      if (!v.is_array()) f.Fail("landmarks", "a list of [x, y] pairs", v);
      o.landmarks.clear();
      for (const json& xy : v) {
        if (!xy.is_array() || xy.size() != 2 || !xy[0].is_number() || !xy[1].is_number())
          f.Fail("landmarks", "a list of [x, y] pairs", v);
        o.landmarks.emplace_back(xy[0].get<double>(), xy[1].get<double>());
      }
    }
    f.Double("ambiguous_fraction", &o.ambiguous_fraction);
    f.String("selection", &selection);
    f.String("observed_order", &order);
    f.Int("num_components", &o.num_components);
    f.Double("range_sigma", &o.range_sigma);
    f.Vec3("prior_sigmas", &o.prior_sigmas);
    f.Vec3("odometry_sigmas", &o.odometry_sigmas);
    f.Bool("noise_free", &o.noise_free);
    f.Done();
    if (selection != "first" && selection != "random")
      throw InputError(f.Where("selection") + ": expected first or random, got \"" + selection + "\"");
    if (order != "landmark" && order != "true-first")
      throw InputError(f.Where("observed_order") + ": expected landmark or true-first, got \"" +
                       order + "\"");
    o.selection = selection == "random" ? AmbiguousRangeOptions::Selection::kRandom
                                        : AmbiguousRangeOptions::Selection::kFirst;
    o.observed_order = order == "true-first" ? AmbiguousRangeOptions::ObservedOrder::kTrueFirst
                                             : AmbiguousRangeOptions::ObservedOrder::kLandmarkOrder;
    ValidateAt(o, where);
    p = GenerateAmbiguousRange(o, seed);
  } else if (kind == kLinearGaussianKind) {
    LinearGaussianOptions o;
    std::string space = LinearGaussianSpaceName(o.space);
    f.Int("num_poses", &o.num_poses);
    f.String("space", &space);
    f.Int("grid_size", &o.grid_size);
    f.Double("cell_scale", &o.cell_scale);
    f.Double("loop_fraction", &o.loop_fraction);
    f.Double("prior_sigma", &o.prior_sigma);
    f.Double("odometry_sigma", &o.odometry_sigma);
    f.Double("rotation_sigma", &o.rotation_sigma);
    f.Bool("noise_free", &o.noise_free);
    f.Done();
    if (space != "r2" && space != "se2")
      throw InputError(f.Where("space") + ": expected r2 or se2, got \"" + space + "\"");
    o.space = ParseLinearGaussianSpace(space);
    ValidateAt(o, where);
    p = GenerateLinearGaussian(o, seed);
  } else if (kind == kPlaza1Kind) {
    Plaza1Options o;
    f.Int("num_poses", &o.num_poses);
    f.Double("ambiguous_fraction", &o.ambiguous_fraction);
    if (f.Has("ambiguous_poses")) {
      const json& v = f.Raw("ambiguous_poses");
      if (!v.is_array() || !std::all_of(v.begin(), v.end(), [](const json& x) {
            return x.is_number_integer();
          }))
        f.Fail("ambiguous_poses", "a list of pose indices", v);
      o.ambiguous_poses = v.get<std::vector<int>>();
    }
    f.Int("range_subsample", &o.range_subsample);
    f.Double("sync_tolerance_seconds", &o.sync_tolerance_seconds);
    f.Bool("calibrate_ranges", &o.calibrate_ranges);
    f.Double("range_sigma", &o.range_sigma);
    f.Done();
    ValidateAt(o, where);
    o.raw_dir = (data_dir.empty() ? std::string("../shared/data") : data_dir) + "/Plaza1/raw";
    // Name the missing file before the reader does, with the way to fix it.
    for (const char* name : {"Plaza1_DR.txt", "Plaza1_GT.txt", "Plaza1_TD.txt", "Plaza1_TL.txt"}) {
      const std::string path = o.raw_dir + "/" + name;
      if (!fs::exists(path))
        throw InputError(path + ": missing (the plaza1 problems need the Plaza1 raw data; "
                                "pass --data DIR with DIR/Plaza1/raw/" +
                         name + ")");
    }
    p = GeneratePlaza1(o, seed);
  } else {
    throw InputError(where + ": unknown generator kind \"" + kind +
                     "\" (expected pose-graph, range-only, multi-robot-range, sensor-network, "
                     "ambiguous-range, linear-gaussian or plaza1)");
  }
  return p;
}

// Merges `over` into `base` (objects recursively, other values replaced).
json Merge(json base, const json& over) {
  if (!base.is_object() || !over.is_object()) return over;
  for (const auto& [k, v] : over.items()) base[k] = base.contains(k) ? Merge(base[k], v) : v;
  return base;
}

const std::set<std::string>& KnownSolverNames() {
  static const std::set<std::string> names = {"nsfg", "ns-uniform", "map-laplace", "smc", "nuts"};
  return names;
}

// Checks a label's options by mapping them (and Validate() where the solver
// is part of this build; a solver Solve() does not know, such as "nuts"
// before it is merged, is accepted here and recorded as failed at run time).
void CheckOptions(const std::string& name, const json& options, const std::string& where) {
  SolverOptions o = SolverOptionsFromJson(name, options, where);
  try {
    o.Validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (what.rfind("solver:", 0) == 0) return;  // solver not in this build
    throw InputError(where + ": " + what);
  }
}

}  // namespace

bool IsSafePathComponent(const std::string& name, std::size_t max_length) {
  return !name.empty() && name.size() <= max_length && name[0] != '.' &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
         });
}

const SuiteSolver& Suite::solver(const std::string& label) const {
  for (const SuiteSolver& s : solvers)
    if (s.label == label) return s;
  throw InputError("suite " + name + ": no solver labelled \"" + label + "\"");
}

SolverOptions SolverOptionsFromJson(const std::string& name, const json& options,
                                    const std::string& where) {
  SolverOptions o;
  o.solver = name;
  Fields f(options.is_null() ? json::object() : options, where);
  NestedSamplerOptions& n = o.nested;
  f.Int("nlive", &n.nlive);
  f.Double("dlogz", &n.dlogz);
  f.Int64("max_iterations", &n.max_iterations);
  f.Int64("max_calls", &n.max_calls);
  f.String("sampler", &o.sampler);
  std::string space = LrpsSpaceName(n.space);
  f.String("space", &space);
  try {
    n.space = ParseLrpsSpace(space);
  } catch (const std::invalid_argument& e) {
    throw InputError(f.Where("space") + ": " + e.what());
  }
  f.Int("walks", &n.walks);
  f.Int("slices", &n.slices);
  f.Bool("adaptive_work", &n.adaptive_work);
  f.Double("target_correlation", &n.target_correlation);
  f.Int("max_moves", &n.max_moves);
  f.Double("work_factor", &n.work_factor);
  f.Double("enlarge", &n.enlarge);
  f.Int("queue_size", &n.queue_size);
  f.Bool("add_live", &n.add_live);
  std::string target = "exact", association = "mixture";
  f.String("target", &target);
  f.String("association", &association);
  if (target == "exact") o.target = NsfgTarget::kExact;
  else if (target == "authors") o.target = NsfgTarget::kAuthors;
  else throw InputError(f.Where("target") + ": expected exact or authors, got \"" + target + "\"");
  if (association == "mixture") o.association = AssociationMode::kMixture;
  else if (association == "evidence") o.association = AssociationMode::kEvidence;
  else
    throw InputError(f.Where("association") + ": expected mixture or evidence, got \"" +
                     association + "\"");
  f.Int("direct_samples", &o.direct_samples);
  f.Int("max_association_combinations", &o.max_association_combinations);
  o.box_given = f.Has("box");
  f.Box("box", &o.box);
  // Hybrid NSFG: the prior of the variables the spanning tree cannot reach.
  f.String("unreached_prior", &o.unreached_prior);
  if (f.Has("unreached_mean")) {
    const json& v = f.Raw("unreached_mean");
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      throw InputError(f.Where("unreached_mean") + ": expected 2 numbers [x, y], got " + Dump(v));
    o.unreached_mean_x = v[0].get<double>();
    o.unreached_mean_y = v[1].get<double>();
  }
  f.Double("unreached_sigma", &o.unreached_sigma);
  if (f.Has("map_laplace")) {
    Fields m(f.Raw("map_laplace"), f.Where("map_laplace"));
    m.String("init", &o.map_laplace.init);
    m.Int("num_starts", &o.map_laplace.num_starts);
    m.Int("num_samples", &o.map_laplace.num_samples);
    m.Int("max_iterations", &o.map_laplace.max_iterations);
    m.Done();
  }
  if (f.Has("smc")) {
    Fields s(f.Raw("smc"), f.Where("smc"));
    s.Int("num_particles", &o.smc.num_particles);
    s.Double("ess_fraction", &o.smc.ess_fraction);
    s.Int("min_steps", &o.smc.min_steps);
    s.Int("max_steps", &o.smc.max_steps);
    s.Double("correlation_threshold", &o.smc.correlation_threshold);
    s.Double("target_acceptance", &o.smc.target_acceptance);
    s.Int("max_stages", &o.smc.max_stages);
    s.Done();
  }
  if (f.Has("nuts")) {
    Fields u(f.Raw("nuts"), f.Where("nuts"));
    u.Int("chains", &o.nuts.chains);
    u.Int("tune", &o.nuts.tune);
    u.Int("draws", &o.nuts.draws);
    u.Double("target_accept", &o.nuts.target_accept);
    u.Int("max_tree_depth", &o.nuts.max_tree_depth);
    u.String("init", &o.nuts.init);
    u.Done();
  }
  f.Done();
  return o;
}

Suite ParseSuite(const json& j, const std::string& origin) {
  Suite s;
  s.definition = j;
  Fields top(j, origin);
  std::string schema = kSuiteSchema;
  top.String("schema", &schema);
  if (schema != kSuiteSchema)
    throw InputError(top.Where("schema") + ": expected \"" + kSuiteSchema + "\", got \"" + schema + "\"");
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
    Fields f(def, where);
    f.String("name", &sv.name);
    if (f.Has("options")) sv.options = f.Raw("options");
    f.Done();
    if (!KnownSolverNames().count(sv.name))
      throw InputError(where + ".name: unknown solver \"" + sv.name +
                       "\" (expected nsfg, ns-uniform, map-laplace, smc or nuts)");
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
    Fields f(problems[i], where);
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
      Fields g(f.Raw("generator"), f.Where("generator"));
      g.String("kind", &p.kind);
      if (p.kind.empty()) throw InputError(g.Where("kind") + ": missing");
      g.U64("seed", &p.generator_seed);
      if (g.Has("params")) p.params = g.Raw("params");
      if (!p.params.is_object()) throw InputError(g.Where("params") + ": expected an object");
      g.Done();
      if (p.problem_class.empty()) p.problem_class = p.kind;
      if (p.id.empty()) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "-s%02llu", static_cast<unsigned long long>(p.generator_seed));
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
    if (!ids.insert(p.id).second) throw InputError(where + ".id: duplicate problem id \"" + p.id + "\"");
    if (f.Has("steps")) {
      const json& st = f.Raw("steps");
      if (st == "final") {
        p.steps = {-1};
      } else if (st == "all") {
        p.all_steps = true;
        p.steps.clear();
      } else if (st.is_array() && !st.empty() &&
                 std::all_of(st.begin(), st.end(), [](const json& x) { return x.is_number_integer(); })) {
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
      if (!seen.insert(l).second) throw InputError(where + ".solvers: duplicate label \"" + l + "\"");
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
      if (r.is_null()) p.reference = "";
      else if (r.is_string()) p.reference = r.get<std::string>();
      else f.Fail("reference", "a solver label, \"\" or null", r);
      if (!p.reference.empty() && !seen.count(p.reference))
        throw InputError(where + ".reference: \"" + p.reference + "\" is not among the problem's solvers");
    }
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
      const json base = p.options.count(p.reference) ? Merge(sv.options, p.options[p.reference])
                                                     : sv.options;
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
    // As `nsfg info` / `nsfg solve` read files: by suffix.
    const std::string& path = p.resolved_file;
    if (!fs::is_regular_file(path)) throw InputError(path + ": no such file (problem " + p.id + ")");
    const std::string ext = fs::path(path).extension().string();
    if (ext == ".g2o" || ext == ".graph") return ReadG2oFile(path);
    return ReadFgFile(path);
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
    f.steps.push_back({g.dimension(), g.num_variables(), g.num_factors(),
                       GraphSha256(g, problem.ground_truth)});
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
        throw InputError(p.where + ".steps: step " + std::to_string(k) + " is out of range (problem " +
                         p.id + " has " + std::to_string(n) + " step(s))");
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
    json pj = {{"id", p.id},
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
    js.push_back({{"index", j.index},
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
