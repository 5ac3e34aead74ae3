// Reference directories and their content addresses.
//
// A reference directory (`nsfg reference --out DIR`, and the references a
// suite stores under SUITE_DIR/references/<address>/) holds
//   result.json, samples.npy, samples.csv, weighted.npy   as `nsfg solve`
//                      writes them (bench/solve_output.h), for the pooled run
//   certificate.md     a short summary
//   certificate.json   {"certified", "failed_checks", "checks", "runs",
//                       "log_evidence", "log_evidence_error", ...,
//                       "provenance": {"graph_sha256", "step", "options",
//                       "context": {version, git commit, dependencies, host,
//                       date}, "wall_seconds", "num_calls"}}
// written in this order, each atomically, certificate.json last: a
// directory with a certificate.json whose log_evidence matches
// result.json's is complete.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "bench/reference.h"
#include "problems/factor_graph.h"

namespace nsfg {

// SHA-256 of the graph's canonical .fg text (variables with the ground
// truth given, zeros where there is none; factors in graph order).
std::string GraphSha256(const FactorGraph& graph, const Values& ground_truth);

// The content address of a reference: SHA-256 of the graph hash and the
// reference options (seed included) as canonical JSON.
std::string ReferenceAddress(const std::string& graph_sha256, const nlohmann::json& options);

// Writes `ref` into `dir` (created if needed) as described above.
void WriteReferenceDirectory(const std::string& dir, const Reference& ref,
                             const nlohmann::json& problem, const nlohmann::json& options);

// The certificate of a complete reference directory; throws InputError
// naming the file when it is missing, malformed or inconsistent with
// result.json.
nlohmann::json ReadCertificate(const std::string& dir);

// True if `dir` holds a certificate.json (a reference, not a plain solve).
bool IsReferenceDirectory(const std::string& dir);

}  // namespace nsfg
