#include "gaussian.hpp"

namespace autogdm {
namespace {

// Marsaglia and Tsang's zigset for 128 layers of equal area v, the values scaled to 2^52.
ZigguratTables make_tables() {
  ZigguratTables t{};
  const double m = 0x1.0p52, v = 9.91256303526217e-3;
  double d = kZigguratR, previous = d;
  double q = v / std::exp(-0.5 * d * d);  // the base layer's width, tail included as area
  t.k[0] = uint64_t(d / q * m);
  t.k[1] = 0;
  t.w[0] = q / m;
  t.w[127] = d / m;
  t.f[0] = 1;
  t.f[127] = std::exp(-0.5 * d * d);
  for (int i = 126; i >= 1; --i) {
    d = std::sqrt(-2 * std::log(v / d + std::exp(-0.5 * d * d)));
    t.k[i + 1] = uint64_t(d / previous * m);
    previous = d;
    t.f[i] = std::exp(-0.5 * d * d);
    t.w[i] = d / m;
  }
  return t;
}

}  // namespace

const ZigguratTables kZigguratTables = make_tables();

}  // namespace autogdm
