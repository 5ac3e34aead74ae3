// Sample CSV files (bench/estimate_io.h ReadEstimate on *.csv) and the
// authors' whitespace sample files (FILE.sample + FILE_ordering; input: the
// samples, then after a NUL byte the ordering). InputError naming the file,
// or finite samples over the layout.
#include "tests/fuzz/estimate_checks.h"

NSFG_FUZZ_TARGET(csv) {
  using namespace nsfg;
  const auto parts = fuzz::SplitInput(data, size, 2);
  if (parts.size() == 1) {
    const std::string path = fuzz::WriteScratch("samples.csv", parts[0]);
    cli::Estimate e;
    if (fuzz::ParseOrInputError(path, [&] { e = cli::ReadEstimate(path, fuzz::FuzzLayout()); }))
      fuzz::ExpectUsableEstimate(e);
    return;
  }
  const std::string path = fuzz::WriteScratch("step.sample", parts[0]);
  fuzz::WriteScratch("step_ordering", parts[1]);
  cli::Estimate e;
  if (fuzz::ParseOrInputError(fuzz::ScratchDir(),
                              [&] { e = cli::ReadEstimate(path, fuzz::FuzzLayout()); }))
    fuzz::ExpectUsableEstimate(e);
}
