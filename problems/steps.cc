#include "problems/steps.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "problems/core.h"

namespace nsfg {
namespace {

// "X12" -> ('X', 12); false if the name does not follow the convention.
bool ParsePoseName(const Key& name, char* robot, long* time) {
  if (name.size() < 2 || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
  for (std::size_t i = 1; i < name.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
  if (name.size() > 12) return false;
  *robot = name[0];
  *time = std::stol(name.substr(1));
  return true;
}

bool IsOdometryType(const Factor& f) {
  const std::string t = f.TypeName();
  return t == "SE2RelativeGaussianLikelihoodFactor" || t == "R2RelativeGaussianLikelihoodFactor" ||
         t == "SE2BearingLikelihoodFactor";
}

StepPlan BatchPlan(const FactorGraph& graph, std::string note) {
  StepPlan plan;
  plan.grouped = false;
  plan.note = std::move(note);
  plan.new_variables.emplace_back();
  for (const Variable& v : graph.variables()) plan.new_variables[0].push_back(v.key);
  plan.new_factors.emplace_back();
  for (int i = 0; i < graph.num_factors(); ++i) plan.new_factors[0].push_back(i);
  return plan;
}

enum Category { kPrior, kOdom, kPoseObsv, kLmkObsv };

// Factors filed under one variable: categories in first-seen order.
struct Filing {
  std::vector<Category> order;
  std::map<Category, std::vector<int>> factors;
  void Add(Category c, int factor) {
    if (!factors.count(c)) order.push_back(c);
    factors[c].push_back(factor);
  }
};

}  // namespace

std::vector<Key> StepPlan::VariablesUpTo(int step) const {
  std::vector<Key> out;
  for (int s = 0; s <= step; ++s)
    out.insert(out.end(), new_variables.at(s).begin(), new_variables.at(s).end());
  return out;
}

std::vector<int> StepPlan::FactorsUpTo(int step) const {
  std::vector<int> out;
  for (int s = 0; s <= step; ++s)
    out.insert(out.end(), new_factors.at(s).begin(), new_factors.at(s).end());
  return out;
}

StepPlan PlanSteps(const FactorGraph& graph, int incremental_step) {
  if (incremental_step < 1) throw std::invalid_argument("incremental_step must be >= 1");
  // 1. Poses, robots in order of first appearance, times.
  std::vector<char> robots;
  std::map<char, std::map<long, Key>> poses;  // robot -> time -> key
  std::unordered_map<Key, std::pair<char, long>> pose_of;
  long max_time = -1;
  for (const Variable& v : graph.variables()) {
    if (v.kind != VariableKind::kPose) continue;
    char robot;
    long time;
    if (!ParsePoseName(v.key, &robot, &time))
      return BatchPlan(graph, "pose name \"" + v.key +
                                  "\" is not <robot letter><time index>; solved as one batch");
    if (std::find(robots.begin(), robots.end(), robot) == robots.end()) robots.push_back(robot);
    if (!poses[robot].emplace(time, v.key).second)
      return BatchPlan(graph, "two poses share robot " + std::string(1, robot) + " and time " +
                                  std::to_string(time) + "; solved as one batch");
    pose_of[v.key] = {robot, time};
    max_time = std::max(max_time, time);
  }
  if (poses.empty()) return BatchPlan(graph, "the graph has no poses; solved as one batch");

  auto is_pose = [&](const Key& k) { return pose_of.count(k) > 0; };

  // 2. File every factor under one variable and one category.
  std::unordered_map<Key, Filing> filing;
  for (int i = 0; i < graph.num_factors(); ++i) {
    const Factor& f = *graph.factors()[i];
    const std::vector<Key>& keys = f.keys();
    if (keys.size() == 1) {
      filing[keys[0]].Add(kPrior, i);
      continue;
    }
    if (f.Role() == FactorRole::kMixture) {
      if (!is_pose(keys[0]))
        return BatchPlan(graph, "a data-association factor's observer " + keys[0] +
                                    " is not a pose; solved as one batch");
      filing[keys[0]].Add(is_pose(keys[1]) ? kPoseObsv : kLmkObsv, i);
      continue;
    }
    if (!is_pose(keys[0]))
      return BatchPlan(graph, std::string(f.TypeName()) + " between " + keys[0] + " and " +
                                  keys[1] + " starts at a non-pose; solved as one batch");
    if (is_pose(keys[1])) {
      const auto a = pose_of[keys[0]], b = pose_of[keys[1]];
      if (IsOdometryType(f) && a.first == b.first && b.second - a.second == 1)
        filing[keys[1]].Add(kOdom, i);
      else
        filing[keys[0]].Add(kPoseObsv, i);
    } else {
      filing[keys[0]].Add(kLmkObsv, i);
    }
  }

  // 3. Walk the time indices.
  StepPlan plan;
  std::unordered_set<Key> added;
  std::vector<Key> step_vars;
  std::vector<int> step_factors;
  std::vector<int> pending;  // factors waiting for a later variable
  auto emit = [&]() {
    // Postpone factors whose variables are not all present yet.
    std::vector<int> ready;
    std::vector<int> candidates = pending;
    candidates.insert(candidates.end(), step_factors.begin(), step_factors.end());
    pending.clear();
    for (int i : candidates) {
      bool all = true;
      for (const Key& k : graph.factors()[i]->keys()) all = all && added.count(k);
      (all ? ready : pending).push_back(i);
    }
    plan.new_variables.push_back(step_vars);
    plan.new_factors.push_back(ready);
    step_vars.clear();
    step_factors.clear();
  };
  for (long t = 0; t <= max_time; ++t) {
    for (char robot : robots) {
      auto it = poses[robot].find(t);
      if (it == poses[robot].end()) continue;
      const Key& p = it->second;
      step_vars.push_back(p);
      added.insert(p);
      const Filing& fp = filing[p];
      for (Category c : fp.order)
        for (int i : fp.factors.at(c)) step_factors.push_back(i);
      if (fp.factors.count(kLmkObsv)) {
        for (int i : fp.factors.at(kLmkObsv)) {
          const std::vector<Key>& keys = graph.factors()[i]->keys();
          for (std::size_t j = 1; j < keys.size(); ++j) {
            if (added.count(keys[j])) continue;
            step_vars.push_back(keys[j]);
            added.insert(keys[j]);
            auto lf = filing.find(keys[j]);
            if (lf != filing.end() && lf->second.factors.count(kPrior))
              for (int k : lf->second.factors.at(kPrior)) step_factors.push_back(k);
          }
        }
      }
    }
    if ((t + 1) % incremental_step == 0 || t == max_time) emit();
  }
  // Landmarks never observed are dropped with their priors (docs/MODEL.md §6.1).
  for (const Variable& v : graph.variables())
    if (!added.count(v.key)) plan.dropped_variables.push_back(v.key);
  for (const Key& k : plan.dropped_variables) {
    auto it = filing.find(k);
    if (it == filing.end()) continue;
    for (const auto& [c, list] : it->second.factors)
      plan.dropped_factors.insert(plan.dropped_factors.end(), list.begin(), list.end());
  }
  // Factors still pending reference dropped variables.
  plan.dropped_factors.insert(plan.dropped_factors.end(), pending.begin(), pending.end());
  return plan;
}

FactorGraph StepGraph(const FactorGraph& graph, const StepPlan& plan, int step) {
  if (step < 0 || step >= plan.num_steps())
    throw std::out_of_range("step " + std::to_string(step) + " is out of range: the graph has " +
                            std::to_string(plan.num_steps()) + " step(s), 0.." +
                            std::to_string(plan.num_steps() - 1));
  return graph.Subgraph(plan.VariablesUpTo(step), plan.FactorsUpTo(step));
}

}  // namespace nsfg
