// g2o / TORO reading and g2o writing (problems/g2o_io.h).
#include "problems/g2o_io.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/factors/point_observation.h"
#include "problems/fg_io.h"
#include "problems/random.h"
#include "problems/steps.h"

namespace nsfg {
namespace {

Problem ReadText(const std::string& text, const std::string& path = "test.g2o",
                 const G2oOptions& options = {}) {
  std::istringstream in(text);
  return ReadG2o(in, path, G2oFormat::kAuto, options);
}

std::string WriteText(const Problem& p) {
  std::ostringstream out;
  WriteG2o(p, out);
  return out.str();
}

// The InputError message of reading `text` (fails the test if none is thrown).
std::string ReadError(const std::string& text, const std::string& path = "bad.g2o") {
  try {
    ReadText(text, path);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return "";
}

std::string WriteError(const Problem& p) {
  try {
    WriteText(p);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError from WriteG2o";
  return "";
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::path(testing::TempDir()) / ("nsfg_g2o_io_test_" + name)).string();
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// Matrices equal to `rel` relative to the largest entry.
void ExpectMatrixNear(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double rel) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), rel * b.cwiseAbs().maxCoeff()) << a << "\nvs\n" << b;
}

const char kPoseGraph[] =
    "# a comment, then a blank line\n"
    "\n"
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1.0 0.1 0.5\n"
    "VERTEX_SE2 2 2.0 0.3 4.0\n"  // heading kept verbatim (not wrapped)
    "EDGE_SE2 0 1 1.0 0.1 0.5 100 0 0 100 0 400\n"
    "EDGE_SE2 1 2 0.9 0.5 3.5 50 5 1 80 -2 400\n";

TEST(G2oIo, ReadsAPoseGraph) {
  const Problem p = ReadText(kPoseGraph, "graphs/pose.g2o");
  const FactorGraph& g = p.graph;
  ASSERT_EQ(g.num_variables(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(g.variables()[i].key, "X" + std::to_string(i));
    EXPECT_EQ(g.variables()[i].space, Space::kSE2);
    EXPECT_EQ(g.variables()[i].kind, VariableKind::kPose);
  }
  // Ground truth verbatim.
  EXPECT_EQ(p.ground_truth.At("X1"), Eigen::Vector3d(1.0, 0.1, 0.5));
  EXPECT_EQ(p.ground_truth.At("X2"), Eigen::Vector3d(2.0, 0.3, 4.0));
  EXPECT_EQ(p.metadata["source"], "graphs/pose.g2o");
  EXPECT_EQ(p.metadata["format"], "g2o");

  ASSERT_EQ(g.num_factors(), 3);
  // The anchoring prior comes first: X0 at its value, 0.1 I.
  const auto* prior = dynamic_cast<const SE2PriorFactor*>(g.factors()[0].get());
  ASSERT_NE(prior, nullptr);
  EXPECT_EQ(prior->keys(), std::vector<Key>{"X0"});
  EXPECT_EQ(prior->mean().x(), 0.0);
  EXPECT_EQ(prior->mean().theta(), 0.0);
  EXPECT_EQ(prior->noise().covariance(), Eigen::Matrix3d(0.1 * Eigen::Matrix3d::Identity()));

  const auto* e01 = dynamic_cast<const SE2BetweenFactor*>(g.factors()[1].get());
  ASSERT_NE(e01, nullptr);
  EXPECT_EQ(e01->keys(), (std::vector<Key>{"X0", "X1"}));
  EXPECT_EQ(e01->measured().x(), 1.0);
  EXPECT_EQ(e01->measured().y(), 0.1);
  EXPECT_EQ(e01->measured().theta(), WrapAngle(0.5));
  ExpectMatrixNear(e01->noise().covariance(),
                   Eigen::Vector3d(0.01, 0.01, 0.0025).asDiagonal().toDenseMatrix(), 1e-15);

  // Upper triangle I11 I12 I13 I22 I23 I33 = 50 5 1 80 -2 400.
  const auto* e12 = dynamic_cast<const SE2BetweenFactor*>(g.factors()[2].get());
  ASSERT_NE(e12, nullptr);
  EXPECT_EQ(e12->keys(), (std::vector<Key>{"X1", "X2"}));
  Eigen::Matrix3d info;
  info << 50, 5, 1, 5, 80, -2, 1, -2, 400;
  ExpectMatrixNear(e12->noise().covariance() * info, Eigen::Matrix3d::Identity(), 1e-14);
  EXPECT_EQ(e12->measured().theta(), WrapAngle(3.5));
  // The edge's log-likelihood at the truth is the one of docs/MODEL.md §3.2.
  const Values& truth = p.ground_truth;
  EXPECT_TRUE(std::isfinite(g.LogPosterior(truth)));
}

TEST(G2oIo, ToroInformationOrder) {
  // EDGE2 lists I11 I12 I22 I33 I13 I23. The six numbers 50 5 6 40 1 8 are
  // distinct and positive definite in both the TORO and the g2o reading, so
  // the order matters and both files parse.
  const Problem p =
      ReadText("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0.1 50 5 6 40 1 8\n", "pose.graph");
  EXPECT_EQ(p.metadata["format"], "toro");
  ASSERT_EQ(p.graph.num_factors(), 2);
  const auto* e = dynamic_cast<const SE2BetweenFactor*>(p.graph.factors()[1].get());
  ASSERT_NE(e, nullptr);
  Eigen::Matrix3d toro_info;  // I11 I12 I13 / I12 I22 I23 / I13 I23 I33
  toro_info << 50, 5, 1, 5, 6, 8, 1, 8, 40;
  ExpectMatrixNear(e->noise().covariance(), Eigen::Matrix3d(toro_info.inverse()), 1e-14);

  const Problem q =
      ReadText("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0.1 50 5 6 40 1 8\n");
  const auto* f = dynamic_cast<const SE2BetweenFactor*>(q.graph.factors()[1].get());
  ASSERT_NE(f, nullptr);
  Eigen::Matrix3d g2o_info;  // I11 I12 I13 I22 I23 I33 row by row
  g2o_info << 50, 5, 6, 5, 40, 1, 6, 1, 8;
  ExpectMatrixNear(f->noise().covariance(), Eigen::Matrix3d(g2o_info.inverse()), 1e-14);
  EXPECT_GT((f->noise().covariance() - e->noise().covariance()).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(G2oIo, ToroAndG2oGiveTheSameGraphForTheSameMatrix) {
  const Problem toro = ReadText(
      "VERTEX2 0 0 0 0\nVERTEX2 1 1 0.2 0.3\nEDGE2 0 1 1 0.2 0.3 20 3 30 40 -1 2\n", "a.graph");
  const Problem g2o = ReadText(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0.2 0.3\nEDGE_SE2 0 1 1 0.2 0.3 20 3 -1 30 2 40\n",
      "a.g2o");
  const auto* a = dynamic_cast<const SE2BetweenFactor*>(toro.graph.factors()[1].get());
  const auto* b = dynamic_cast<const SE2BetweenFactor*>(g2o.graph.factors()[1].get());
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(a->noise().covariance(), b->noise().covariance());
}

TEST(G2oIo, ReadsLandmarks) {
  const std::string text =
      "VERTEX_SE2 0 1 2 0.5\n"
      "VERTEX_XY 7 3 5\n"
      "EDGE_SE2_XY 0 7 3.2 1.5 25 -2 12\n";
  const Problem p = ReadText(text);
  ASSERT_EQ(p.graph.num_variables(), 2);
  EXPECT_EQ(p.graph.variables()[1].key, "L7");
  EXPECT_EQ(p.graph.variables()[1].space, Space::kR2);
  EXPECT_EQ(p.graph.variables()[1].kind, VariableKind::kLandmark);
  EXPECT_EQ(p.ground_truth.At("L7"), Eigen::Vector2d(3, 5));
  ASSERT_EQ(p.graph.num_factors(), 2);
  const auto* o = dynamic_cast<const SE2PointObservationFactor*>(p.graph.factors()[1].get());
  ASSERT_NE(o, nullptr);
  EXPECT_EQ(o->keys(), (std::vector<Key>{"X0", "L7"}));
  EXPECT_EQ(o->measured(), Eigen::Vector2d(3.2, 1.5));
  Eigen::Matrix2d info;
  info << 25, -2, -2, 12;
  ExpectMatrixNear(o->noise().covariance() * info, Eigen::Matrix2d::Identity(), 1e-15);
  // l = log N(R^T (l - t) - z; 0, I^-1).
  const Eigen::Vector2d e =
      Pose2(1, 2, 0.5).Rotation().transpose() * (Eigen::Vector2d(3, 5) - Eigen::Vector2d(1, 2)) -
      Eigen::Vector2d(3.2, 1.5);
  const double expected = -0.5 * e.dot(info * e) + 0.5 * std::log(info.determinant()) - kLogTwoPi;
  EXPECT_NEAR(o->LogLikelihood(p.ground_truth), expected, 1e-13);
}

TEST(G2oIo, LandmarkOnlyFileAnchorsTheFirstPoint) {
  const Problem p = ReadText("VERTEX_XY 3 1 2\nVERTEX_XY 4 2 2\n");
  ASSERT_EQ(p.graph.num_factors(), 1);
  const auto* prior = dynamic_cast<const R2PriorFactor*>(p.graph.factors()[0].get());
  ASSERT_NE(prior, nullptr);
  EXPECT_EQ(prior->keys(), std::vector<Key>{"L3"});
  EXPECT_EQ(prior->noise().covariance(), Eigen::Matrix2d(0.1 * Eigen::Matrix2d::Identity()));
}

TEST(G2oIo, AnchorIsTheFirstPoseVertex) {
  // A landmark first; the prior still goes on the first pose.
  const Problem p = ReadText(
      "VERTEX_XY 9 1 2\nVERTEX_SE2 5 0 0 0\nVERTEX_SE2 6 1 0 0\n"
      "EDGE_SE2 5 6 1 0 0 1 0 0 1 0 1\n");
  EXPECT_EQ(p.graph.variables()[0].key, "L9");
  EXPECT_EQ(p.graph.factors()[0]->keys(), std::vector<Key>{"X5"});
}

TEST(G2oIo, PriorCovarianceScaleOption) {
  G2oOptions options;
  options.prior_cov_scale = 0.25;
  const Problem p = ReadText(kPoseGraph, "x.g2o", options);
  const auto* prior = dynamic_cast<const SE2PriorFactor*>(p.graph.factors()[0].get());
  ASSERT_NE(prior, nullptr);
  EXPECT_EQ(prior->noise().covariance(), Eigen::Matrix3d(0.25 * Eigen::Matrix3d::Identity()));
  for (double bad : {0.0, -1.0, std::nan("")}) {
    options.prior_cov_scale = bad;
    EXPECT_THROW(ReadText(kPoseGraph, "x.g2o", options), std::invalid_argument);
  }
  options = {};
  options.add_anchor_prior = false;
  const Problem q = ReadText(kPoseGraph, "x.g2o", options);
  ASSERT_EQ(q.graph.num_factors(), 2);
  EXPECT_EQ(q.graph.factors()[0]->num_keys(), 2);
}

TEST(G2oIo, FixChoosesThePriorVertices) {
  const std::string text = std::string(kPoseGraph) + "FIX 2\n";
  const Problem p = ReadText(text);
  ASSERT_EQ(p.graph.num_factors(), 3);
  EXPECT_EQ(p.graph.factors()[0]->keys(), std::vector<Key>{"X2"});
  const auto* prior = dynamic_cast<const SE2PriorFactor*>(p.graph.factors()[0].get());
  ASSERT_NE(prior, nullptr);
  EXPECT_EQ(prior->mean().x(), 2.0);
  EXPECT_EQ(prior->mean().theta(), WrapAngle(4.0));
  // Several ids, and duplicates, in FIX order.
  const Problem q = ReadText("FIX 1 0 1\n" + std::string(kPoseGraph));
  ASSERT_EQ(q.graph.num_factors(), 4);
  EXPECT_EQ(q.graph.factors()[0]->keys(), std::vector<Key>{"X1"});
  EXPECT_EQ(q.graph.factors()[1]->keys(), std::vector<Key>{"X0"});
  EXPECT_EQ(q.graph.factors()[2]->num_keys(), 2);
}

TEST(G2oIo, ExplicitPriorEdgesReplaceTheAnchor) {
  const Problem p =
      ReadText(std::string(kPoseGraph) + "EDGE_PRIOR_SE2 1 1.0 0.1 0.5 100 0 0 100 0 400\n");
  ASSERT_EQ(p.graph.num_factors(), 3);
  EXPECT_EQ(p.graph.factors()[0]->num_keys(), 2);  // no prepended prior
  const auto* prior = dynamic_cast<const SE2PriorFactor*>(p.graph.factors()[2].get());
  ASSERT_NE(prior, nullptr);
  EXPECT_EQ(prior->keys(), std::vector<Key>{"X1"});
  ExpectMatrixNear(prior->noise().covariance(),
                   Eigen::Vector3d(0.01, 0.01, 0.0025).asDiagonal().toDenseMatrix(), 1e-15);
  const Problem q = ReadText("VERTEX_XY 1 2 3\nEDGE_PRIOR_XY 1 2 3 4 1 9\n");
  ASSERT_EQ(q.graph.num_factors(), 1);
  const auto* r2 = dynamic_cast<const R2PriorFactor*>(q.graph.factors()[0].get());
  ASSERT_NE(r2, nullptr);
  Eigen::Matrix2d info;
  info << 4, 1, 1, 9;
  ExpectMatrixNear(r2->noise().covariance() * info, Eigen::Matrix2d::Identity(), 1e-15);
}

TEST(G2oIo, EdgesMayPrecedeTheirVertices) {
  const Problem p = ReadText(
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nVERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1 0 0\n");
  EXPECT_EQ(p.graph.num_factors(), 2);
}

TEST(G2oIo, CrlfLineEndings) {
  const Problem p = ReadText(
      "VERTEX_SE2 0 0 0 0\r\nVERTEX_SE2 1 1 0 0.25\r\n"
      "EDGE_SE2 0 1 1 0 0.25 1 0 0 1 0 1\r\n");
  EXPECT_EQ(p.ground_truth.At("X1")[2], 0.25);
}

TEST(G2oIo, FilesAreReadByTheirSuffix) {
  const std::string g2o = TempPath("suffix.g2o"), toro = TempPath("suffix.graph"),
                    other = TempPath("suffix.txt");
  WriteFile(g2o, kPoseGraph);
  WriteFile(toro, "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\n");
  WriteFile(other, kPoseGraph);
  EXPECT_EQ(ReadG2oFile(g2o).metadata["format"], "g2o");
  EXPECT_EQ(ReadG2oFile(g2o).metadata["source"], g2o);
  EXPECT_EQ(ReadG2oFile(toro).metadata["format"], "toro");
  EXPECT_EQ(ReadG2oFile(toro).graph.num_factors(), 2);
  try {
    ReadG2oFile(other);
    ADD_FAILURE() << "no error for an unknown suffix";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(".g2o or .graph"), std::string::npos) << e.what();
  }
  G2oOptions options;
  options.format = G2oFormat::kG2o;
  EXPECT_EQ(ReadG2oFile(other, options).graph.num_factors(), 3);
  // An explicit format beats the suffix: the TORO file is not g2o.
  EXPECT_THROW(ReadG2oFile(toro, options), InputError);
  EXPECT_THROW(ReadG2oFile(TempPath("missing.g2o")), InputError);
  EXPECT_EQ(G2oFormatFromPath("A/B.G2O"), G2oFormat::kG2o);
  EXPECT_STREQ(G2oFormatName(G2oFormat::kToro), "toro");
  for (const auto& f : {g2o, toro, other}) std::filesystem::remove(f);
}

TEST(G2oIo, TimeStepGroupingWorksOnG2oNames) {
  const Problem p =
      ReadText(std::string(kPoseGraph) + "VERTEX_XY 10 3 3\nEDGE_SE2_XY 1 10 1 1 1 0 1\n" +
               "EDGE_SE2 0 2 2 0.3 4 1 0 0 1 0 1\n");
  const StepPlan plan = PlanSteps(p.graph);
  EXPECT_TRUE(plan.grouped) << plan.note;
  EXPECT_EQ(plan.num_steps(), 3);
}

// --- round trip -------------------------------------------------------------------

const char kMixedGraph[] =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1.0000000000000002 0.1 0.49999999999999994\n"
    "VERTEX_XY 2 3.3333333333333335 -1e-300\n"
    "VERTEX_SE2 3 2.0 0.3 4.0\n"
    "EDGE_SE2 0 1 1.0 0.1 0.5 100 0 0 100 0 400\n"
    "EDGE_SE2 1 3 0.9 0.5 3.5 50 5 1 80 -2 400\n"
    "EDGE_SE2_XY 1 2 2.3 -0.1 25 -2 12\n"
    "EDGE_SE2_XY 3 2 1.0 -0.5 7 0.5 3\n"
    "EDGE_PRIOR_XY 2 3.3 0 1 0 1\n";

void ExpectSameProblem(const Problem& a, const Problem& b) {
  ASSERT_EQ(a.graph.num_variables(), b.graph.num_variables());
  for (int i = 0; i < a.graph.num_variables(); ++i) {
    const Variable& va = a.graph.variables()[i];
    const Variable& vb = b.graph.variables()[i];
    EXPECT_EQ(va.key, vb.key);
    EXPECT_EQ(va.space, vb.space);
    EXPECT_EQ(va.kind, vb.kind);
    // Bit for bit.
    EXPECT_EQ(a.ground_truth.At(va.key), b.ground_truth.At(vb.key)) << va.key;
  }
  ASSERT_EQ(a.graph.num_factors(), b.graph.num_factors());
  Rng rng(8);
  const Layout layout = a.graph.MakeLayout();
  const Eigen::VectorXd truth = layout.Flatten(a.ground_truth);
  for (int i = 0; i < a.graph.num_factors(); ++i) {
    const Factor& fa = *a.graph.factors()[i];
    const Factor& fb = *b.graph.factors()[i];
    EXPECT_STREQ(fa.TypeName(), fb.TypeName());
    EXPECT_EQ(fa.keys(), fb.keys());
    for (int trial = 0; trial < 10; ++trial) {
      Eigen::VectorXd x = truth;
      for (int k = 0; k < x.size(); ++k) x[k] += trial == 0 ? 0.0 : rng.Uniform(-0.2, 0.2);
      const Values v = layout.Unflatten(x);
      const double la = fa.LogLikelihood(v), lb = fb.LogLikelihood(v);
      EXPECT_NEAR(la, lb, 1e-12 * std::max(1.0, std::abs(la))) << fa.TypeName() << " " << i;
    }
  }
}

TEST(G2oIo, RoundTripThroughTheWriter) {
  const Problem original = ReadText(kMixedGraph);
  ASSERT_EQ(original.graph.num_factors(), 5);  // explicit EDGE_PRIOR_XY: no anchor
  const std::string written = WriteText(original);
  const Problem again = ReadText(written, "again.g2o");
  ExpectSameProblem(original, again);
  // And once more from the default-anchored pose graph: the anchor prior is
  // written as EDGE_PRIOR_SE2, so reading it back adds no second prior.
  const Problem posegraph = ReadText(kPoseGraph);
  const std::string w2 = WriteText(posegraph);
  EXPECT_EQ(w2.find("EDGE_PRIOR_SE2 0 0 0 0 10 0 0 10 0 10\n"), w2.find("EDGE_PRIOR_SE2"));
  ExpectSameProblem(posegraph, ReadText(w2));
  // Information matrices pass through two inversions per round trip: the
  // written numbers equal the file's to ~1e-15 relative (5 -> 5.000000000000001)
  // and are exact for diagonal matrices, whose written text is then a fixed point.
  const Problem diagonal = ReadText(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0.1 0.5\n"
      "EDGE_SE2 0 1 1 0.1 0.5 100 0 0 100 0 400\n");
  const std::string w3 = WriteText(diagonal);
  EXPECT_EQ(WriteText(ReadText(w3)), w3);
  EXPECT_NE(w3.find("EDGE_SE2 0 1 1 0.1 0.5 100 0 0 100 0 400\n"), std::string::npos) << w3;
  // Kept in a variable: a pointer into a temporary Problem's graph dangles
  // (UBSan's vptr check caught it under tests/harden.sh).
  const Problem reread = ReadText(w2);
  const auto* e = dynamic_cast<const SE2BetweenFactor*>(reread.graph.factors()[2].get());
  ASSERT_NE(e, nullptr);
  Eigen::Matrix3d info;
  info << 50, 5, 1, 5, 80, -2, 1, -2, 400;
  ExpectMatrixNear(Eigen::Matrix3d(e->noise().covariance().inverse()), info, 1e-15);
}

TEST(G2oIo, WriterFormat) {
  const Problem p = ReadText(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0.5 0.25\n"
      "EDGE_SE2 0 1 1 0.5 0.25 4 0 0 16 0 64\n");
  EXPECT_EQ(WriteText(p),
            "VERTEX_SE2 0 0 0 0\n"
            "VERTEX_SE2 1 1 0.5 0.25\n"
            "EDGE_PRIOR_SE2 0 0 0 0 10 0 0 10 0 10\n"
            "EDGE_SE2 0 1 1 0.5 0.25 4 0 0 16 0 64\n");
}

TEST(G2oIo, WriteFileRoundTrip) {
  const std::string path = TempPath("write.g2o");
  const Problem p = ReadText(kMixedGraph);
  WriteG2oFile(p, path);
  ExpectSameProblem(p, ReadG2oFile(path));
  std::filesystem::remove(path);
}

TEST(G2oIo, WriterRefusesWhatG2oCannotExpress) {
  {
    Problem p = ReadText(kPoseGraph);
    p.graph.AddFactor(
        std::make_shared<RangeFactor>(RangeFactor::Kind::kSE2SE2, "X0", "X2", 2.0, 0.1));
    const std::string e = WriteError(p);
    EXPECT_NE(e.find("SE2SE2RangeGaussianLikelihoodFactor (X0, X2) cannot be written to g2o"),
              std::string::npos)
        << e;
  }
  {
    Problem p;
    p.graph.AddVariable({"A3", VariableKind::kPose, Space::kSE2});
    p.ground_truth.Set("A3", Eigen::Vector3d::Zero());
    EXPECT_NE(WriteError(p).find("variable A3"), std::string::npos);
  }
  {
    Problem p;
    p.graph.AddVariable({"X03", VariableKind::kPose, Space::kSE2});
    p.ground_truth.Set("X03", Eigen::Vector3d::Zero());
    EXPECT_NE(WriteError(p).find("variable X03"), std::string::npos);
  }
  {
    Problem p;
    p.graph.AddVariable({"X3", VariableKind::kPose, Space::kSE2});
    p.graph.AddVariable({"L3", VariableKind::kLandmark, Space::kR2});
    p.ground_truth.Set("X3", Eigen::Vector3d::Zero());
    p.ground_truth.Set("L3", Eigen::Vector2d::Zero());
    EXPECT_NE(WriteError(p).find("X3 and L3 would share the g2o vertex id 3"), std::string::npos);
  }
  {
    Problem p;
    p.graph.AddVariable({"X1", VariableKind::kPose, Space::kSE2});
    EXPECT_NE(WriteError(p).find("X1 has no ground-truth value"), std::string::npos);
  }
  {
    Problem p;
    p.graph.AddVariable({"L1", VariableKind::kLandmark, Space::kSE2});  // an SE2 "L" variable
    p.ground_truth.Set("L1", Eigen::Vector3d::Zero());
    EXPECT_NE(WriteError(p).find("variable L1"), std::string::npos);
  }
}

// The point observation's .fg line is read through its factor-class table
// entry (problems/factors/point_observation.h).
TEST(G2oIo, PointObservationRoundTripsThroughFg) {
  const Problem p = ReadText(kMixedGraph);
  std::ostringstream fg;
  WriteFg(p, fg);
  EXPECT_NE(
      fg.str().find("Factor SE2R2RelativeGaussianLikelihoodFactor X1 L2 2.3 -0.1 covariance "),
      std::string::npos)
      << fg.str();
  std::istringstream in(fg.str());
  const Problem back = ReadFg(in, "back.fg");
  ExpectSameProblem(p, back);
  // Field errors are reported like every other .fg factor.
  std::istringstream bad(
      "Variable Pose SE2 X0 0 0 0\nVariable Landmark R2 L0 1 1\n"
      "Factor SE2R2RelativeGaussianLikelihoodFactor X0 L0 1 abc covariance 1 0 0 1\n");
  try {
    ReadFg(bad, "bad.fg");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "bad.fg:3: expected a number for dy, got \"abc\"");
  }
}

// --- errors -----------------------------------------------------------------------------

TEST(G2oIo, BadNumber) {
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 abc 0 0 1 0 0 1 0 1\n"),
            "bad.g2o:3: expected a number for dx, got \"abc\"");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 x 1\n"),
            "bad.g2o:3: expected a number for I23, got \"x\"");
  EXPECT_EQ(
      ReadError("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 x 0\n", "bad.graph"),
      "bad.graph:3: expected a number for I13, got \"x\"");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 nan 0\n"), "bad.g2o:1: y must be finite, got \"nan\"");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 1e999\n"), "bad.g2o:1: theta is out of range: \"1e999\"");
  EXPECT_EQ(ReadError("VERTEX_SE2 x 0 0 0\n"),
            "bad.g2o:1: expected a vertex id (a non-negative integer) for id, got \"x\"");
  EXPECT_EQ(ReadError("VERTEX_SE2 -1 0 0 0\n"),
            "bad.g2o:1: expected a vertex id (a non-negative integer) for id, got \"-1\"");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0\n"),
            "bad.g2o:1: VERTEX_SE2 needs 4 fields (id x y theta), got 3");
  EXPECT_EQ(
      ReadError("VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 0 1 0 0 1 0 0 1 0\n"),
      "bad.g2o:2: EDGE_SE2 needs 11 fields (id1 id2 dx dy dtheta I11 I12 I13 I22 I23 I33), got 10");
}

