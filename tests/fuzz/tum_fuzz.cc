// The TUM trajectory + landmark CSV reader (bench/estimate_io.h
// ReadTumEstimate). Input: the TUM file, then (after a NUL byte) the
// landmark CSV. InputError naming one of the two files, or a finite point
// estimate over the whole layout with headings in [-pi, pi).
#include "tests/fuzz/estimate_checks.h"

NSFG_FUZZ_TARGET(tum) {
  using namespace nsfg;
  const auto parts = fuzz::SplitInput(data, size, 2);
  const std::string tum = fuzz::WriteScratch("traj.tum", parts[0]);
  const std::string lm = fuzz::WriteScratch("lm.csv", parts.size() > 1 ? parts[1] : "");
  cli::Estimate e;
  // Errors name either file; both live in the scratch folder.
  if (!fuzz::ParseOrInputError(fuzz::ScratchDir(),
                               [&] { e = cli::ReadTumEstimate(tum, lm, fuzz::FuzzLayout()); }))
    return;
  fuzz::ExpectUsableEstimate(e);
  for (int o : {2, 5})
    if (!((*e.point)[o] >= -kPi && (*e.point)[o] < kPi)) fuzz::Fail("TUM heading not wrapped");
}
