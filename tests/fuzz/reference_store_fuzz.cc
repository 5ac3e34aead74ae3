// Reference directories (bench/reference_store.h ReadCertificate, and
// bench/estimate_io.h ReadEstimate of the directory as `nsfg eval
// --reference DIR` reads it). Input: certificate.json, result.json and
// samples.npy separated by NUL bytes (missing parts: no such file).
// InputError naming the directory or one of its files, or a certificate
// with a boolean "certified" and an array of checks, and finite samples or
// Gaussian over the layout.
#include "bench/reference_store.h"
#include "tests/fuzz/estimate_checks.h"

NSFG_FUZZ_TARGET(reference_store) {
  using namespace nsfg;
  const std::string dir = fuzz::FreshScratchDir("ref");
  const auto parts = fuzz::SplitInput(data, size, 3);
  const char* const names[] = {"certificate.json", "result.json", "samples.npy"};
  for (std::size_t i = 0; i < parts.size(); ++i)
    fuzz::WriteScratch(std::string("ref/") + names[i], parts[i]);
  if (!IsReferenceDirectory(dir))
    fuzz::Fail("a directory with certificate.json is not a reference");
  nlohmann::json cert;
  if (fuzz::ParseOrInputError(dir, [&] { cert = ReadCertificate(dir); })) {
    if (!cert.is_object() || !cert["certified"].is_boolean() || !cert["checks"].is_array())
      fuzz::Fail("ReadCertificate accepted a certificate without certified/checks");
  }
  cli::Estimate e;
  if (fuzz::ParseOrInputError(dir, [&] { e = cli::ReadEstimate(dir, fuzz::FuzzLayout()); }))
    fuzz::ExpectUsableEstimate(e);
}
