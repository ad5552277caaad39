// The sensor models against their analytic responses and noise statistics.
#include "sim/sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "autogdm/formats/error.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

// Time for the felt concentration to cover 1 - 1/e of a step, by linear interpolation between
// control steps.
double time_constant_of_step(GasSensor& sensor, double from, double to, double dt, double t0) {
  double target = from + (to - from) * (1 - std::exp(-1.0));
  double previous = sensor.felt(), t = t0;
  for (int n = 0; n < 100000; ++n, t += dt) {
    sensor.step(to, t, dt);
    double now = sensor.felt();
    if ((to > from && now >= target) || (to < from && now <= target))
      return t - t0 + dt * (target - previous) / (now - previous);
    previous = now;
  }
  return -1;
}

// Mean and standard deviation of `count` draws of f(n).
std::pair<double, double> moments(int count, const std::function<double(int)>& f) {
  double sum = 0, sum2 = 0;
  for (int n = 0; n < count; ++n) {
    double v = f(n);
    sum += v;
    sum2 += v * v;
  }
  double mean = sum / count;
  return {mean, std::sqrt(sum2 / count - mean * mean)};
}

}  // namespace

TEST(Sensors, MoxRiseAndDecayFollowTheirTimeConstants) {
  GasSensorSpec spec;
  spec.model = "mox";
  spec.mox_noise = 0;
  for (double dt : {0.1, 0.01}) {
    GasSensor sensor(spec, 1);
    double rise = time_constant_of_step(sensor, 0, 50, dt, 0);
    EXPECT_NEAR(rise, spec.rise_s, 0.01 * spec.rise_s) << "dt " << dt;
    for (int n = 0; n < int(200 / dt); ++n) sensor.step(50, 100 + n * dt, dt);  // settle
    EXPECT_NEAR(sensor.felt(), 50, 1e-6);
    double decay = time_constant_of_step(sensor, 50, 0, dt, 400);
    EXPECT_NEAR(decay, spec.decay_s, 0.01 * spec.decay_s) << "dt " << dt;
  }
}

TEST(Sensors, MoxReadingIsTheSensitivityCurveRelativeToCleanAir) {
  GasSensorSpec spec;
  spec.model = "mox";
  spec.mox_noise = 0;
  GasSensor sensor(spec, 1);
  EXPECT_DOUBLE_EQ(sensor.step(0, 0, 0.1), 0.0);  // clean air reads 0
  for (double c : {1.0, 10.0, 100.0}) {
    double expected =
        spec.mox_air / std::min(spec.mox_air, spec.mox_a * std::pow(c, spec.mox_b)) - 1;
    EXPECT_NEAR(sensor.settled_reading(c), expected, 1e-12);
  }
  // Below the curve's crossing with the clean-air ratio (about 0.3 ppm for the TGS2620) it reads 0.
  EXPECT_EQ(sensor.settled_reading(0.1), 0.0);
  EXPECT_GT(sensor.settled_reading(100), sensor.settled_reading(10));  // higher for more gas
}

TEST(Sensors, PidIsFastWithOffsetAndNoiseOfTheirSize) {
  GasSensorSpec spec;
  spec.model = "pid";
  spec.pid_noise_ppm = 0;
  GasSensor fast(spec, 1);
  EXPECT_NEAR(time_constant_of_step(fast, 0, 20, 0.01, 0), spec.pid_tau_s, 0.01 * spec.pid_tau_s);
  spec.pid_noise_ppm = 0.5;
  spec.pid_offset_ppm = 2;
  GasSensor noisy(spec, 7);
  for (int n = 0; n < 500; ++n) noisy.step(10, n * 0.1, 0.1);  // settle
  const int count = 40000;
  auto [mean, sd] = moments(count, [&](int n) { return noisy.step(10, 50 + n * 0.1, 0.1); });
  EXPECT_NEAR(mean, 12, 5 * 0.5 / std::sqrt(count));
  EXPECT_NEAR(sd, 0.5, 0.02 * 0.5);
}

