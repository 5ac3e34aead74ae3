#include "results/record.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "problems/core.h"

namespace nsfg {
namespace fs = std::filesystem;

std::string RecordPath(const std::string& dir, const std::string& job_id) {
  return dir + "/records/" + job_id + ".json";
}

void WriteFileAtomicallyUnique(const std::string& path, const std::string& contents) {
  static std::atomic<int> counter{0};
  const fs::path target(path);
  // Built with += (GCC 12 warns falsely, -Wrestrict, on "." + string).
  std::string name(1, '.');
  name += target.filename().string();
  name += '.';
  name += std::to_string(getpid());
  name += '.';
  name += std::to_string(counter++);
  name += ".tmp";
  const fs::path tmp = target.parent_path() / name;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot write (cannot create " + tmp.string() + ")");
    out << contents;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw InputError(path + ": cannot rename the temporary file into place");
  }
}

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond a double (406).
    throw InputError(path + ": not valid JSON: " + e.what());
  }
}

std::vector<nlohmann::json> ReadRecords(const std::string& dir) {
  std::vector<std::string> paths;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir + "/records", ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".json" && name[0] != '.') paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end());
  std::vector<nlohmann::json> out;
  for (const std::string& p : paths) out.push_back(ReadJsonFile(p));
  return out;
}

nlohmann::json NumberOrNull(double value) {
  if (std::isfinite(value)) return value;
  return nullptr;
}

namespace {

void FindNonFinite(const nlohmann::json& j, const std::string& where,
                   std::vector<std::string>* out) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) out->push_back(where + " (NaN/inf)");
  if (j.is_object())
    for (const auto& [k, v] : j.items()) FindNonFinite(v, where + "/" + k, out);
  if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i)
      FindNonFinite(j[i], where + "/" + std::to_string(i), out);
}

}  // namespace

std::vector<std::string> RecordSchemaProblems(const nlohmann::json& record) {
  static const char* const kRequired[] = {"/schema",
                                          "/context",
                                          "/suite",
                                          "/job_id",
                                          "/job_index",
                                          "/problem/id",
                                          "/problem/class",
                                          "/problem/source",
                                          "/problem/generator",
                                          "/problem/file",
                                          "/problem/step",
                                          "/problem/dimension",
                                          "/problem/num_variables",
                                          "/problem/num_factors",
                                          "/solver/label",
                                          "/solver/name",
                                          "/solver/options",
                                          "/repetition",
                                          "/seed",
                                          "/threads",
                                          "/status",
                                          "/error",
                                          "/time_limit_seconds",
                                          "/wall_seconds",
                                          "/statistics/solver_status",
                                          "/statistics/solve_seconds",
                                          "/statistics/log_evidence",
                                          "/statistics/log_evidence_error",
                                          "/statistics/num_samples",
                                          "/statistics/num_calls",
                                          "/statistics/num_iterations",
                                          "/statistics/efficiency",
                                          "/statistics/ess",
                                          "/statistics/rhat_max",
                                          "/statistics/divergences",
                                          "/metrics/truth",
                                          "/metrics/reference",
                                          "/artifacts/job_dir"};
  static const char* const kTruth[] = {"/rmse", "/heading_error", "/per_variable", "/nees"};
  static const char* const kReference[] = {
      "/address",   "/mmd2",   "/mmd2_floor", "/energy",
      "/sliced_w2", "/ks_max", "/c2st",       "/association_weight_error"};
  std::vector<std::string> out;
  for (const char* p : kRequired)
    if (!record.contains(nlohmann::json::json_pointer(p))) out.push_back(p);
  const auto truth = nlohmann::json::json_pointer("/metrics/truth");
  if (record.contains(truth) && !record[truth].is_object())
    out.push_back("/metrics/truth (not an object)");
  if (record.contains(truth) && record[truth].is_object())
    for (const char* p : kTruth)
      if (!record[truth].contains(nlohmann::json::json_pointer(p)))
        out.push_back(std::string("/metrics/truth") + p);
  const auto ref = nlohmann::json::json_pointer("/metrics/reference");
  if (record.contains(ref) && !record[ref].is_null())
    for (const char* p : kReference)
      if (!record[ref].contains(nlohmann::json::json_pointer(p)))
        out.push_back(std::string("/metrics/reference") + p);
  if (record.contains("status")) {
    const std::string s = record["status"].is_string() ? record["status"].get<std::string>() : "";
    if (s != kStatusOk && s != kStatusFailed && s != kStatusTimeout && s != kStatusUnconverged)
      out.push_back("/status (not ok, failed, timeout or unconverged)");
  }
  FindNonFinite(record, "", &out);
  return out;
}

}  // namespace nsfg
