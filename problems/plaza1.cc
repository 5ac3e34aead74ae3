#include "problems/plaza1.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "problems/core.h"
#include "problems/factors.h"
#include "problems/internal/generator_checks.h"
#include "problems/internal/generator_params.h"
#include "problems/internal/text_parse.h"
#include "problems/random.h"

namespace nsfg {
namespace {

using generator_checks::kOrderStream;  // problems/generators.h's streams
using generator_checks::kSelectionStream;

// The authors' stationarity thresholds (GeslingPalaza2EFG.py).
constexpr double kStillDistance = 1e-2;  // metres
constexpr double kStillHeading = 1e-3;   // radians
// DR row j must carry the time of GT row j + 1.
constexpr double kDrTimeTolerance = 1e-3;

struct Row {
  int line;
  std::vector<double> values;
};

// Whitespace-separated numeric table with a fixed number of columns; blank
// lines are skipped.
std::vector<Row> ReadTable(const std::string& path, const std::vector<const char*>& columns) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the Plaza1 raw file");
  std::vector<Row> rows;
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    std::istringstream tokens(text);
    std::vector<std::string> fields;
    for (std::string t; tokens >> t;) fields.push_back(t);
    if (fields.empty()) continue;
    auto fail = [&](const std::string& message) {
      throw InputError(path + ":" + std::to_string(number) + ": " + message);
    };
    if (fields.size() != columns.size()) {
      std::string names;
      for (const char* c : columns) names += std::string(names.empty() ? "" : ", ") + c;
      fail("expected " + std::to_string(columns.size()) + " numbers (" + names + "), got " +
           std::to_string(fields.size()));
    }
    Row row{number, {}};
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string& f = fields[i];
      double v = 0.0;
      const std::string error = internal::ParseFiniteDouble(f, columns[i], &v);
      if (!error.empty()) fail(error);
      row.values.push_back(v);
    }
    rows.push_back(std::move(row));
  }
  if (in.bad()) throw InputError(path + ": read error");
  if (rows.empty()) throw InputError(path + ": no data rows");
  return rows;
}

int IntegerField(double v, const std::string& path, int line, const char* column) {
  if (v != std::floor(v) || std::abs(v) > 1e9)
    throw InputError(path + ":" + std::to_string(line) + ": " + column +
                     " must be an integer, got " + std::to_string(v));
  return static_cast<int>(v);
}

// Index of the GT row nearest in time (ties: the earlier row).
int NearestRow(const std::vector<Plaza1RawData::GroundTruth>& gt, double t) {
  auto before = [](const Plaza1RawData::GroundTruth& g, double v) { return g.time < v; };
  auto it = std::lower_bound(gt.begin(), gt.end(), t, before);
  const int j = static_cast<int>(it - gt.begin());
  if (j == 0) return 0;
  if (j == static_cast<int>(gt.size())) return j - 1;
  return (t - gt[j - 1].time <= gt[j].time - t) ? j - 1 : j;
}

struct SyncedRange {
  int index;  // into raw.ranges
  int gt_row;
  int tag_row;  // into raw.tags
  double true_distance;
};

std::vector<SyncedRange> SyncRanges(const Plaza1RawData& raw, double tolerance) {
  std::vector<SyncedRange> out;
  for (int i = 0; i < static_cast<int>(raw.ranges.size()); ++i) {
    const Plaza1RawData::Range& r = raw.ranges[i];
    const int row = NearestRow(raw.ground_truth, r.time);
    if (!(std::abs(raw.ground_truth[row].time - r.time) < tolerance)) continue;
    int tag_row = 0;
    while (raw.tags[tag_row].id != r.tag) ++tag_row;  // checked by the reader
    const double d = (raw.ground_truth[row].pose.translation() - raw.tags[tag_row].position).norm();
    out.push_back({i, row, tag_row, d});
  }
  return out;
}

// The authors' test, kept verbatim: dtheta is compared with its sign, so an
// increment with d < 1 cm counts as standstill for any clockwise turn. This
// drops a few heading increments (15 in the whole file) but is needed to
// reproduce their increment counts (|dtheta| would give X8-X9 n = 3, not 2).
Key PoseKey(int k) { return std::string("X").append(std::to_string(k)); }

