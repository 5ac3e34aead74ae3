#include "problems/factors/factor_class.h"

#include <cmath>
#include <string>

#include "problems/factors/bearing.h"
#include "problems/factors/between.h"
#include "problems/factors/mixtures.h"
#include "problems/factors/point_observation.h"
#include "problems/factors/priors.h"
#include "problems/factors/range.h"
#include "problems/factors/sensor_network.h"
#include "problems/internal/format.h"

namespace nsfg {

const std::vector<FactorClass>& FactorClasses() {
  static const std::vector<FactorClass> table = [] {
    std::vector<FactorClass> all;
    // One line per class header: its FgClasses() entries.
    for (const std::vector<FactorClass>& family : {
             SE2PriorFactor::FgClasses(),
             SE2BetweenFactor::FgClasses(),
             RangeFactor::FgClasses(),
             R2BetweenFactor::FgClasses(),
             R2PriorFactor::FgClasses(),
             SensorRangeFactor::FgClasses(),
             SE2BearingFactor::FgClasses(),
             R2RangePriorFactor::FgClasses(),
             SE2PointObservationFactor::FgClasses(),
             DataAssociationFactor::FgClasses(),
             NullHypothesisFactor::FgClasses(),
         })
      all.insert(all.end(), family.begin(), family.end());
    for (std::size_t i = 0; i < all.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        NSFG_CHECK(std::string(all[i].name) != all[j].name)
            << "factor class " << all[i].name << " is listed twice";
    return all;
  }();
  return table;
}

const FactorClass* FindFactorClass(const std::string& name) {
  for (const FactorClass& c : FactorClasses())
    if (name == c.name) return &c;
  return nullptr;
}

std::unique_ptr<Factor> MakeBinaryFactor(const std::string& type_name, const Key& key1,
                                         const Key& key2, const std::vector<double>& z,
                                         const std::vector<double>& sigma) {
  const FactorClass* c = FindFactorClass(type_name);
  if (c == nullptr || c->make_component == nullptr)
    throw InputError("unknown Binary factor class \"" + type_name + "\"");
  return c->make_component(key1, key2, z, sigma);
}

namespace internal {

void RequirePositive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0.0))
    throw InputError(std::string(field) + " must be positive and finite, got " +
                     FormatDouble(value));
}

void RequireFinite(double value, const char* field) {
  if (!std::isfinite(value))
    throw InputError(std::string(field) + " must be finite, got " + FormatDouble(value));
}

void CheckComponentFields(const std::string& type_name, const std::vector<double>& z,
                          const std::vector<double>& sigma, std::size_t nz, const char* what) {
  if (z.size() != nz)
    throw InputError("Observation of " + type_name + " needs " + std::to_string(nz) +
                     " number(s), got " + std::to_string(z.size()));
  if (sigma.size() != 1 && sigma.size() != nz * nz)
    throw InputError(std::string("Sigma of ") + type_name + " needs 1 or " +
                     std::to_string(nz * nz) + " numbers (" + what + "), got " +
                     std::to_string(sigma.size()));
}

}  // namespace internal

}  // namespace nsfg