TEST(G2oIo, UnknownTag) {
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nPARAMS_SE2OFFSET 0 0 0 0\n")
                .rfind("bad.g2o:2: unknown g2o record type \"PARAMS_SE2OFFSET\"", 0),
            0u);
  EXPECT_EQ(ReadError("VERTEX2 0 0 0 0\n")
                .rfind("bad.g2o:1: unknown g2o record type \"VERTEX2\" (a TORO record", 0),
            0u);
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\n", "bad.graph")
                .rfind("bad.graph:1: unknown TORO record type \"VERTEX_SE2\"", 0),
            0u);
  EXPECT_EQ(
      ReadError("FOO 1 2\n", "bad.graph").rfind("bad.graph:1: unknown TORO record type \"FOO\"", 0),
      0u);
}

TEST(G2oIo, ThreeDimensionalRecords) {
  EXPECT_EQ(ReadError("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"),
            "bad.g2o:1: 3-D record VERTEX_SE3:QUAT is not supported (nsfg is planar)");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nEDGE_SE3:QUAT 0 1 0 0 0 0 0 0 1\n"),
            "bad.g2o:2: 3-D record EDGE_SE3:QUAT is not supported (nsfg is planar)");
  EXPECT_EQ(ReadError("VERTEX_TRACKXYZ 1 0 0 0\n"),
            "bad.g2o:1: 3-D record VERTEX_TRACKXYZ is not supported (nsfg is planar)");
  EXPECT_EQ(ReadError("VERTEX3 0 0 0 0 0 0 0\n", "bad.graph"),
            "bad.graph:1: 3-D record VERTEX3 is not supported (nsfg is planar)");
}

