// The g2o / TORO fuzz check (g2o_fuzz.cc, toro_fuzz.cc): InputError naming
// the file, or a problem that round-trips through .fg bit for bit, whose
// factors are safe at the ground truth, and that WriteG2o writes and
// ReadG2o reads back with the same variables and values (covariances pass
// through two inversions, so factors are compared by class only).
#pragma once

#include <sstream>

#include "problems/g2o_io.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/graph_checks.h"

namespace nsfg::fuzz {

inline void CheckG2oBody(const std::uint8_t* data, std::size_t size, G2oFormat format,
                         const char* name) {
  const std::string path = WriteScratch(name, {reinterpret_cast<const char*>(data), size});
  Problem p;
  if (!ParseOrInputError(path, [&] { p = ReadG2oFile(path, G2oOptions{format}); })) return;
  ExpectFgRoundTrip(p, "g2o");
  ExpectFactorsSafeAtTruth(p);
  std::ostringstream out;
  try {
    WriteG2o(p, out);
  } catch (const InputError&) {
    return;  // documented: not every read graph is expressible (e.g. X3 and L3)
  } catch (const std::exception& e) {
    Fail("WriteG2o threw a non-InputError", e.what());
  }
  std::istringstream in(out.str());
  Problem back;
  try {
    back = ReadG2o(in, "roundtrip.g2o", G2oFormat::kG2o);
  } catch (const std::exception& e) {
    Fail("the written g2o does not read back", std::string(e.what()) + "\n" + out.str());
  }
  if (back.graph.num_variables() != p.graph.num_variables() ||
      back.graph.num_factors() != p.graph.num_factors())
    Fail("g2o round trip changed the variable or factor count", out.str());
  for (int i = 0; i < p.graph.num_variables(); ++i) {
    const Key& k = p.graph.variables()[i].key;
    if (back.graph.variables()[i].key != k || back.ground_truth.At(k) != p.ground_truth.At(k))
      Fail("g2o round trip changed variable " + k);
  }
  for (int i = 0; i < p.graph.num_factors(); ++i)
    if (std::string(p.graph.factors()[i]->TypeName()) != back.graph.factors()[i]->TypeName())
      Fail("g2o round trip changed the class of factor " + std::to_string(i));
}

}  // namespace nsfg::fuzz
