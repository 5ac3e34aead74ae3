// The g2o reader (problems/g2o_io.h, format g2o); checks in g2o_checks.h.
#include "tests/fuzz/g2o_checks.h"

NSFG_FUZZ_TARGET(g2o) { nsfg::fuzz::CheckG2oBody(data, size, nsfg::G2oFormat::kG2o, "input.g2o"); }