TEST(G2oIo, InformationNotPositiveDefinite) {
  const std::string vertices = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n";
  EXPECT_EQ(ReadError(vertices + "EDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n"),
            "bad.g2o:3: information matrix is not positive definite");
  EXPECT_EQ(ReadError(vertices + "EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n"),  // |I12| > 1
            "bad.g2o:3: information matrix is not positive definite");
  EXPECT_EQ(ReadError(vertices + "EDGE_SE2 0 1 1 0 0 0 0 0 0 0 0\n"),
            "bad.g2o:3: information matrix is not positive definite");
  EXPECT_EQ(
      ReadError("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 2 0\n", "bad.graph"),
      "bad.graph:3: information matrix is not positive definite");  // I13 = 2
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_XY 1 1 0\nEDGE_SE2_XY 0 1 1 0 1 1 1\n"),
            "bad.g2o:3: information matrix is not positive definite");
}

// An information matrix with eigenvalues 1, 4.1e10, 2.6e11 (cond 2.6e11, a
// fuzz finding of TORO: regressions/toro/ill_conditioned_information.graph).
// Eigen's cofactor inverse() of its covariance was 100 % off and not positive
// definite, so the factor whitened with garbage and the written g2o did not
// read back; by LDLT both agree with the file to cond * epsilon.
const char kIllConditionedEdge[] =
    "EDGE_SE2 0 1 1 0 0 244897166815.83316 49497917427.031921 5127796171.4273148 "
    "51347147397.84671 -7370316313.0214424 1816812508.5840607\n";