bool IsMoving(const Plaza1RawData::Increment& inc) {
  return !(inc.distance < kStillDistance && inc.heading_change < kStillHeading);
}

}  // namespace

Eigen::Matrix3d Plaza1OdometryUnitCovariance() {
  Eigen::Matrix3d c;
  c << 0.00022371480809277693, 2.078301032452787e-05, -6.580718418176142e-07, 2.078301032452787e-05,
      0.0001888997021315209, -4.981695496724356e-07, -6.580718418176142e-07, -4.981695496724356e-07,
      5.431968715708465e-05;
  return c;
}

void Plaza1Options::Validate() const {
  if (raw_dir.empty()) throw std::invalid_argument("raw_dir must name the Plaza1 raw folder");
  if (num_poses < 1)
    throw std::invalid_argument("num_poses must be at least 1, got " + std::to_string(num_poses));
  if (!(ambiguous_fraction >= 0.0 && ambiguous_fraction <= 1.0))
    throw std::invalid_argument("ambiguous_fraction must be in [0, 1], got " +
                                std::to_string(ambiguous_fraction));
  for (int k : ambiguous_poses)
    if (k < 1 || k >= num_poses)
      throw std::invalid_argument("ambiguous_poses must be pose indices in [1, num_poses), got " +
                                  std::to_string(k));
  if (range_subsample < 1)
    throw std::invalid_argument("range_subsample must be at least 1, got " +
                                std::to_string(range_subsample));
  if (!(std::isfinite(sync_tolerance_seconds) && sync_tolerance_seconds > 0.0))
    throw std::invalid_argument("sync_tolerance_seconds must be positive and finite, got " +
                                std::to_string(sync_tolerance_seconds));
  if (!(std::isfinite(range_sigma) && range_sigma > 0.0))
    throw std::invalid_argument("range_sigma must be positive and finite, got " +
                                std::to_string(range_sigma));
}

Plaza1RawData ReadPlaza1Raw(const std::string& dir) {
  Plaza1RawData raw;
  raw.dir = dir;
  const std::string base = dir.empty() || dir.back() == '/' ? dir : dir + "/";
  const std::string gt_path = base + "Plaza1_GT.txt", dr_path = base + "Plaza1_DR.txt",
                    td_path = base + "Plaza1_TD.txt", tl_path = base + "Plaza1_TL.txt";

  for (const Row& r : ReadTable(tl_path, {"tag id", "x", "y"})) {
    const int id = IntegerField(r.values[0], tl_path, r.line, "tag id");
    for (const auto& t : raw.tags)
      if (t.id == id)
        throw InputError(tl_path + ":" + std::to_string(r.line) + ": duplicate tag id " +
                         std::to_string(id));
    raw.tags.push_back({id, Point2(r.values[1], r.values[2])});
  }

  const std::vector<Row> gt = ReadTable(gt_path, {"time", "x", "y", "heading"});
  for (const Row& r : gt) {
    if (!raw.ground_truth.empty() && !(r.values[0] > raw.ground_truth.back().time))
      throw InputError(gt_path + ":" + std::to_string(r.line) + ": times must increase, got " +
                       std::to_string(r.values[0]) + " after " +
                       std::to_string(raw.ground_truth.back().time));
    raw.ground_truth.push_back({r.values[0], Pose2(r.values[1], r.values[2], r.values[3])});
  }

  const std::vector<Row> dr = ReadTable(dr_path, {"time", "travelled distance", "heading change"});
  if (dr.size() + 1 != gt.size())
    throw InputError(dr_path + ": expected " + std::to_string(gt.size() - 1) +
                     " rows (one per Plaza1_GT.txt row after the first), got " +
                     std::to_string(dr.size()));
  for (std::size_t j = 0; j < dr.size(); ++j) {
    const Row& r = dr[j];
    if (!(std::abs(r.values[0] - raw.ground_truth[j + 1].time) < kDrTimeTolerance))
      throw InputError(dr_path + ":" + std::to_string(r.line) + ": time " +
                       std::to_string(r.values[0]) + " does not match Plaza1_GT.txt line " +
                       std::to_string(gt[j + 1].line) + " (" +
                       std::to_string(raw.ground_truth[j + 1].time) + ")");
    raw.odometry.push_back({r.values[0], r.values[1], r.values[2]});
  }

  for (const Row& r : ReadTable(td_path, {"time", "antenna id", "tag id", "range"})) {
    const int tag = IntegerField(r.values[2], td_path, r.line, "tag id");
    bool known = false;
    for (const auto& t : raw.tags) known = known || t.id == tag;
    if (!known)
      throw InputError(td_path + ":" + std::to_string(r.line) + ": tag " + std::to_string(tag) +
                       " is not in Plaza1_TL.txt");
    raw.ranges.push_back({r.values[0], tag, r.values[3]});
  }
  return raw;
}

