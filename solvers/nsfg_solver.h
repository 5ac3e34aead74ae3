// The nested-sampling solvers: "nsfg" (nested sampling for factor graphs,
// paper Algorithm 1) and "ns-uniform" (NS(UnifPr)), adapters of the engine
// in solvers/nested_sampler.h. Their registry entries (solvers/registry.h)
// are defined in nsfg_solver.cc; what they compute is documented in
// solvers/solver.h ("Solvers") and docs/MODEL.md.
//
// Nested sampling's options (`nlive`, `dlogz`, the sampler and its work,
// the budgets) belong to the nsfg entry: its flags, suite fields and record
// fields serve ns-uniform too.
#pragma once

#include "solvers/nested_sampler.h"
#include "solvers/solver.h"

namespace nsfg {

// The engine's options for a run of dimension `dim`: options.nested with
// seed and threads from `options` and the method from options.sampler
// ("auto": rwalk up to kAutoSliceDimension dimensions, slice above; dim 0
// resolves "auto" to rwalk, enough for Validate()).
NestedSamplerOptions NestedOptionsOf(const SolverOptions& options, int dim = 0);

}  // namespace nsfg
