// Problems for other programs: `nsfg export` and the problem file an
// external estimator of a suite gets (bench/external_solver.h).
//
// Formats (docs/FORMATS.md §7):
//  * fg    the .fg format (problems/fg_io.h), every factor class;
//  * g2o   problems/g2o_io.h WriteG2o: SE2 poses X<id>, R2 points L<id>,
//          SE2 relative, SE2 point observation and Gaussian prior factors;
//  * toro  VERTEX2 / EDGE2 (information order I11 I12 I22 I33 I13 I23):
//          SE2 poses and SE2 relative factors only, plus at most one SE2
//          prior: on the first pose, at its value, with covariance 0.1 I
//          (the anchor the TORO reader adds back); any other factor is
//          refused;
//  * json  "nsfg.problem/1" (ProblemJson below), every factor class.
// A factor a format cannot hold is refused (InputError naming its class
// and variables), never dropped.
//
// Values. A file holds one value per variable: the ground truth
// (`nsfg export`'s default), or InitialValues, a solver-independent
// starting point that never looks at the truth (what an external estimator
// gets, so that no estimator sees the ground truth).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "problems/factor_graph.h"

namespace nsfg {

enum class ExportFormat { kFg, kG2o, kToro, kJson };
// "fg", "g2o", "toro", "json" (both ways; Parse throws
// std::invalid_argument "expected fg, g2o, toro or json, got \"x\"").
const char* ExportFormatName(ExportFormat format);
ExportFormat ParseExportFormat(const std::string& name);
// ".fg", ".g2o", ".graph", ".json".
const char* ExportFormatSuffix(ExportFormat format);

// Which values a file carries ("truth" or "initial", the JSON's "values").
enum class ExportValues { kTruth, kInitial };

// The starting point of the spanning tree's dead reckoning
// (solvers/tree_split.h DeadReckoningPoint: roots at their prior means,
// children composed along the tree edges' measurements, a new landmark on a
// seeded random point of its first range circle), with the box prior on
// variables the tree cannot reach; every coordinate 0 for a graph with no
// prior at all. Deterministic from `seed`.
Values InitialValues(const FactorGraph& graph, std::uint64_t seed);

// The JSON form ("nsfg.problem/1"; docs/FORMATS.md §7.1). `problem.ground_truth`
// holds the values written (truth or initial, as `values` says); `step` is
// the time step the graph is (-1: the whole file).
nlohmann::json ProblemJson(const Problem& problem, ExportValues values, int step);

// The file text in `format`. Throws InputError for a factor or variable the
// format cannot hold (naming it).
std::string ExportProblemText(const Problem& problem, ExportFormat format, ExportValues values,
                              int step);

// Writes ExportProblemText atomically to `path`.
void WriteProblemExport(const Problem& problem, ExportFormat format, ExportValues values, int step,
                        const std::string& path);

}  // namespace nsfg