Eigen::Matrix3d IllConditionedInformation() {
  Eigen::Matrix3d info;
  info << 244897166815.83316, 49497917427.031921, 5127796171.4273148,  //
      49497917427.031921, 51347147397.84671, -7370316313.0214424,      //
      5127796171.4273148, -7370316313.0214424, 1816812508.5840607;
  return info;
}

Eigen::Matrix3d WhiteningInformation(const Problem& p, int factor) {
  const auto* e = dynamic_cast<const SE2BetweenFactor*>(p.graph.factors()[factor].get());
  if (e == nullptr) return Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d u = e->noise().sqrt_information();
  return u.transpose() * u;
}

TEST(G2oIo, IllConditionedInformationWhitensAndRoundTrips) {
  const Problem p =
      ReadText("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n" + std::string(kIllConditionedEdge));
  ASSERT_EQ(p.graph.num_factors(), 2);  // the anchor prior, the edge
  const Eigen::Matrix3d info = IllConditionedInformation();
  ExpectMatrixNear(WhiteningInformation(p, 1), info, 1e-4);
  const Problem back = ReadText(WriteText(p), "again.g2o");
  ExpectMatrixNear(WhiteningInformation(back, 1), info, 1e-4);
}

TEST(G2oIo, WriterRefusesACovarianceWhoseInverseIsNotPositiveDefinite) {
  // cond ~1e19: the reader's eigenvalue checks pass, but the rounded inverse
  // of the covariance is not positive definite, so what g2o would store could
  // not be read back.
  const Problem p = ReadText(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n"
      "EDGE_SE2 0 1 1 0 0 6.119235053764055e+18 3.5669534053991027e+17 "
      "-2.7897162205942149e+18 1.0619252490772419e+19 -3.5011280067100498e+18 "
      "2.3234430271199043e+18\n");
  const std::string error = WriteError(p);
  EXPECT_EQ(error.find("factor SE2RelativeGaussianLikelihoodFactor (X0, X1) cannot be written to "
                       "g2o: its covariance is too ill-conditioned (condition number "),
            0u)
      << error;
}

