#include "solvers/internal/ziggurat.h"

#include <cmath>
#include <cstdint>

namespace nsfg::internal {
namespace {

constexpr int kLayers = 256;

// x[0] = V / f(R) (width of the base strip, which includes the tail),
// x[1] = R, f(x[i+1]) = V / x[i] + f(x[i]) (every layer has area V),
// x[256] = 0; fx[i] = f(x[i]).
struct Tables {
  double x[kLayers + 1];
  double fx[kLayers + 1];
};

template <typename F, typename FInv>
Tables BuildTables(double r, double v, F f, FInv f_inv) {
  Tables t;
  t.x[0] = v / f(r);
  t.x[1] = r;
  for (int i = 1; i < kLayers - 1; ++i) {
    const double y = v / t.x[i] + f(t.x[i]);
    t.x[i + 1] = y < 1.0 ? f_inv(y) : 0.0;
  }
  t.x[kLayers] = 0.0;
  for (int i = 0; i <= kLayers; ++i) t.fx[i] = f(t.x[i]);
  return t;
}

// Marsaglia & Tsang (2000), 256 layers.
const Tables& NormalTables() {
  static const Tables t = BuildTables(
      3.6541528853610088, 4.92867323399e-3, [](double x) { return std::exp(-0.5 * x * x); },
      [](double y) { return std::sqrt(-2.0 * std::log(y)); });
  return t;
}

const Tables& ExponentialTables() {
  static const Tables t = BuildTables(
      7.69711747013104972, 3.9496598225815571993e-3, [](double x) { return std::exp(-x); },
      [](double y) { return -std::log(y); });
  return t;
}

// The top 53 bits as a double in [0, 1); the low 8 bits pick the layer, so
// the two are independent (Doornik 2005).
inline double TopBitsUniform(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

}  // namespace

double ZigguratNormal(Rng* rng) {
  const Tables& t = NormalTables();
  const double r = t.x[1];
  for (;;) {
    const std::uint64_t bits = (*rng)();
    const int i = static_cast<int>(bits & (kLayers - 1));
    const double u = 2.0 * TopBitsUniform(bits) - 1.0;  // [-1, 1)
    const double x = u * t.x[i];
    if (std::abs(x) < t.x[i + 1]) return x;
    if (i == 0) {
      // Tail beyond R (Marsaglia 1964).
      double xx, yy;
      do {
        xx = -std::log(rng->UniformOpen()) / r;
        yy = -std::log(rng->UniformOpen());
      } while (yy + yy < xx * xx);
      return u > 0.0 ? r + xx : -(r + xx);
    }
    // Wedge: y uniform between the layer's lower and upper heights.
    const double y = t.fx[i] + rng->Uniform() * (t.fx[i + 1] - t.fx[i]);
    if (y < std::exp(-0.5 * x * x)) return x;
  }
}

double ZigguratExponential(Rng* rng) {
  const Tables& t = ExponentialTables();
  const double r = t.x[1];
  for (;;) {
    const std::uint64_t bits = (*rng)();
    const int i = static_cast<int>(bits & (kLayers - 1));
    const double x = TopBitsUniform(bits) * t.x[i];
    if (x < t.x[i + 1]) return x;
    // Tail: memoryless, R + Exp(1).
    if (i == 0) return r - std::log(rng->UniformOpen());
    const double y = t.fx[i] + rng->Uniform() * (t.fx[i + 1] - t.fx[i]);
    if (y < std::exp(-x)) return x;
  }
}

double GammaVariate(double shape, Rng* rng) {
  const double d = shape - 1.0 / 3.0;
  const double c = 1.0 / std::sqrt(9.0 * d);
  for (;;) {
    const double x = ZigguratNormal(rng);
    const double t = 1.0 + c * x;
    if (t <= 0.0) continue;
    const double v = t * t * t;
    const double u = rng->UniformOpen();
    // Squeeze, then the exact test.
    if (u < 1.0 - 0.0331 * (x * x) * (x * x)) return d * v;
    if (std::log(u) < 0.5 * x * x + d * (1.0 - v + std::log(v))) return d * v;
  }
}

}  // namespace nsfg::internal
