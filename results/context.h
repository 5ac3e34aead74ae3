// The context block of every result record (as Google Benchmark's JSON
// reporter writes one): program version, git commit, build type, dependency
// versions, host, date, schema version.
#pragma once

#include <nlohmann/json.hpp>

namespace nsfg {

inline constexpr int kResultSchemaVersion = 1;

nlohmann::json ContextBlock();

}  // namespace nsfg
