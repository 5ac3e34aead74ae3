// Typed reading of one JSON object's fields for the JSON inputs (suites,
// solver options, generator parameters), so that every reader words its
// errors the same way and rejects unknown keys:
//
//   JsonFields f(j, "suite.json.problems[0].generator.params");
//   f.Int("num_poses", &o.num_poses);        // absent or null: unchanged
//   f.Vec3("prior_sigmas", &o.prior_sigmas);
//   f.Done();                                // throws for any key not read
//
// Every failure throws InputError "<where>.<key>: expected <what>, got
// <json, shortened>" or "<where>.<key>: unknown field".
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "problems/core.h"

namespace nsfg {

// A JSON value for messages: its compact dump, cut to 60 characters.
std::string ShortJson(const nlohmann::json& j);

class JsonFields {
 public:
  // Throws InputError unless `j` is an object.
  JsonFields(const nlohmann::json& j, std::string where);

  // True when `key` is present and not null.
  bool Has(const std::string& key) const { return j_.contains(key) && !j_[key].is_null(); }
  // "<where>.<key>", for messages.
  std::string Where(const std::string& key) const { return where_ + "." + key; }
  // The raw value (marks the key as read).
  const nlohmann::json& Raw(const std::string& key);

  // Each reads `key` into *out when present and not null; otherwise leaves
  // *out unchanged. A value of the wrong type throws InputError.
  void Int(const std::string& key, int* out);
  void Int64(const std::string& key, std::int64_t* out);
  void U64(const std::string& key, std::uint64_t* out);
  void Double(const std::string& key, double* out);
  void Bool(const std::string& key, bool* out);
  void String(const std::string& key, std::string* out);
  void Vec3(const std::string& key, Eigen::Vector3d* out);  // [x, y, theta]
  void Numbers(const std::string& key, std::size_t count, const std::string& what,
               std::vector<double>* out);  // exactly `count` numbers
  void Ints(const std::string& key, const std::string& what, std::vector<int>* out);

  [[noreturn]] void Fail(const std::string& key, const std::string& expected,
                         const nlohmann::json& got) const;
  // Throws InputError naming the first key that was never read.
  void Done() const;

 private:
  const nlohmann::json j_;  // a copy: callers may pass temporaries
  std::string where_;
  std::set<std::string> used_;
};

}  // namespace nsfg
