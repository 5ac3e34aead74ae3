#include "bench/reference_store.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/solve_output.h"
#include "problems/fg_io.h"
#include "problems/sha256.h"
#include "results/context.h"

namespace nsfg {

std::string GraphSha256(const FactorGraph& graph, const Values& ground_truth) {
  Problem p;
  p.graph = graph;
  for (const Variable& v : graph.variables()) {
    if (ground_truth.Has(v.key) && ground_truth.At(v.key).size() == v.dimension())
      p.ground_truth.Set(v.key, ground_truth.At(v.key));
    else
      p.ground_truth.Set(v.key, Eigen::VectorXd::Zero(v.dimension()));
  }
  std::ostringstream text;
  WriteFg(p, text);
  return Sha256Hex(text.str());
}

std::string ReferenceAddress(const std::string& graph_sha256, const nlohmann::json& options) {
  return Sha256Hex(graph_sha256 + "\n" + options.dump());
}

void WriteReferenceDirectory(const std::string& dir, const Reference& ref,
                             const nlohmann::json& problem, const nlohmann::json& options) {
  cli::WriteSolveOutput(dir, ref.pooled, problem, options);
  WriteFileAtomically(dir + "/certificate.md", ref.SummaryMarkdown());
  nlohmann::json cert = ref.CertificateJson();
  cert["provenance"] = {
      {"graph_sha256", problem.value("graph_sha256", "")},
      {"file", problem.value("file", "")},
      {"step", problem.contains("step") ? problem["step"] : nlohmann::json(nullptr)},
      {"dimension", problem.value("dimension", 0)},
      {"options", options},
      {"context", ContextBlock()},
      {"wall_seconds", ref.wall_seconds},
      {"num_calls", ref.pooled.num_calls},
  };
  WriteFileAtomically(dir + "/certificate.json", cert.dump(2) + "\n");
}

bool IsReferenceDirectory(const std::string& dir) {
  return std::filesystem::is_regular_file(dir + "/certificate.json");
}

nlohmann::json ReadCertificate(const std::string& dir) {
  auto read = [](const std::string& path) {
    std::ifstream in(path);
    if (!in) throw InputError(path + ": cannot open");
    nlohmann::json j;
    try {
      in >> j;
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path + ": malformed JSON: " + e.what());
    }
    return j;
  };
  const std::string cert_path = dir + "/certificate.json";
  const nlohmann::json cert = read(cert_path);
  if (!cert.is_object() || !cert.contains("certified") || !cert["certified"].is_boolean())
    throw InputError(cert_path + ": field \"certified\": expected true or false");
  if (!cert.contains("checks") || !cert["checks"].is_array())
    throw InputError(cert_path + ": field \"checks\": expected an array");
  const nlohmann::json result = read(dir + "/result.json");
  const nlohmann::json a = cert.value("log_evidence", nlohmann::json());
  const nlohmann::json b = result.contains("statistics") && result["statistics"].is_object()
                               ? result["statistics"].value("log_evidence", nlohmann::json())
                               : nlohmann::json();
  if (a != b)
    throw InputError(cert_path + ": field \"log_evidence\" (" + a.dump() + ") does not match " +
                     dir + "/result.json (" + b.dump() +
                     "): the directory holds parts of two different references");
  return cert;
}

}  // namespace nsfg
