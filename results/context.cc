#include "results/context.h"

#include <unistd.h>

#include <ctime>
#include <thread>

#include "nsfg/build_info.h"

namespace nsfg {

nlohmann::json ContextBlock() {
  char host[256] = "unknown";
  gethostname(host, sizeof(host) - 1);
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {
      {"program", "nsfg"},
      {"version", build_info::kVersion},
      {"git_commit", build_info::kGitCommit},
      {"build_type", build_info::kBuildType},
      {"compiler", build_info::kCompiler},
      {"dependencies",
       {{"eigen", build_info::kEigenVersion},
        {"ceres", build_info::kCeresVersion},
        {"nlohmann_json", build_info::kJsonVersion}}},
      {"host", host},
      {"num_cpus", std::thread::hardware_concurrency()},
      {"date", date},
      {"schema_version", kResultSchemaVersion},
  };
}

}  // namespace nsfg
