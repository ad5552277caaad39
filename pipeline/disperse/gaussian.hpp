#pragma once

#include <cmath>
#include <cstdint>

namespace autogdm {

// Standard normal draws by the ziggurat method (G. Marsaglia and W. W. Tsang, "The ziggurat method
// for generating random variables", J. Stat. Softw. 5(8), 2000), 128 layers. Each 64-bit draw
// gives the layer (its low 7 bits) and the value (its top 53 bits) from separate bits, the
// remedy J. A. Doornik ("An improved ziggurat method to generate normal random samples", 2005)
// gives for the correlation of the original. About 99 % of draws cost one table lookup and a
// multiply: no logarithm, square root or division as in the polar method.
struct ZigguratTables {
  uint64_t k[128];  // |value| below k[i]: inside layer i's rectangle, accepted at once
  double w[128];    // value to x
  double f[128];    // exp(-x_i^2 / 2) at each layer's edge
};
// Built once at load time (no guard to check per draw).
extern const ZigguratTables kZigguratTables;

constexpr double kZigguratR = 3.442619855899;  // where the tail starts

// `bits` returns uniformly distributed 64-bit values; called once for most draws.
template <class Bits>
double ziggurat_normal(Bits&& bits) {
  const ZigguratTables& t = kZigguratTables;
  auto open_uniform = [&] { return (double(bits() >> 11) + 0.5) * 0x1.0p-53; };  // in (0, 1)
  for (;;) {
    uint64_t u = bits();
    int layer = int(u & 127);
    int64_t value = int64_t(u) >> 11;  // in [-2^52, 2^52)
    uint64_t magnitude = value < 0 ? uint64_t(-value) : uint64_t(value);
    double x = double(value) * t.w[layer];
    if (magnitude < t.k[layer]) return x;
    if (layer == 0) {
      // The tail beyond R (Marsaglia 1964): x = R + a with a exponential, accepted with the
      // Gaussian's ratio to it.
      double a, b;
      do {
        a = -std::log(open_uniform()) / kZigguratR;
        b = -std::log(open_uniform());
      } while (b + b < a * a);
      return value > 0 ? kZigguratR + a : -kZigguratR - a;
    }
    // The wedge between the rectangle and the curve.
    if (t.f[layer] + open_uniform() * (t.f[layer - 1] - t.f[layer]) < std::exp(-0.5 * x * x))
      return x;
  }
}

}  // namespace autogdm
