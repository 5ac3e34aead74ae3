// One reader for every problem file: every `nsfg` verb and the suites
// (file problems) read problems through ReadProblemFile.
//
// The format is chosen by the content: the first record that is not blank
// or a `#` comment decides (Variable / Factor -> .fg; VERTEX2 / EDGE2 /
// EQUIV, and TORO's older VERTEX / EDGE -> TORO; VERTEX_* / EDGE_* / FIX ->
// g2o), whatever the suffix (g2o files named .txt, TORO files with any
// suffix). A first record none of these claim goes to the reader the
// suffix names (.g2o -> g2o, .graph -> TORO, case-insensitive), whose
// error names its line and type; with any other suffix it is an error
// naming the line, the record and the three formats tried. An empty or
// comment-only file goes to the reader its suffix names (.fg otherwise),
// which reports it empty. docs/FORMATS.md §2 describes the formats.
#pragma once

#include <string>

#include "problems/factor_graph.h"
#include "problems/g2o_io.h"

namespace nsfg {

// The format ReadProblemFile uses for `path` (by content, then suffix, as
// above; content no format claims with no telling suffix, and an unreadable
// file, give kFg, whose reader then names the problem).
enum class ProblemFormat { kFg, kG2o, kToro };
ProblemFormat DetectProblemFormat(const std::string& path);
const char* ProblemFormatName(ProblemFormat format);  // "fg", "g2o", "toro"

// Reads the problem in `path`. Throws InputError naming the file: missing,
// a directory, unreadable, or malformed (with the line).
Problem ReadProblemFile(const std::string& path);

}  // namespace nsfg
