// Fast standard normal and standard exponential variates by the ziggurat
// method (Marsaglia & Tsang 2000, "The ziggurat method for generating random
// variables", J. Stat. Softw. 5(8); 256 layers, with Doornik's 2005
// "An improved ziggurat method" independent-bits fix). About 3-4 ns per
// variate versus ~15 ns for the polar method of nsfg::Rng::Normal, which
// matters in the random walk (dim normals per step).
//
// The samplers are exact (up to the tables' double-precision rounding) and
// use only nsfg::Rng's raw 64-bit output, so they are deterministic for a
// given stream. The tables are computed once with std::exp/std::log.
#pragma once

#include "problems/random.h"

namespace nsfg::internal {

// Standard normal N(0, 1).
double ZigguratNormal(Rng* rng);

// Standard exponential Exp(1) (so -log U in distribution).
double ZigguratExponential(Rng* rng);

// Gamma(shape, 1) for shape >= 1 by Marsaglia & Tsang (2000, ACM TOMS 26,
// 363), using ZigguratNormal: the sum of `shape` independent Exp(1) in one
// draw (the nested sampler's shrinkage simulation skips blocks of
// negligible-weight points this way).
double GammaVariate(double shape, Rng* rng);

}  // namespace nsfg::internal
