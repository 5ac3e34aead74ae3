#include "problems/problem_file.h"

#include <filesystem>
#include <fstream>

#include "problems/fg_io.h"
#include "problems/internal/text_parse.h"

namespace nsfg {

ProblemFormat DetectProblemFormat(const std::string& path) {
  switch (G2oFormatFromPath(path)) {
    case G2oFormat::kG2o: return ProblemFormat::kG2o;
    case G2oFormat::kToro: return ProblemFormat::kToro;
    case G2oFormat::kAuto: break;
  }
  std::ifstream in(path);
  std::string text;
  while (std::getline(in, text)) {
    const std::vector<std::string> tokens = internal::Tokenize(text);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const std::string& tag = tokens[0];
    if (tag == "VERTEX2" || tag == "EDGE2") return ProblemFormat::kToro;
    if (tag.rfind("VERTEX_", 0) == 0 || tag.rfind("EDGE_", 0) == 0 || tag == "FIX")
      return ProblemFormat::kG2o;
    break;
  }
  return ProblemFormat::kFg;
}

const char* ProblemFormatName(ProblemFormat format) {
  switch (format) {
    case ProblemFormat::kFg: return "fg";
    case ProblemFormat::kG2o: return "g2o";
    case ProblemFormat::kToro: return "toro";
  }
  return "?";
}

Problem ReadProblemFile(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  if (std::filesystem::is_directory(path)) throw InputError(path + ": is a directory, not a file");
  G2oOptions g2o;
  switch (DetectProblemFormat(path)) {
    case ProblemFormat::kFg: return ReadFgFile(path);
    case ProblemFormat::kG2o: g2o.format = G2oFormat::kG2o; break;
    case ProblemFormat::kToro: g2o.format = G2oFormat::kToro; break;
  }
  return ReadG2oFile(path, g2o);
}

}  // namespace nsfg
