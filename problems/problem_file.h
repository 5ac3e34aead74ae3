// One reader for every problem file: every `nsfg` verb and the suites
// (file problems) read problems through ReadProblemFile.
//
// The format is chosen by the suffix when it names one (case-insensitive:
// .g2o -> g2o, .graph -> TORO, both by problems/g2o_io.h), otherwise by the
// content: the first record that is not blank or a `#` comment decides,
// VERTEX2 / EDGE2 -> TORO, VERTEX_* / EDGE_* / FIX -> g2o, anything else the
// .fg format (problems/fg_io.h; its own errors name a bad first record).
// docs/FORMATS.md describes the three formats.
#pragma once

#include <string>

#include "problems/factor_graph.h"
#include "problems/g2o_io.h"

namespace nsfg {

// The format ReadProblemFile uses for `path` (reads the file's first
// records when the suffix does not decide; an unreadable file is kFg, whose
// reader then names the problem).
enum class ProblemFormat { kFg, kG2o, kToro };
ProblemFormat DetectProblemFormat(const std::string& path);
const char* ProblemFormatName(ProblemFormat format);  // "fg", "g2o", "toro"

// Reads the problem in `path`. Throws InputError naming the file: missing,
// a directory, unreadable, or malformed (with the line).
Problem ReadProblemFile(const std::string& path);

}  // namespace nsfg
