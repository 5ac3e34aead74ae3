// Variables, keyed values and the flat layout samplers work in.
//
// A variable has a name (its key, e.g. "X0", "L1"), a kind (pose, landmark,
// measurement: docs/FORMATS.md §2.2) and a space (SE2 = x, y, theta; R2 = x, y;
// R1; Bearing2D = one circular coordinate). `Values` maps keys to coordinate
// vectors (GTSAM's Values). A `Layout` fixes an order of variables and their
// offsets into one flat Eigen::VectorXd, which is what samplers see: the
// per-variable coordinate order is always x, y[, theta].
#pragma once

#include <Eigen/Core>
#include <string>
#include <unordered_map>
#include <vector>

#include "problems/pose2.h"

namespace nsfg {

using Key = std::string;

enum class Space { kSE2, kR2, kR1, kBearing2D };
enum class VariableKind { kPose, kLandmark, kMeasurement };

// Number of coordinates of a space: SE2 3, R2 2, R1 1, Bearing2D 1.
int SpaceDimension(Space space);
// Whether coordinate `index` of the space is an angle (wraps at +-pi).
bool IsCircular(Space space, int index);
// Name as in .fg files ("SE2", "R2", "R1", "Bearing2D") and back; the parser
// returns false for an unknown name.
const char* SpaceName(Space space);
bool ParseSpace(const std::string& name, Space* space);
const char* VariableKindName(VariableKind kind);  // "Pose", "Landmark", ...
bool ParseVariableKind(const std::string& name, VariableKind* kind);
// Coordinate suffixes used for sample columns: {"x", "y", "theta"} etc.
std::vector<std::string> CoordinateNames(Space space);

struct Variable {
  Key key;
  VariableKind kind = VariableKind::kPose;
  Space space = Space::kSE2;
  int dimension() const { return SpaceDimension(space); }
};

// Keyed coordinate vectors, insertion-ordered.
class Values {
 public:
  // Inserts or overwrites.
  void Set(const Key& key, const Eigen::VectorXd& value);
  void SetPose(const Key& key, const Pose2& pose);
  void SetPoint(const Key& key, const Point2& point);

  bool Has(const Key& key) const { return index_.count(key) > 0; }
  // Throws std::out_of_range naming the key if absent.
  const Eigen::VectorXd& At(const Key& key) const;
  Pose2 PoseAt(const Key& key) const;    // needs 3 coordinates
  Point2 PointAt(const Key& key) const;  // first 2 coordinates

  const std::vector<Key>& keys() const { return keys_; }
  std::size_t size() const { return keys_.size(); }

 private:
  std::vector<Key> keys_;
  std::vector<Eigen::VectorXd> values_;
  std::unordered_map<Key, std::size_t> index_;
};

// An ordered set of variables and their offsets into a flat vector.
class Layout {
 public:
  Layout() = default;
  explicit Layout(std::vector<Variable> variables);

  const std::vector<Variable>& variables() const { return variables_; }
  int dimension() const { return dimension_; }
  int num_variables() const { return static_cast<int>(variables_.size()); }
  bool Has(const Key& key) const { return index_.count(key) > 0; }
  // Index of a variable in the layout, or -1.
  int IndexOf(const Key& key) const;
  // Offset of the variable's first coordinate; throws if the key is absent.
  int OffsetOf(const Key& key) const;
  int Offset(int variable_index) const { return offsets_[variable_index]; }
  // Whether flat coordinate `i` is an angle.
  bool IsCircularCoordinate(int i) const { return circular_[i]; }
  // Column names, "X0.x X0.y X0.theta L0.x L0.y".
  std::vector<std::string> ColumnNames() const;

  Eigen::VectorXd Flatten(const Values& values) const;  // throws if a key is missing
  Values Unflatten(const Eigen::VectorXd& flat) const;

 private:
  std::vector<Variable> variables_;
  std::vector<int> offsets_;
  std::vector<bool> circular_;
  std::unordered_map<Key, int> index_;
  int dimension_ = 0;
};

}  // namespace nsfg
