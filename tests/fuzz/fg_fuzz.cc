// The .fg reader (problems/fg_io.h): a parse either throws InputError
// naming the file, or gives a problem that survives WriteFg -> ReadFg bit for
// bit and whose factors are numerically safe at its ground truth.
#include "problems/fg_io.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/graph_checks.h"

NSFG_FUZZ_TARGET(fg) {
  using namespace nsfg;
  const std::string path =
      fuzz::WriteScratch("input.fg", {reinterpret_cast<const char*>(data), size});
  Problem p;
  if (!fuzz::ParseOrInputError(path, [&] { p = ReadFgFile(path); })) return;
  fuzz::ExpectFgRoundTrip(p, "fg");
  fuzz::ExpectFactorsSafeAtTruth(p);
}