Plaza1RangeCalibration CalibratePlaza1Ranges(const Plaza1RawData& raw,
                                             double sync_tolerance_seconds) {
  const std::vector<SyncedRange> synced = SyncRanges(raw, sync_tolerance_seconds);
  Plaza1RangeCalibration c;
  c.num_ranges = static_cast<int>(raw.ranges.size());
  c.num_synced = static_cast<int>(synced.size());
  if (synced.size() < 2) return c;
  // Least squares of e = r - d on d (scipy.stats.linregress).
  const double n = static_cast<double>(synced.size());
  double mean_d = 0.0, mean_e = 0.0;
  for (const SyncedRange& s : synced) {
    mean_d += s.true_distance;
    mean_e += raw.ranges[s.index].range - s.true_distance;
  }
  mean_d /= n;
  mean_e /= n;
  double sxx = 0.0, sxy = 0.0;
  for (const SyncedRange& s : synced) {
    const double dd = s.true_distance - mean_d;
    sxx += dd * dd;
    sxy += dd * (raw.ranges[s.index].range - s.true_distance - mean_e);
  }
  c.slope = sxy / sxx;
  c.intercept = mean_e - c.slope * mean_d;
  double mean_res = 0.0;
  std::vector<double> residual;
  for (const SyncedRange& s : synced) {
    residual.push_back(raw.ranges[s.index].range - s.true_distance -
                       (c.slope * s.true_distance + c.intercept));
    mean_res += residual.back();
  }
  mean_res /= n;
  double ss = 0.0;
  for (double r : residual) ss += (r - mean_res) * (r - mean_res);
  c.residual_std = std::sqrt(ss / n);
  return c;
}

