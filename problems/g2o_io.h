// Planar g2o and TORO pose-graph files (docs/FORMATS.md §2.4, the authors'
// `G2oToroPoseGraphReader`), and a g2o writer.
//
// Records read (one per line, whitespace-separated; blank lines and lines
// starting with '#' are skipped):
//   g2o (.g2o)
//     VERTEX_SE2 id x y theta
//     VERTEX_XY id x y
//     EDGE_SE2 id1 id2 dx dy dtheta I11 I12 I13 I22 I23 I33
//     EDGE_SE2_XY id1 id2 dx dy I11 I12 I22     (landmark id2 seen from pose id1)
//     EDGE_PRIOR_SE2 id x y theta I11 I12 I13 I22 I23 I33
//     EDGE_PRIOR_XY id x y I11 I12 I22
//     FIX id [id ...]
//   TORO (.graph)
//     VERTEX2 id x y theta
//     EDGE2 id1 id2 dx dy dtheta I11 I12 I22 I33 I13 I23   (note the order)
// The information numbers are the upper triangle of a symmetric matrix I,
// which must be positive definite; the factor's covariance is I^-1.
//
// Resulting problem:
//  * variables in file vertex order: VERTEX_SE2/VERTEX2 id -> SE2 pose "X<id>",
//    VERTEX_XY id -> R2 landmark "L<id>" (the names the time-step grouping
//    and the metrics expect, docs/FORMATS.md §2.2); vertex values are the ground
//    truth, read verbatim (headings are not wrapped);
//  * factors: the anchoring priors first (below), then one factor per edge in
//    file order: EDGE_SE2/EDGE2 -> SE2RelativeGaussianLikelihoodFactor
//    (M = X_id1^-1 X_id2, MODEL.md §3.2), EDGE_SE2_XY -> SE2PointObservationFactor
//    (problems/factors/point_observation.h), EDGE_PRIOR_SE2 ->
//    UnarySE2ApproximateGaussianPriorFactor, EDGE_PRIOR_XY ->
//    UnaryR2GaussianPriorFactor. As in the authors' reader, the g2o error
//    vector is taken to be the Lie-algebra noise of MODEL.md §1.3 (g2o itself uses
//    (x, y, theta) of the relative pose; the two agree to first order);
//  * anchoring priors (the graph is otherwise only defined up to a global
//    pose): one prior per FIX'ed vertex, in FIX order; without FIX and
//    without any EDGE_PRIOR_* record, one prior on the first VERTEX_SE2 (the
//    first VERTEX_XY if there is none), as the authors do. A prior sits at the
//    vertex value with covariance prior_cov_scale * I (SE2: 3x3, R2: 2x2).
//  * metadata {"source": path, "format": "g2o" | "toro"}.
// Edges may reference vertices defined later in the file.
//
// Errors (InputError "path:line: ..."): unknown record type (naming it), 3-D
// records ("3-D record VERTEX_SE3:QUAT is not supported (nsfg is planar)"),
// wrong field count, bad numbers (`expected a number for dx, got "abc"`, the
// .fg reader's wording) or vertex ids, duplicate vertex id, edge or FIX to
// an unknown vertex or to a vertex of the wrong type, an edge from a vertex
// to itself, an information matrix that is not positive definite, and an
// empty file ("path: the file is empty ...").
#pragma once

#include <iosfwd>
#include <string>

#include "problems/factor_graph.h"

namespace nsfg {

enum class G2oFormat {
  kAuto,  // by the path's suffix: ".g2o" -> kG2o, ".graph" -> kToro
  kG2o,
  kToro,
};

// "auto", "g2o", "toro".
const char* G2oFormatName(G2oFormat format);
// The format a path's suffix implies (case-insensitive), kAuto if neither.
G2oFormat G2oFormatFromPath(const std::string& path);

struct G2oOptions {
  // Record syntax; kAuto chooses by the file name's suffix.
  G2oFormat format = G2oFormat::kAuto;
  // The anchoring priors' covariance is prior_cov_scale * I. 0.1 is the
  // authors' default and the value of every one of their scripts
  // (docs/FORMATS.md §2.4). Must be positive and finite.
  double prior_cov_scale = 0.1;
  // false: add no anchoring prior at all (FIX records are still checked but
  // ignored), e.g. to read a file written from a gauge-free graph.
  bool add_anchor_prior = true;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

// Reads a g2o or TORO file (format from options.format, else the suffix).
// Throws InputError as described above, also if the format cannot be told.
Problem ReadG2oFile(const std::string& path, const G2oOptions& options = {});
// Reads from a stream; `path` names the input in errors and metadata and, if
// `format` and options.format are both kAuto, chooses the format by suffix.
// `format` (if not kAuto) overrides options.format.
Problem ReadG2o(std::istream& in, const std::string& path, G2oFormat format,
                const G2oOptions& options = {});

// Writes a g2o file: VERTEX_SE2 / VERTEX_XY for every variable (graph order,
// values = ground truth, verbatim), then one record per factor in graph
// order: SE2RelativeGaussianLikelihoodFactor -> EDGE_SE2,
// SE2PointObservationFactor -> EDGE_SE2_XY, UnarySE2ApproximateGaussianPrior
// -> EDGE_PRIOR_SE2, UnaryR2GaussianPriorFactor -> EDGE_PRIOR_XY, with the
// information matrix Sigma^-1. Numbers are written in shortest round-trip
// form, so vertex values read back bit for bit; measurements are written
// with wrapped headings and covariances come back through two matrix
// inversions (equal to ~1e-15 relative). Because priors are written as
// EDGE_PRIOR_* records, reading the output (default options) adds no further
// prior, and ReadG2o(WriteG2o(p)) has p's variables and factors in p's
// order. (A graph without priors reads back with an anchoring prior unless
// add_anchor_prior is false.)
// Throws InputError if the problem cannot be expressed: a variable that is
// not an SE2 pose named X<id> or an R2 point named L<id> (canonical decimal
// id >= 0), two variables sharing an id (X3 and L3), a variable without a
// ground-truth value, or a factor of any other type.
void WriteG2o(const Problem& problem, std::ostream& out);
// Writes atomically (WriteFileAtomically, problems/fg_io.h).
void WriteG2oFile(const Problem& problem, const std::string& path);

}  // namespace nsfg
