// The job record of `nsfg bench` (bench/RECORDS.md is the schema) and the
// file I/O every reader and writer of a suite directory shares.
//
//   DIR/suite.json             the expanded suite
//   DIR/problems/<id>.fg       the problems
//   DIR/jobs/<job_id>/         one job's solve output
//   DIR/records/<job_id>.json  one record per finished or failed job
//
// Records are written last and atomically (a unique temporary name in the
// same folder, then rename), so a record that exists is complete, and
// several processes (threads of one run, Slurm array tasks) can write into
// one DIR at the same time.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace nsfg {

inline constexpr const char* kRecordSchema = "nsfg.bench.record/1";
inline constexpr const char* kSuiteSchema = "nsfg.bench.suite/1";

// Record status values (RECORDS.md): ok, failed, timeout, unconverged (the
// solver returned but a budget stopped it before its own stopping rule:
// statistics and metrics are kept, tables count it apart and never average
// it, --resume re-runs it).
inline constexpr const char* kStatusOk = "ok";
inline constexpr const char* kStatusUnconverged = "unconverged";
inline constexpr const char* kStatusFailed = "failed";
inline constexpr const char* kStatusTimeout = "timeout";

// The path of a job's record below the suite directory.
std::string RecordPath(const std::string& dir, const std::string& job_id);

// Writes `contents` to `path` through a temporary file in the same folder
// whose name is unique to this process (`.<name>.<pid>.<n>.tmp`), then
// renames it into place; two processes writing the same file never see
// each other's half-written data. Throws InputError naming the path.
void WriteFileAtomicallyUnique(const std::string& path, const std::string& contents);

// Reads one JSON file; throws InputError naming the file (and the parser's
// position) if it cannot be read or parsed.
nlohmann::json ReadJsonFile(const std::string& path);

// Every record in DIR/records (sorted by job_id). Files that are not
// *.json (temporary files of a running writer) are ignored; a *.json that
// does not parse throws InputError naming it.
std::vector<nlohmann::json> ReadRecords(const std::string& dir);

// The fields RECORDS.md requires that `record` lacks, as JSON pointers
// (e.g. "/statistics/ess"), and fields that hold NaN/inf (not representable
// in JSON: nlohmann writes them as null, so this checks the in-memory
// value before writing). Empty = valid.
std::vector<std::string> RecordSchemaProblems(const nlohmann::json& record);

// A finite number as JSON, else null (RECORDS.md: never NaN).
nlohmann::json NumberOrNull(double value);

}  // namespace nsfg