TEST(Sensors, MoxNoiseIsRelativeOnTheResistanceRatio) {
  GasSensorSpec spec;
  spec.model = "mox";
  spec.mox_noise = 0.02;
  GasSensor sensor(spec, 3);
  for (int n = 0; n < 3000; ++n) sensor.step(20, n * 0.1, 0.1);
  double ratio = spec.mox_a * std::pow(20.0, spec.mox_b);
  const int count = 40000;
  // reading = air / (ratio (1 + e)) - 1, so ratio (1 + e) = air / (reading + 1)
  auto [mean, sd] = moments(count, [&](int n) {
    return spec.mox_air / (sensor.step(20, 300 + n * 0.1, 0.1) + 1) / ratio - 1;
  });
  EXPECT_NEAR(mean, 0, 5 * 0.02 / std::sqrt(count));
  EXPECT_NEAR(sd, 0.02, 0.02 * 0.02);
}

TEST(Sensors, ReadingsAreHeldBetweenSamplesAndSeeded) {
  GasSensorSpec spec;
  spec.model = "pid";
  spec.rate_hz = 4;
  GasSensor a(spec, 11), b(spec, 11), c(spec, 12);
  std::vector<double> ra, rb, rc;
  for (int n = 0; n < 40; ++n) {
    ra.push_back(a.step(5, n * 0.05, 0.05));
    rb.push_back(b.step(5, n * 0.05, 0.05));
    rc.push_back(c.step(5, n * 0.05, 0.05));
  }
  EXPECT_EQ(ra, rb);  // the same seed, the same readings
  EXPECT_NE(ra, rc);
  int changes = 0;
  for (size_t n = 1; n < ra.size(); ++n) changes += ra[n] != ra[n - 1];
  EXPECT_EQ(changes, 7);  // 2 s at 4 Hz: 8 readings, 7 changes
}

TEST(Sensors, AnemometerNoiseAndStallSpeed) {
  AnemometerSpec spec;
  Rng rng(5);
  EXPECT_EQ(anemometer_reading(spec, {0.3, -0.2}, rng).x, 0.3);  // ideal: as sampled
  spec.threshold = 0.2;
  Vec2 calm = anemometer_reading(spec, {0.1, 0.1}, rng);
  EXPECT_EQ(calm.x, 0.0);
  EXPECT_EQ(calm.y, 0.0);
  EXPECT_EQ(anemometer_reading(spec, {0.3, 0}, rng).x, 0.3);
  spec.threshold = 0;
  spec.noise = 0.1;
  double sum = 0, sum2 = 0;
  const int count = 40000;
  for (int n = 0; n < count; ++n) {
    double x = anemometer_reading(spec, {1, 0}, rng).x - 1;
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / count, 0, 5 * 0.1 / std::sqrt(count));
  EXPECT_NEAR(std::sqrt(sum2 / count), 0.1, 0.002);
}

TEST(Sensors, NonsenseParametersAreRefusedByName) {
  GasSensorSpec spec;
  spec.model = "nose";
  EXPECT_TRUE(
      has(error_of([&] { validate(spec); }), "--gas-sensor must be one of ideal, mox, pid"));
  spec.model = "mox";
  spec.rise_s = 0;
  EXPECT_TRUE(has(error_of([&] { validate(spec); }), "--mox-rise-s"));
  spec.rise_s = 3;
  spec.mox_b = 0.5;
  EXPECT_TRUE(has(error_of([&] { validate(spec); }), "--mox-b must be negative"));
  spec.mox_b = -0.7;
  spec.rate_hz = -1;
  EXPECT_TRUE(has(error_of([&] { validate(spec); }), "--sensor-rate"));
  AnemometerSpec wind;
  wind.noise = -1;
  EXPECT_TRUE(has(error_of([&] { validate(wind); }), "--anemometer-noise"));
}

}  // namespace autogdm
