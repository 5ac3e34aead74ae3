#include "solvers/registry.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace nsfg {

// Each entry is defined beside its solver.
const SolverEntry& NsfgSolverEntry();        // solvers/nsfg_solver.cc
const SolverEntry& NsUniformSolverEntry();   // solvers/nsfg_solver.cc
const SolverEntry& MapLaplaceSolverEntry();  // solvers/map_laplace.cc
const SolverEntry& SmcSolverEntry();         // solvers/smc.cc
const SolverEntry& NutsSolverEntry();        // solvers/nuts.cc

const std::vector<const SolverEntry*>& SolverRegistry() {
  static const std::vector<const SolverEntry*> entries = {
      &NsfgSolverEntry(), &NsUniformSolverEntry(), &MapLaplaceSolverEntry(), &SmcSolverEntry(),
      &NutsSolverEntry()};
  return entries;
}

const SolverEntry* FindSolverEntry(const std::string& name) {
  for (const SolverEntry* e : SolverRegistry())
    if (name == e->name) return e;
  return nullptr;
}

std::string SolverNamesText() {
  const std::vector<const SolverEntry*>& all = SolverRegistry();
  std::string text;
  for (std::size_t i = 0; i < all.size(); ++i)
    text += std::string(i == 0 ? "" : i + 1 == all.size() ? " or " : ", ") + all[i]->name;
  return text;
}

const SolverEntry& SolverEntryOrThrow(const std::string& name) {
  if (const SolverEntry* e = FindSolverEntry(name)) return *e;
  throw std::invalid_argument("solver: unknown solver \"" + name + "\" (expected " +
                              SolverNamesText() + ")");
}

SolverOptions SolverOptionsFromJson(const std::string& name, const nlohmann::json& options,
                                    const std::string& where) {
  SolverOptions o;
  o.solver = name;
  JsonFields f(options.is_null() ? nlohmann::json::object() : options, where);
  // Shared: the box (ns-uniform, smc, init box, nsfg's unreached variables).
  o.box_given = f.Has("box");
  std::vector<double> box;
  f.Numbers("box", 4, "4 numbers [x_min, x_max, y_min, y_max]", &box);
  if (!box.empty()) o.box = UniformBox{box[0], box[1], box[2], box[3]};
  for (const SolverEntry* e : SolverRegistry())
    if (e->from_json) e->from_json(&f, &o);
  f.Done();
  return o;
}

void AddSolverFlags(SolverFlags* flags) {
  CLI::App* app = flags->app;
  SolverOptions* o = flags->options;
  app->add_option("--seed", o->seed, "Master seed")->capture_default_str();
  app->add_option("--threads", o->threads, "Worker threads (results do not depend on it)")
      ->capture_default_str();
  auto box = std::make_shared<std::vector<double>>();
  app->add_option("--box", *box,
                  "ns-uniform / smc / --init box / nsfg's prior of variables the spanning tree "
                  "cannot reach: box xmin,xmax,ymin,ymax (default -100,250,-100,250)")
      ->delimiter(',');
  auto init = std::make_shared<std::string>();
  app->add_option("--init", *init,
                  std::string("map-laplace / nuts: initialisation, dead-reckoning, tree-prior or "
                              "box (uniform in --box) (default: dead-reckoning for map-laplace, "
                              "tree-prior for nuts)"));
  flags->after_parse.push_back([box, init, o]() {
    if (!box->empty()) {
      if (box->size() != 4) throw std::invalid_argument("--box: expected xmin,xmax,ymin,ymax");
      o->box = UniformBox{(*box)[0], (*box)[1], (*box)[2], (*box)[3]};
      o->box_given = true;
    }
    if (!init->empty()) {
      o->map_laplace.init = *init;
      o->nuts.init = *init;
    }
  });
  for (const SolverEntry* e : SolverRegistry())
    if (e->add_flags) e->add_flags(flags);
}

void ValidateSolverBox(const UniformBox& box) {
  if (!(std::isfinite(box.x_min) && std::isfinite(box.x_max) && box.x_min < box.x_max))
    throw std::invalid_argument("box: need finite x bounds with x_min < x_max");
  if (!(std::isfinite(box.y_min) && std::isfinite(box.y_max) && box.y_min < box.y_max))
    throw std::invalid_argument("box: need finite y bounds with y_min < y_max");
}

nlohmann::json BoxToJson(const UniformBox& box) {
  return {{"x_min", box.x_min}, {"x_max", box.x_max}, {"y_min", box.y_min}, {"y_max", box.y_max}};
}

}  // namespace nsfg
