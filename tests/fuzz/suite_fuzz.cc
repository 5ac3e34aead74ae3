// Suite JSON (bench/suite.h ReadSuiteFile -> ParseSuite, then ExpandJobs and
// ExpandReferences over made-up step counts, without building problems).
// InputError naming the file, or a suite whose every name that becomes a
// path below --out (suite name, problem ids, labels, job ids) is one safe
// path component (bench/suite.h IsSafePathComponent: no '/', no "..", no
// leading '.', no control characters).
#include "bench/suite.h"
#include "tests/fuzz/estimate_checks.h"

NSFG_FUZZ_TARGET(suite) {
  using namespace nsfg;
  const std::string path =
      fuzz::WriteScratch("suite.json", {reinterpret_cast<const char*>(data), size});
  Suite suite;
  if (!fuzz::ParseOrInputError(path, [&] { suite = ReadSuiteFile(path); })) return;
  auto expect_safe = [](const std::string& what, const std::string& name,
                        std::size_t max_length = kMaxNameLength) {
    if (!IsSafePathComponent(name, max_length))
      fuzz::Fail(what + " \"" + name + "\" is not a safe path component");
  };
  expect_safe("suite name", suite.name);
  for (const SuiteSolver& s : suite.solvers) expect_safe("label", s.label);
  std::vector<ProblemFacts> facts;
  for (const SuiteProblem& p : suite.problems) {
    expect_safe("problem id", p.id);
    ProblemFacts f;
    f.num_steps = 3;
    f.steps.resize(3);
    for (StepFacts& s : f.steps) {
      s.dimension = 3;
      s.num_variables = 1;
      s.num_factors = 1;
      s.graph_sha256 = std::string(64, 'a');
    }
    facts.push_back(f);
  }
  std::vector<Job> jobs;
  // Steps out of range and reference options are reported as InputError
  // naming the suite file's problem ("<path>.problems[i]...").
  if (!fuzz::ParseOrInputError(path, [&] {
        jobs = ExpandJobs(suite, facts);
        ExpandReferences(suite, facts);
      }))
    return;
  for (const Job& j : jobs) expect_safe("job id", j.id, kMaxJobIdLength);
}
