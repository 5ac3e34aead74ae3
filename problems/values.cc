#include "problems/values.h"

#include <stdexcept>

#include "problems/core.h"

namespace nsfg {

int SpaceDimension(Space space) {
  switch (space) {
    case Space::kSE2:
      return 3;
    case Space::kR2:
      return 2;
    case Space::kR1:
      return 1;
    case Space::kBearing2D:
      return 1;
  }
  return 0;
}

bool IsCircular(Space space, int index) {
  return (space == Space::kSE2 && index == 2) || space == Space::kBearing2D;
}

const char* SpaceName(Space space) {
  switch (space) {
    case Space::kSE2:
      return "SE2";
    case Space::kR2:
      return "R2";
    case Space::kR1:
      return "R1";
    case Space::kBearing2D:
      return "Bearing2D";
  }
  return "?";
}

bool ParseSpace(const std::string& name, Space* space) {
  for (Space s : {Space::kSE2, Space::kR2, Space::kR1, Space::kBearing2D}) {
    if (name == SpaceName(s)) {
      *space = s;
      return true;
    }
  }
  return false;
}

const char* VariableKindName(VariableKind kind) {
  switch (kind) {
    case VariableKind::kPose:
      return "Pose";
    case VariableKind::kLandmark:
      return "Landmark";
    case VariableKind::kMeasurement:
      return "Measurement";
  }
  return "?";
}

bool ParseVariableKind(const std::string& name, VariableKind* kind) {
  for (VariableKind k :
       {VariableKind::kPose, VariableKind::kLandmark, VariableKind::kMeasurement}) {
    if (name == VariableKindName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

std::vector<std::string> CoordinateNames(Space space) {
  switch (space) {
    case Space::kSE2:
      return {"x", "y", "theta"};
    case Space::kR2:
      return {"x", "y"};
    case Space::kR1:
      return {"x"};
    case Space::kBearing2D:
      return {"theta"};
  }
  return {};
}

void Values::Set(const Key& key, const Eigen::VectorXd& value) {
  auto it = index_.find(key);
  if (it != index_.end()) {
    values_[it->second] = value;
    return;
  }
  index_.emplace(key, keys_.size());
  keys_.push_back(key);
  values_.push_back(value);
}

void Values::SetPose(const Key& key, const Pose2& pose) {
  Set(key, Eigen::Vector3d(pose.x(), pose.y(), pose.theta()));
}

void Values::SetPoint(const Key& key, const Point2& point) { Set(key, point); }

const Eigen::VectorXd& Values::At(const Key& key) const {
  auto it = index_.find(key);
  if (it == index_.end()) throw std::out_of_range("no value for variable " + key);
  return values_[it->second];
}

Pose2 Values::PoseAt(const Key& key) const {
  const Eigen::VectorXd& v = At(key);
  NSFG_CHECK(v.size() == 3) << "variable " << key << " is not a pose";
  return Pose2(v[0], v[1], v[2]);
}

Point2 Values::PointAt(const Key& key) const {
  const Eigen::VectorXd& v = At(key);
  NSFG_CHECK(v.size() >= 2) << "variable " << key << " is not a point";
  return Point2(v[0], v[1]);
}

Layout::Layout(std::vector<Variable> variables) : variables_(std::move(variables)) {
  for (int i = 0; i < num_variables(); ++i) {
    const Variable& v = variables_[i];
    NSFG_CHECK(index_.emplace(v.key, i).second) << "duplicate variable " << v.key;
    offsets_.push_back(dimension_);
    for (int j = 0; j < v.dimension(); ++j) circular_.push_back(IsCircular(v.space, j));
    dimension_ += v.dimension();
  }
}

int Layout::IndexOf(const Key& key) const {
  auto it = index_.find(key);
  return it == index_.end() ? -1 : it->second;
}

int Layout::OffsetOf(const Key& key) const {
  const int i = IndexOf(key);
  if (i < 0) throw std::out_of_range("variable " + key + " is not in the layout");
  return offsets_[i];
}

std::vector<std::string> Layout::ColumnNames() const {
  std::vector<std::string> names;
  for (const Variable& v : variables_)
    for (const std::string& c : CoordinateNames(v.space)) names.push_back(v.key + "." + c);
  return names;
}

Eigen::VectorXd Layout::Flatten(const Values& values) const {
  Eigen::VectorXd flat(dimension_);
  for (int i = 0; i < num_variables(); ++i) {
    const Eigen::VectorXd& v = values.At(variables_[i].key);
    NSFG_CHECK(v.size() == variables_[i].dimension())
        << "variable " << variables_[i].key << " has " << v.size() << " coordinates";
    flat.segment(offsets_[i], v.size()) = v;
  }
  return flat;
}

Values Layout::Unflatten(const Eigen::VectorXd& flat) const {
  NSFG_CHECK(flat.size() == dimension_) << "flat vector of size " << flat.size();
  Values values;
  for (int i = 0; i < num_variables(); ++i)
    values.Set(variables_[i].key, flat.segment(offsets_[i], variables_[i].dimension()));
  return values;
}

}  // namespace nsfg
