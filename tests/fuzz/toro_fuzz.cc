// The TORO reader (problems/g2o_io.h, format toro); checks in g2o_checks.h.
#include "tests/fuzz/g2o_checks.h"

NSFG_FUZZ_TARGET(toro) {
  nsfg::fuzz::CheckG2oBody(data, size, nsfg::G2oFormat::kToro, "input.graph");
}
