#include "problems/fg_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/internal/format.h"
#include "problems/internal/text_parse.h"

namespace nsfg {
namespace {

using internal::FormatDouble;

using internal::Tokenize;

// The class's table entry parses the line (problems/factors/factor_class.h).
FactorPtr ParseFactor(const FgLine& line) {
  if (line.size() < 2) line.Fail("expected a factor class after \"Factor\"");
  const std::string& type = line[1];
  const FactorClass* entry = FindFactorClass(type);
  if (entry == nullptr) line.Fail("unknown factor class \"" + type + "\"");
  return entry->parse(line);
}

}  // namespace

const std::vector<std::string>& FgFactorClassNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const FactorClass& c : FactorClasses()) out.push_back(c.name);
    return out;
  }();
  return names;
}

Problem ReadFg(std::istream& in, const std::string& path) {
  Problem problem;
  std::string text;
  int number = 0;
  int records = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    std::vector<std::string> tokens = Tokenize(text);
    if (tokens.empty()) continue;
    if (tokens[0][0] == '#') {
      if (tokens[0] == "#" && tokens.size() >= 2 && tokens[1] == "nsfg-metadata") {
        const std::size_t brace = text.find('{');
        if (brace != std::string::npos) {
          try {
            problem.metadata = nlohmann::json::parse(text.substr(brace));
          } catch (const nlohmann::json::exception& e) {
            throw InputError(path + ":" + std::to_string(number) +
                             ": nsfg-metadata is not valid JSON: " + e.what());
          }
        }
      }
      continue;
    }
    FgLine line(path, number, std::move(tokens));
    if (line[0] == "Variable") {
      if (line.size() < 4)
        line.Fail("a Variable line needs <Kind> <Space> <name> <values>, got " +
                  std::to_string(line.size() - 1) + " fields");
      Variable v;
      v.key = line[3];
      if (!ParseVariableKind(line[1], &v.kind))
        line.Fail("unknown variable kind \"" + line[1] +
                  "\" (expected Pose, Landmark or Measurement)");
      if (!ParseSpace(line[2], &v.space))
        line.Fail("unknown variable space \"" + line[2] + "\" (expected SE2, R2, R1 or Bearing2D)");
      const int d = v.dimension();
      if (line.size() - 4 != d)
        line.Fail("variable " + v.key + " of space " + line[2] + " needs " + std::to_string(d) +
                  " ground-truth values, got " + std::to_string(line.size() - 4));
      Eigen::VectorXd truth(d);
      const std::vector<std::string> names = CoordinateNames(v.space);
      for (int i = 0; i < d; ++i) truth[i] = line.Number(4 + i, v.key + "." + names[i]);
      if (problem.graph.HasVariable(v.key)) line.Fail("duplicate variable name " + v.key);
      problem.graph.AddVariable(v);
      problem.ground_truth.Set(v.key, truth);
    } else if (line[0] == "Factor") {
      FactorPtr factor;
      try {
        factor = ParseFactor(line);
        problem.graph.AddFactor(factor);
      } catch (const InputError& e) {
        const std::string msg = e.what();
        if (msg.rfind(path + ":", 0) == 0) throw;
        line.Fail(msg);
      }
    } else {
      line.Fail("expected a record type Variable or Factor, got \"" + line[0] + "\"");
    }
    ++records;
  }
  if (in.bad()) throw InputError(path + ": read error");
  if (records == 0) throw InputError(path + ": the file is empty (no Variable or Factor lines)");
  if (!problem.metadata.is_object()) problem.metadata = nlohmann::json::object();
  problem.metadata["source"] = path;
  return problem;
}

Problem ReadFgFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  return ReadFg(in, path);
}

void WriteFg(const Problem& problem, std::ostream& out) {
  nlohmann::json meta = problem.metadata;
  meta.erase("source");
  if (!meta.empty()) out << "# nsfg-metadata " << meta.dump() << "\n";
  for (const Variable& v : problem.graph.variables()) {
    NSFG_CHECK(problem.ground_truth.Has(v.key)) << "variable " << v.key << " has no ground truth";
    const Eigen::VectorXd& truth = problem.ground_truth.At(v.key);
    out << "Variable " << VariableKindName(v.kind) << " " << SpaceName(v.space) << " " << v.key;
    for (int i = 0; i < truth.size(); ++i) out << " " << FormatDouble(truth[i]);
    out << "\n";
  }
  // Each class writes its own fields (Factor::FgFields); only classes the
  // reader knows are written, so that every written file reads back.
  for (const FactorPtr& f : problem.graph.factors()) {
    NSFG_CHECK(FindFactorClass(f->TypeName()) != nullptr)
        << "factor class " << f->TypeName() << " is not in the reader's table";
    out << "Factor " << f->TypeName() << " " << f->FgFields() << "\n";
  }
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot write (cannot create " + tmp + ")");
    out << contents;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot rename the temporary file into place");
  }
}

void WriteFgFile(const Problem& problem, const std::string& path) {
  std::ostringstream out;
  WriteFg(problem, out);
  WriteFileAtomically(path, out.str());
}

}  // namespace nsfg
