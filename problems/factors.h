// Every factor class of docs/MODEL.md §3, with the .fg class names as type
// names: the families under problems/factors/, one header each, and the
// factor-class table (problems/factors/factor_class.h) that the .fg reader,
// the mixtures' components and the table tests read. Include this header to
// use the classes by name; code that only needs the interface includes
// problems/factor.h.
//
// The seam (docs/ARCHITECTURE.md, "The factor seam"): a class implements one
// templated log-likelihood (FactorImpl, problems/factors/factor_impl.h) or,
// if it is Gaussian in an error, one templated error function
// (GaussianFactor, problems/factors/gaussian_factor.h), which gives the
// residual, normaliser, log-likelihood, AD gradient and MAP cost.
#pragma once

#include "problems/factor.h"
#include "problems/factors/bearing.h"
#include "problems/factors/between.h"
#include "problems/factors/factor_class.h"
#include "problems/factors/mixtures.h"
#include "problems/factors/priors.h"
#include "problems/factors/range.h"
#include "problems/factors/sensor_network.h"
