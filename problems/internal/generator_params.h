// One list of a generator's parameters serves both directions: the problem
// metadata ("parameters", Options::ToJson) and the suites' "params"
// (Options::FromJson). A generator writes its list once,
//
//   template <typename O, typename V> void Params(O& o, V&& field) {
//     field("num_poses", o.num_poses);
//     field("prior_sigmas", o.prior_sigmas);
//   }
//
// and calls WriteParams(o, list) / ParamsFromJson<Options>(json, where, list,
// extra), `list` a generic lambda calling it. Supported field types: int,
// double, bool, std::string, Eigen::Vector3d ([x, y, theta]) and
// std::vector<int>.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/json_fields.h"

namespace nsfg::internal {

// Writes every field into a JSON object.
struct ParamsWriter {
  nlohmann::json* out;
  template <typename T>
  void operator()(const char* key, const T& value, const char* = nullptr) const {
    (*out)[key] = value;
  }
  void operator()(const char* key, const Eigen::Vector3d& v, const char* = nullptr) const {
    (*out)[key] = nlohmann::json::array({v[0], v[1], v[2]});
  }
};

// Reads every field that is present (JsonFields: wrong types throw
// InputError naming the field; absent fields keep their defaults).
struct ParamsReader {
  JsonFields* fields;
  void operator()(const char* key, int& v, const char* = nullptr) const { fields->Int(key, &v); }
  void operator()(const char* key, double& v, const char* = nullptr) const {
    fields->Double(key, &v);
  }
  void operator()(const char* key, bool& v, const char* = nullptr) const { fields->Bool(key, &v); }
  void operator()(const char* key, std::string& v, const char* = nullptr) const {
    fields->String(key, &v);
  }
  void operator()(const char* key, Eigen::Vector3d& v, const char* = nullptr) const {
    fields->Vec3(key, &v);
  }
  // `what` names the expected value in messages ("a list of pose indices").
  void operator()(const char* key, std::vector<int>& v, const char* what = nullptr) const {
    fields->Ints(key, what ? what : "a list of integers", &v);
  }
};

template <typename Options, typename List>
nlohmann::json WriteParams(const Options& options, List list) {
  nlohmann::json out = nlohmann::json::object();
  list(options, ParamsWriter{&out});
  return out;
}

// Options from a suite's params: the fields of `list`, then `extra(fields,
// options)` for the fields with a shape of their own (a no-op lambda when
// there are none); unknown keys throw InputError naming `where`.<key>. The
// caller checks enumerated strings read by `extra` afterwards, so an
// unknown key is reported first.
template <typename Options, typename List, typename Extra>
Options ParamsFromJson(const nlohmann::json& params, const std::string& where, List list,
                       Extra extra) {
  JsonFields fields(params, where);
  Options options;
  list(options, ParamsReader{&fields});
  extra(fields, options);
  fields.Done();
  return options;
}

}  // namespace nsfg::internal