Problem BuildPlaza1(const Plaza1RawData& raw, const Plaza1Options& o, std::uint64_t seed) {
  o.Validate();
  NSFG_CHECK(raw.odometry.size() + 1 == raw.ground_truth.size()) << "inconsistent raw data";
  const Plaza1RangeCalibration calibration = CalibratePlaza1Ranges(raw, o.sync_tolerance_seconds);
  const double slope = o.calibrate_ranges ? calibration.slope : 0.0;
  const double intercept = o.calibrate_ranges ? calibration.intercept : 0.0;
  const std::vector<SyncedRange> synced = SyncRanges(raw, o.sync_tolerance_seconds);
  // Synced ranges per GT row, in TD order.
  std::vector<std::vector<int>> ranges_at(raw.ground_truth.size());
  for (int s = 0; s < static_cast<int>(synced.size()); ++s)
    ranges_at[synced[s].gt_row].push_back(s);

  Rng selection_rng(seed, kSelectionStream);
  Rng order_rng(seed, kOrderStream);
  const int num_tags = static_cast<int>(raw.tags.size());
  const Eigen::Matrix3d unit_cov = Plaza1OdometryUnitCovariance();
  std::vector<bool> forced(o.num_poses, false);
  for (int k : o.ambiguous_poses) forced[k] = true;

  std::vector<int> pose_rows;       // GT row of each pose
  std::vector<int> landmark_order;  // tag rows, in declaration order
  std::vector<bool> declared(num_tags, false);
  std::vector<FactorPtr> factors;
  std::vector<std::vector<double>> pending(num_tags);  // corrected ranges of the last pose
  std::vector<int> eligible_poses, ambiguous_poses_used;
  auto lmk_key = [](int tag_row) { return std::string("L").append(std::to_string(tag_row)); };

  // Emits the ranges collected for the last pose (the authors' "flush").
  auto flush = [&]() {
    const int k = static_cast<int>(pose_rows.size()) - 1;
    const Key pose = PoseKey(k);
    int tags_seen = 0, num_declared = 0;
    for (int t = 0; t < num_tags; ++t) {
      tags_seen += pending[t].empty() ? 0 : 1;
      num_declared += declared[t] ? 1 : 0;
    }
    for (int t = 0; t < num_tags; ++t) {
      if (pending[t].empty()) continue;
      double sum = 0.0;
      for (double r : pending[t]) sum += r;
      const double z = sum / static_cast<double>(pending[t].size());
      const bool eligible = k > 0 && tags_seen == 1 && declared[t] && num_declared >= 2;
      if (!declared[t]) {
        declared[t] = true;
        landmark_order.push_back(t);
      }
      bool ambiguous = false;
      std::vector<int> others;
      if (eligible) {
        eligible_poses.push_back(k);
        const double u = selection_rng.Uniform();
        for (int l : landmark_order)
          if (l != t) others.push_back(l);
        for (int i = static_cast<int>(others.size()) - 1; i > 0; --i)
          std::swap(others[i], others[order_rng.UniformInt(i + 1)]);
        ambiguous = o.ambiguous_poses.empty() ? u < o.ambiguous_fraction : forced[k];
      }
      if (ambiguous) {
        ambiguous_poses_used.push_back(k);
        std::vector<Key> observed{lmk_key(t)};
        for (int l : others) observed.push_back(lmk_key(l));
        const double w = 1.0 / static_cast<double>(observed.size());
        factors.push_back(std::make_shared<DataAssociationFactor>(
            pose, observed, std::vector<double>(observed.size(), w),
            "SE2R2RangeGaussianLikelihoodFactor", std::vector<double>{z},
            std::vector<double>{o.range_sigma}));
      } else {
        factors.push_back(std::make_shared<RangeFactor>(RangeFactor::Kind::kSE2R2, pose, lmk_key(t),
                                                        z, o.range_sigma));
      }
      pending[t].clear();
    }
  };

  // X0 and its prior at the first GT row.
  pose_rows.push_back(0);
  {
    const double s[3] = {1e-4, 1e-5, 1e-6};
    const Eigen::Matrix3d prior_cov =
        Eigen::Vector3d(s[0] * s[0], s[1] * s[1], s[2] * s[2]).asDiagonal();
    factors.push_back(FactorPtr(SE2PriorFactor::Create("X0", raw.ground_truth[0].pose, prior_cov)));
  }
  Pose2 accumulated;
  int num_accumulated = 0;
  int rows_since_used = -1;  // -1: no row with ranges seen yet
  bool complete = false;
  for (int i = 0; i < static_cast<int>(raw.ground_truth.size()) && !complete; ++i) {
    if (i > 0) {
      const Plaza1RawData::Increment& inc = raw.odometry[i - 1];
      if (IsMoving(inc)) {
        accumulated = accumulated.Compose(Pose2(inc.distance, 0.0, inc.heading_change));
        ++num_accumulated;
      }
    }
    if (ranges_at[i].empty()) continue;
    bool use = false;
    if (rows_since_used < 0 || rows_since_used >= o.range_subsample - 1) {
      use = true;
      rows_since_used = 0;
    } else {
      ++rows_since_used;
    }
    if (!use) continue;
    if (num_accumulated > 0) {
      flush();
      if (static_cast<int>(pose_rows.size()) == o.num_poses) {
        complete = true;
        break;
      }
      const int k = static_cast<int>(pose_rows.size());
      pose_rows.push_back(i);
      factors.push_back(std::make_shared<SE2BetweenFactor>(
          PoseKey(k - 1), PoseKey(k),
          Eigen::Vector3d(accumulated.x(), accumulated.y(), accumulated.theta()),
          static_cast<double>(num_accumulated) * unit_cov));
      accumulated = Pose2();
      num_accumulated = 0;
    }
    for (int s : ranges_at[i]) {
      const SyncedRange& sr = synced[s];
      const double bias = slope * sr.true_distance + intercept;
      pending[sr.tag_row].push_back(raw.ranges[sr.index].range - bias);
    }
  }
  if (!complete) {
    flush();
    if (static_cast<int>(pose_rows.size()) < o.num_poses)
      throw InputError(raw.dir + ": the Plaza1 raw data give only " +
                       std::to_string(pose_rows.size()) +
                       " poses, fewer than num_poses = " + std::to_string(o.num_poses));
  }
  for (int k : o.ambiguous_poses)
    if (std::find(eligible_poses.begin(), eligible_poses.end(), k) == eligible_poses.end())
      throw std::invalid_argument("ambiguous_poses: X" + std::to_string(k) +
                                  " has no eligible range (it ranges several tags, or a tag "
                                  "first seen there)");

  Problem p;
  nlohmann::json times = nlohmann::json::array(), rows = nlohmann::json::array();
  for (int k = 0; k < static_cast<int>(pose_rows.size()); ++k) {
    const Key key = PoseKey(k);
    const Plaza1RawData::GroundTruth& g = raw.ground_truth[pose_rows[k]];
    p.graph.AddVariable(Variable{key, VariableKind::kPose, Space::kSE2});
    p.ground_truth.SetPose(key, g.pose);
    times.push_back(g.time);
    rows.push_back(pose_rows[k]);
  }
  for (int t : landmark_order) {
    p.graph.AddVariable(Variable{lmk_key(t), VariableKind::kLandmark, Space::kR2});
    p.ground_truth.SetPoint(lmk_key(t), raw.tags[t].position);
  }
  for (const FactorPtr& f : factors) p.graph.AddFactor(f);

  nlohmann::json meta = nlohmann::json::object();
  meta["generator"] = kPlaza1Kind;
  meta["parameters"] = o.ToJson();
  meta["parameters"]["raw_dir"] = raw.dir;
  meta["seed"] = seed;
  meta["schema_version"] = kProblemSchemaVersion;
  meta["range_calibration"] = {{"slope", calibration.slope},
                               {"intercept", calibration.intercept},
                               {"residual_std", calibration.residual_std},
                               {"num_synced", calibration.num_synced},
                               {"applied", o.calibrate_ranges}};
  meta["pose_times"] = times;
  meta["ground_truth_rows"] = rows;
  meta["ambiguous_observers"] = ambiguous_poses_used;
  p.metadata = std::move(meta);
  return p;
}

