// The authors' `.fg` factor-graph format (docs/FORMATS.md §2): one record per
// line, `Variable <Kind> <Space> <name> <ground truth...>` or
// `Factor <ClassName> <fields...>`.
//
// Extensions, all invisible to the authors' reader (which ignores lines
// whose first token is neither Variable nor Factor):
//  * blank lines and lines starting with '#' are skipped;
//  * a first line `# nsfg-metadata {json}` carries the problem's metadata
//    (generator, parameters, seed, schema version);
//  * `SE2R2RelativeGaussianLikelihoodFactor pose landmark dx dy covariance
//    <4 numbers>`: a landmark position measured in the pose frame (g2o's
//    EDGE_SE2_XY), see problems/factors/point_observation.h.
// Stricter than the authors' reader: an unknown record type, unknown class,
// wrong field count, non-numeric or non-finite number, bad covariance,
// non-positive sigma, bad mixture weights, duplicate or undeclared variable
// and an empty file are errors (InputError "path:line: ...").
// The sensor-network detection scale R is read as a double (the authors'
// parser reads it with int(), docs/MODEL.md §14.8).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "problems/factor_graph.h"

namespace nsfg {

// Every factor class name the reader accepts, in no particular order.
const std::vector<std::string>& FgFactorClassNames();

// Reads a file; throws InputError naming path:line and the field.
Problem ReadFgFile(const std::string& path);
// Reads from a stream; `path` is used in error messages only.
Problem ReadFg(std::istream& in, const std::string& path);

// Writes the problem (variables with their ground truth, then factors, in
// graph order). Numbers are written in shortest round-trip form, so
// ReadFg(WriteFg(p)) reproduces p bit for bit. Every variable needs a
// ground-truth value.
void WriteFg(const Problem& problem, std::ostream& out);
// Writes atomically: to PATH.tmp, then renames over PATH, so a failure never
// leaves a partial file in place of a good one. Throws InputError on I/O
// failure.
void WriteFgFile(const Problem& problem, const std::string& path);

// Writes `contents` to `path` atomically (temporary file + rename).
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace nsfg
