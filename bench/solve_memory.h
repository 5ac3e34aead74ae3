// Issue 12, item 6: `nsfg solve` refuses, before allocating, a run whose
// memory estimate exceeds the memory available to it.
//
// Estimate (bytes; D = dimension, W = D + 3 numbers per dead point: the
// coordinates, log-weight, log-likelihood, log-volume), deliberately
// generous, since only runs that cannot possibly fit are refused:
//  * nested sampling (nsfg, ns-uniform): 4 copies of the live set (points,
//    unit-cube points, bound and sampler work space), nlive x D x 8 x 4,
//    plus 3 copies of the dead points (run, weighted.npy, equal-weight
//    samples), I x W x 8 x 3, where I = --max-iterations when given, else
//    nlive x kIterationsPerLivePoint (a run lasts about nlive x H
//    iterations, H the information in nats; 50 is above every problem we
//    solve: H <= ~35 on the 95-D Plaza1 steps);
//  * nuts: chains x (tune + draws) x D x 8 x 2;
//  * smc: num_particles x D x 8 x 4;
//  * map-laplace: num_samples x D x 8 x 2 + 4 D^2 x 8.
// Available: MemAvailable of /proc/meminfo, lowered to the cgroup (v2)
// limit memory.max - memory.current when one is set. When neither can be
// read nothing is refused.
#pragma once

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "problems/core.h"
#include "solvers/solver.h"

namespace nsfg::cli {

inline constexpr double kIterationsPerLivePoint = 50.0;

// The estimate above, and the option(s) that change it most.
struct MemoryEstimate {
  double bytes = 0.0;
  std::string options;  // e.g. "--nlive / --max-iterations"
};

inline MemoryEstimate EstimateSolveMemory(const SolverOptions& o, int dimension) {
  const double d = dimension, w = dimension + 3.0;
  if (o.solver == "nuts")
    return {o.nuts.chains * (static_cast<double>(o.nuts.tune) + o.nuts.draws) * d * 8 * 2,
            "--chains / --tune / --draws"};
  if (o.solver == "smc") return {o.smc.num_particles * d * 8 * 4, "--num-particles"};
  if (o.solver == "map-laplace")
    return {o.map_laplace.num_samples * d * 8 * 2 + 4 * d * d * 8, "--num-samples"};
  const double nlive = o.nested.nlive;
  const double iterations = o.nested.max_iterations > 0
                                ? static_cast<double>(o.nested.max_iterations)
                                : nlive * kIterationsPerLivePoint;
  return {nlive * d * 8 * 4 + iterations * w * 8 * 3, "--nlive / --max-iterations"};
}

// Bytes available to this process, if known.
inline std::optional<double> AvailableMemoryBytes() {
  std::optional<double> available;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kb;
  std::string unit;
  while (meminfo >> key >> kb) {
    std::getline(meminfo, unit);
    if (key == "MemAvailable:") available = kb * 1024.0;
  }
  std::ifstream max_file("/sys/fs/cgroup/memory.max"),
      current_file("/sys/fs/cgroup/memory.current");
  std::string max_text;
  double current = 0;
  if (max_file >> max_text && max_text != "max" && current_file >> current) {
    try {
      const double limit = std::stod(max_text) - current;
      available = available ? std::min(*available, limit) : limit;
    } catch (const std::exception&) {
    }
  }
  return available;
}

inline std::string Gib(double bytes) {
  std::ostringstream s;
  s.precision(3);
  s << bytes / (1024.0 * 1024.0 * 1024.0) << " GiB";
  return s.str();
}

// Throws InputError naming the option when the estimate exceeds the
// available memory (exit 2, before anything is allocated or written).
inline void CheckSolveMemory(const SolverOptions& o, int dimension) {
  const MemoryEstimate need = EstimateSolveMemory(o, dimension);
  const std::optional<double> have = AvailableMemoryBytes();
  if (!have || need.bytes <= *have) return;
  throw InputError("nsfg solve: the " + o.solver + " run needs an estimated " + Gib(need.bytes) +
                   " of memory (dimension " + std::to_string(dimension) + "), more than the " +
                   Gib(*have) + " available; lower " + need.options);
}

}  // namespace nsfg::cli
