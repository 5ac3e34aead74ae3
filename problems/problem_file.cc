#include "problems/problem_file.h"

#include <filesystem>
#include <fstream>

#include "problems/fg_io.h"
#include "problems/internal/text_parse.h"

namespace nsfg {
namespace {

// What the first record (not blank, not a `#` comment) says.
struct FirstRecord {
  bool found = false;
  int line = 0;
  std::string tag;
  bool known = false;
  ProblemFormat format = ProblemFormat::kFg;
};

FirstRecord Sniff(const std::string& path) {
  FirstRecord r;
  std::ifstream in(path);
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    const std::vector<std::string> tokens = internal::Tokenize(text);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    r.found = true;
    r.line = number;
    r.tag = tokens[0];
    const std::string& tag = r.tag;
    r.known = true;
    if (tag == "Variable" || tag == "Factor") {
      r.format = ProblemFormat::kFg;
    } else if (tag == "VERTEX2" || tag == "EDGE2" || tag == "VERTEX" || tag == "EDGE" ||
               tag == "EQUIV") {
      r.format = ProblemFormat::kToro;
    } else if (tag.rfind("VERTEX_", 0) == 0 || tag.rfind("EDGE_", 0) == 0 || tag == "FIX") {
      r.format = ProblemFormat::kG2o;
    } else {
      r.known = false;
    }
    break;
  }
  return r;
}

}  // namespace

ProblemFormat DetectProblemFormat(const std::string& path) {
  const FirstRecord r = Sniff(path);
  if (r.found && r.known) return r.format;
  switch (G2oFormatFromPath(path)) {
    case G2oFormat::kG2o:
      return ProblemFormat::kG2o;
    case G2oFormat::kToro:
      return ProblemFormat::kToro;
    case G2oFormat::kAuto:
      break;
  }
  return ProblemFormat::kFg;
}

const char* ProblemFormatName(ProblemFormat format) {
  switch (format) {
    case ProblemFormat::kFg:
      return "fg";
    case ProblemFormat::kG2o:
      return "g2o";
    case ProblemFormat::kToro:
      return "toro";
  }
  return "?";
}

Problem ReadProblemFile(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  if (std::filesystem::is_directory(path)) throw InputError(path + ": is a directory, not a file");
  const FirstRecord first = Sniff(path);
  // Content no format claims, in a file whose suffix names none either.
  if (first.found && !first.known && G2oFormatFromPath(path) == G2oFormat::kAuto)
    throw InputError(path + ":" + std::to_string(first.line) +
                     ": the content matches no problem "
                     "format: the first record \"" +
                     first.tag +
                     "\" is none of .fg (Variable, "
                     "Factor), g2o (VERTEX_SE2, VERTEX_XY, EDGE_SE2, EDGE_SE2_XY, "
                     "EDGE_PRIOR_SE2, EDGE_PRIOR_XY, FIX) or TORO (VERTEX2, EDGE2, EQUIV)");
  G2oOptions g2o;
  switch (DetectProblemFormat(path)) {
    case ProblemFormat::kFg:
      return ReadFgFile(path);
    case ProblemFormat::kG2o:
      g2o.format = G2oFormat::kG2o;
      break;
    case ProblemFormat::kToro:
      g2o.format = G2oFormat::kToro;
      break;
  }
  return ReadG2oFile(path, g2o);
}

}  // namespace nsfg