TEST(G2oIo, EdgeToUnknownVertex) {
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 7 1 0 0 1 0 0 1 0 1\n"),
            "bad.g2o:3: EDGE_SE2 refers to unknown vertex 7");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nFIX 4\n"), "bad.g2o:2: FIX refers to unknown vertex 4");
  EXPECT_EQ(
      ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_XY 1 1 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"),
      "bad.g2o:3: EDGE_SE2 needs vertex 1 to be a VERTEX_SE2, but it is a VERTEX_XY (line 2)");
  EXPECT_EQ(
      ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2_XY 0 1 1 0 1 0 1\n"),
      "bad.g2o:3: EDGE_SE2_XY needs vertex 1 to be a VERTEX_XY, but it is a VERTEX_SE2 (line 2)");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 0 1 0 0 1 0 0 1 0 1\n"),
            "bad.g2o:2: EDGE_SE2 connects vertex 0 to itself");
}

TEST(G2oIo, DuplicateVertexId) {
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 0 0\n"),
            "bad.g2o:2: duplicate vertex id 0 (first defined on line 1)");
  // Ids are shared between poses and points, as in g2o.
  EXPECT_EQ(ReadError("VERTEX_SE2 3 0 0 0\n\nVERTEX_XY 3 1 0\n"),
            "bad.g2o:3: duplicate vertex id 3 (first defined on line 1)");
}

TEST(G2oIo, EmptyFile) {
  EXPECT_EQ(ReadError(""), "bad.g2o: the file is empty (no vertex or edge records)");
  EXPECT_EQ(ReadError("# only a comment\n\n   \n", "bad.graph"),
            "bad.graph: the file is empty (no vertex or edge records)");
}

}  // namespace
}  // namespace nsfg