Problem GeneratePlaza1(const Plaza1Options& options, std::uint64_t seed) {
  options.Validate();
  return BuildPlaza1(ReadPlaza1Raw(options.raw_dir), options, seed);
}

namespace {

// The parameters of a Plaza1 problem (metadata and suite params).
template <typename O, typename V>
void Plaza1Params(O& o, V&& field) {
  field("num_poses", o.num_poses);
  field("ambiguous_fraction", o.ambiguous_fraction);
  field("ambiguous_poses", o.ambiguous_poses, "a list of pose indices");
  field("range_subsample", o.range_subsample);
  field("sync_tolerance_seconds", o.sync_tolerance_seconds);
  field("calibrate_ranges", o.calibrate_ranges);
  field("range_sigma", o.range_sigma);
}

}  // namespace

nlohmann::json Plaza1Options::ToJson() const {
  return internal::WriteParams(*this, [](auto& o, auto&& f) { Plaza1Params(o, f); });
}

Plaza1Options Plaza1Options::FromJson(const nlohmann::json& params, const std::string& where) {
  return internal::ParamsFromJson<Plaza1Options>(
      params, where, [](auto& o, auto&& f) { Plaza1Params(o, f); },
      [](JsonFields&, Plaza1Options&) {});
}

}  // namespace nsfg
