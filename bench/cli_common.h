// Shared pieces of the `nsfg` command line: loading problems by file type.
#pragma once

#include <string>

#include "problems/factor_graph.h"

namespace nsfg::cli {

// Reads a problem by its suffix: .g2o (g2o), .graph (TORO), anything else
// the .fg format. Throws InputError naming the file.
Problem LoadProblem(const std::string& path);

}  // namespace nsfg::cli
