#include "problems/json_fields.h"

#include <algorithm>

namespace nsfg {
using nlohmann::json;

std::string ShortJson(const json& j) {
  std::string s = j.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

JsonFields::JsonFields(const json& j, std::string where) : j_(j), where_(std::move(where)) {
  if (!j_.is_object()) throw InputError(where_ + ": expected an object, got " + ShortJson(j_));
}

const json& JsonFields::Raw(const std::string& key) {
  used_.insert(key);
  return j_[key];
}

void JsonFields::Int(const std::string& key, int* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_number_integer()) Fail(key, "an integer", v);
  *out = v.get<int>();
}

void JsonFields::Int64(const std::string& key, std::int64_t* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_number_integer()) Fail(key, "an integer", v);
  *out = v.get<std::int64_t>();
}

void JsonFields::U64(const std::string& key, std::uint64_t* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
    Fail(key, "a non-negative integer", v);
  *out = v.get<std::uint64_t>();
}

void JsonFields::Double(const std::string& key, double* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_number()) Fail(key, "a number", v);
  *out = v.get<double>();
}

void JsonFields::Bool(const std::string& key, bool* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_boolean()) Fail(key, "true or false", v);
  *out = v.get<bool>();
}

void JsonFields::String(const std::string& key, std::string* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_string()) Fail(key, "a string", v);
  *out = v.get<std::string>();
}

void JsonFields::Numbers(const std::string& key, std::size_t count, const std::string& what,
                         std::vector<double>* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_array() || v.size() != count ||
      !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); }))
    Fail(key, what, v);
  out->clear();
  for (const json& x : v) out->push_back(x.get<double>());
}

void JsonFields::Vec3(const std::string& key, Eigen::Vector3d* out) {
  std::vector<double> v;
  Numbers(key, 3, "3 numbers [x, y, theta]", &v);
  if (!v.empty()) *out = Eigen::Vector3d(v[0], v[1], v[2]);
}

void JsonFields::Ints(const std::string& key, const std::string& what, std::vector<int>* out) {
  used_.insert(key);
  if (!Has(key)) return;
  const json& v = j_[key];
  if (!v.is_array() ||
      !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number_integer(); }))
    Fail(key, what, v);
  *out = v.get<std::vector<int>>();
}

void JsonFields::Fail(const std::string& key, const std::string& expected, const json& got) const {
  throw InputError(Where(key) + ": expected " + expected + ", got " + ShortJson(got));
}

void JsonFields::Done() const {
  for (const auto& [k, v] : j_.items())
    if (!used_.count(k)) throw InputError(Where(k) + ": unknown field");
}

}  // namespace nsfg
