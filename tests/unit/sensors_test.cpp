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

namespace autogdm {
namespace {

// GADEN's MOX model against its own equations, worked out in closed form: the first reading is
// the clean-air ratio; while a concentration c is held every reading moves the ratio a fraction
// a = h / (tau + h) of the way to A c^B (tau the rise constant while the target is below the
// output, the decay constant after), so after n readings it is target + (start - target)(1 - a)^n.
TEST(Sensors, GadenMoxStepResponsesEqualGadensEquations) {
  struct Type {
    const char* name;
    double a, b, air, r0, rise, decay;  // GADEN's table (simulated_gas_sensor's header), ethanol
  };
  const Type types[] = {{"TGS2620", 62.32, -0.7155, 21, 3000, 2.96, 15.71},
                        {"TGS2600", 0.6796, -0.3196, 1, 50000, 4.8, 18.75},
                        {"TGS2611", 51.11, -0.3658, 8.8, 3740, 3.44, 6.35},
                        {"TGS2610", 106.1, -0.5008, 10.3, 3740, 3.44, 6.35},
                        {"TGS2612", 31.35, -0.09115, 19.5, 4500, 3.44, 6.35}};
  const double rate = 4, dt = 0.05, h = 1 / rate, c = 100;
  for (const Type& type : types) {
    for (const char* output : {"ratio", "ohm", "response"}) {
      GasSensorSpec spec;
      spec.model = "gaden-mox";
      spec.gaden_sensor = type.name;
      spec.gaden_output = output;
      spec.rate_hz = rate;
      GasSensor sensor(spec, 1);
      auto in = [&](double ratio) {
        if (std::string(output) == "ratio") return ratio;
        if (std::string(output) == "ohm") return ratio * double(float(type.r0));
        return double(float(type.air)) / ratio - 1;
      };
      const double air = double(float(type.air));
      const double target =
          std::min(air, double(float(type.a)) * std::pow(c, double(float(type.b))));
      const double up = h / (double(float(type.rise)) + h),
                   down = h / (double(float(type.decay)) + h);
      // 20 s at 100 ppm from t = 0, then 20 s of clean air; a reading every 0.25 s.
      int reading = 0;
      double at_switch = 0;
      for (int k = 0; k < 800; ++k) {
        double t = k * dt;
        bool gas = t < 20 - 1e-9;
        double value = sensor.step(gas ? c : 0, t, dt);
        if (k % 5 != 0) continue;  // held between readings
        double expected;
        if (gas) {
          expected = reading == 0 ? air : target + (air - target) * std::pow(1 - up, reading);
          at_switch = target + (air - target) * std::pow(1 - up, reading);
        } else {
          int m = reading - 80;  // readings since the gas went
          expected = air + (at_switch - air) * std::pow(1 - down, m + 1);
        }
        EXPECT_NEAR(value, in(expected), 1e-6 * std::max(1.0, std::abs(in(expected))))
            << type.name << " " << output << " reading " << reading << " t " << t;
        ++reading;
      }
    }
  }
  // Methane, hydrogen and the gases GADEN shares one curve for; a gas it lacks is refused.
  EXPECT_NEAR(gaden_mox_curve("TGS2620", "methane").a, 120.6, 1e-4);
  EXPECT_NEAR(gaden_mox_curve("TGS2611", "hydrogen").b, -0.3614, 1e-6);
  EXPECT_NEAR(gaden_mox_curve("TGS2610", "acetone").a, 63.91, 1e-4);
  EXPECT_TRUE(has(error_of([] { gaden_mox_curve("TGS2620", "ammonia"); }), "not 'ammonia'"));
  GasSensorSpec bad;
  bad.model = "gaden-mox";
  bad.gaden_sensor = "TGS9999";
  EXPECT_TRUE(has(error_of([&] { validate(bad); }), "--gaden-sensor must be TGS2620"));
  bad.gaden_sensor = "TGS2620";
  bad.gas = "ammonia";
  EXPECT_TRUE(has(error_of([&] { GasSensor s(bad, 1); }), "the environment's gas"));
}

// GADEN's PID: the concentration itself, or divided by the lamp's correction factor.
TEST(Sensors, GadenPidReadsTheConcentrationOrItsCorrectedValue) {
  GasSensorSpec spec;
  spec.model = "gaden-pid";
  GasSensor plain(spec, 1);
  EXPECT_DOUBLE_EQ(plain.step(0, 0, 0.1), 0);
  EXPECT_DOUBLE_EQ(plain.step(37.5, 0.1, 0.1), 37.5);  // no lag
  spec.gaden_pid_correction = true;
  GasSensor corrected(spec, 1);
  EXPECT_NEAR(corrected.step(104.7, 0, 0.1), 10, 1e-5);
  spec.gas = "methane";  // the lamp does not see it
  GasSensor blind(spec, 1);
  EXPECT_EQ(blind.step(500, 0, 0.1), 0);
  spec.gas = "ammonia";
  EXPECT_TRUE(has(error_of([&] { GasSensor s(spec, 1); }), "not 'ammonia'"));
}

}  // namespace
}  // namespace autogdm
