// What the problem generators (problems/generators.cc, linear_gaussian.cc,
// plaza1.cc) share: their parameter checks, which throw
// std::invalid_argument("<field> <what is wrong>") (the CLI and suites turn
// it into an error naming the field), and the random streams of
// problems/generators.h (one nsfg::Rng stream per kind of random choice).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

// Their own namespace: nsfg::internal has a RequirePositive of the factor
// classes (problems/factors/factor_class.h) that throws InputError.
namespace nsfg::generator_checks {

enum GeneratorStream : std::uint64_t {
  kGeometryStream = 0,
  kNoiseStream = 1,
  kExistenceStream = 2,
  kSelectionStream = 3,
  kOrderStream = 4,
};

[[noreturn]] inline void Invalid(const std::string& field, const std::string& message) {
  throw std::invalid_argument(field + " " + message);
}

// A double as the messages show it (6 significant digits).
inline std::string Str(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

inline void RequireAtLeast(int value, int lo, const char* field) {
  if (value < lo)
    Invalid(field, "must be at least " + std::to_string(lo) + ", got " + std::to_string(value));
}

inline void RequireAtMost(int value, int hi, const char* field) {
  if (value > hi)
    Invalid(field, "must be at most " + std::to_string(hi) + ", got " + std::to_string(value));
}

inline void RequirePositive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0.0))
    Invalid(field, "must be positive and finite, got " + Str(value));
}

inline void RequireProbability(double value, const char* field) {
  if (!(value >= 0.0 && value <= 1.0)) Invalid(field, "must be in [0, 1], got " + Str(value));
}

inline void RequireSigmas(const Eigen::Vector3d& sigmas, const char* field) {
  for (int i = 0; i < 3; ++i)
    if (!(std::isfinite(sigmas[i]) && sigmas[i] > 0.0))
      Invalid(field, "must be three positive finite standard deviations (x, y, theta), got " +
                         Str(sigmas[i]) + " at position " + std::to_string(i));
}

}  // namespace nsfg::generator_checks
