// Incremental time steps exactly as the authors' grouping
// (`group_nodes_factors_incrementally`, docs/MODEL.md §6): step k of a file
// holds the same variables and factors, in the same order, as in the
// authors' code, so that step-k numbers are comparable.
//
// Pose names must be <robot character><integer time> ("X12", "A3"); the
// robot character must not be a digit. Files without that naming (the
// sensor network's "0".."3", raw g2o ids) and files whose factors the
// grouping cannot file (a binary factor whose first variable is a landmark)
// get one batch step holding the whole graph in file order, and the plan
// says why (docs/MODEL.md §14.10 recommends exactly this).
//
// One deliberate difference: a factor filed under a pose whose other
// variable only appears at a later step breaks the reference solver; here
// the factor is postponed to the first step that contains all its variables.
#pragma once

#include <string>
#include <vector>

#include "problems/factor_graph.h"

namespace nsfg {

struct StepPlan {
  // Per step: the variables and factors (indices into graph.factors()) that
  // the step adds. Step k solves the union of steps 0..k.
  std::vector<std::vector<Key>> new_variables;
  std::vector<std::vector<int>> new_factors;
  bool grouped = true;                 // false: one batch step
  std::string note;                    // why the file is not grouped, or ""
  std::vector<Key> dropped_variables;  // never observed landmarks (§6.1)
  std::vector<int> dropped_factors;    // their priors

  int num_steps() const { return static_cast<int>(new_variables.size()); }
  std::vector<Key> VariablesUpTo(int step) const;
  std::vector<int> FactorsUpTo(int step) const;
};

// `incremental_step` poses per step (the authors always used 1).
StepPlan PlanSteps(const FactorGraph& graph, int incremental_step = 1);

// The graph of step k (k in [0, num_steps)); throws std::out_of_range else.
FactorGraph StepGraph(const FactorGraph& graph, const StepPlan& plan, int step);

}  // namespace nsfg
