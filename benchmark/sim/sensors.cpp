#include "sim/sensors.hpp"

#include <algorithm>
#include <cmath>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {

double standard_normal(Rng& rng) {
  double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

namespace {
// GADEN's table (simulated_gas_sensor's header): per Figaro type its R0, clean-air ratio and time
// constants (the same for every gas), and A, B for ethanol, methane, hydrogen and, for every other
// gas it lists (propanol, chlorine, fluorine, acetone; "to review" there), one shared curve.
struct GadenMoxType {
  const char* name;
  double r0_ohm, air, rise_s, decay_s;
  double curves[4][2];  // ethanol, methane, hydrogen, the others
};
constexpr GadenMoxType kGadenMox[] = {
    {"TGS2620",
     3000,
     21,
     2.96,
     15.71,
     {{62.32, -0.7155}, {120.6, -0.4877}, {24.45, -0.5546}, {120.6, -0.4877}}},
    {"TGS2600",
     50000,
     1,
     4.8,
     18.75,
     {{0.6796, -0.3196}, {1.018, -0.07284}, {0.6821, -0.3532}, {1.018, -0.07284}}},
    {"TGS2611",
     3740,
     8.8,
     3.44,
     6.35,
     {{51.11, -0.3658}, {38.46, -0.4289}, {41.3, -0.3614}, {38.46, -0.4289}}},
    {"TGS2610",
     3740,
     10.3,
     3.44,
     6.35,
     {{106.1, -0.5008}, {63.91, -0.5372}, {66.78, -0.4888}, {63.91, -0.5372}}},
    {"TGS2612",
     4500,
     19.5,
     3.44,
     6.35,
     {{31.35, -0.09115}, {146.2, -0.5916}, {19.5, 0.0}, {146.2, -0.5916}}},
};
}  // namespace

GadenMoxCurve gaden_mox_curve(const std::string& sensor, const std::string& gas) {
  for (const GadenMoxType& t : kGadenMox) {
    if (sensor != t.name) continue;
    int row = -1;
    if (gas == "ethanol") row = 0;
    if (gas == "methane") row = 1;
    if (gas == "hydrogen") row = 2;
    if (gas == "propanol" || gas == "chlorine" || gas == "fluorine" || gas == "acetone") row = 3;
    if (row < 0)
      throw Error(
          "--gas-sensor gaden-mox: GADEN characterises its MOX sensors for ethanol, "
          "methane, hydrogen, propanol, chlorine, fluorine and acetone, not '" +
          gas + "' (the environment's gas)");
    // GADEN keeps its table in float: the same values here, so the responses equal its own.
    return {
        double(float(t.curves[row][0])), double(float(t.curves[row][1])), double(float(t.air)),
        double(float(t.r0_ohm)),         double(float(t.rise_s)),         double(float(t.decay_s))};
  }
  throw Error("--gaden-sensor must be TGS2620, TGS2600, TGS2611, TGS2610 or TGS2612, not '" +
              sensor + "'");
}

double gaden_pid_factor(const std::string& gas) {
  const std::pair<const char*, double> factors[] = {
      {"ethanol", 10.47}, {"methane", 0},  {"hydrogen", 0}, {"propanol", 2.7},
      {"chlorine", 1.0},  {"fluorine", 0}, {"acetone", 1.4}};
  for (const auto& [name, factor] : factors)
    if (gas == name) return double(float(factor));
  throw Error(
      "--gaden-pid-correction: GADEN has PID correction factors for ethanol, methane, "
      "hydrogen, propanol, chlorine, fluorine and acetone, not '" +
      gas + "' (the environment's gas)");
}

void validate(const GasSensorSpec& s) {
  if (s.model != "ideal" && s.model != "mox" && s.model != "pid" && s.model != "gaden-mox" &&
      s.model != "gaden-pid")
    throw Error("--gas-sensor must be one of ideal, mox, pid, gaden-mox, gaden-pid, not '" +
                s.model + "'");
  if (s.gaden_output != "response" && s.gaden_output != "ratio" && s.gaden_output != "ohm")
    throw Error("--gaden-output must be response, ratio or ohm, not '" + s.gaden_output + "'");
  gaden_mox_curve(s.gaden_sensor, "ethanol");  // names a bad --gaden-sensor
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v))
      throw Error(std::string(name) + " must be a positive number, not " + format_number(v));
  };
  auto not_negative = [](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v))
      throw Error(std::string(name) + " must be zero or more, not " + format_number(v));
  };
  not_negative(s.rate_hz, "--sensor-rate");
  positive(s.rise_s, "--mox-rise-s");
  positive(s.decay_s, "--mox-decay-s");
  positive(s.mox_a, "--mox-a");
  if (!(s.mox_b < 0) || !std::isfinite(s.mox_b))
    throw Error("--mox-b must be negative (Rs/R0 falls with gas), not " + format_number(s.mox_b));
  positive(s.mox_air, "--mox-air");
  not_negative(s.mox_noise, "--mox-noise");
  if (s.mox_noise > 0.5) throw Error("--mox-noise must be at most 0.5 (relative)");
  positive(s.pid_tau_s, "--pid-tau-s");
  if (!std::isfinite(s.pid_offset_ppm)) throw Error("--pid-offset must be a finite number");
  not_negative(s.pid_noise_ppm, "--pid-noise");
}

void validate(const AnemometerSpec& s) {
  if (!(s.noise >= 0) || !std::isfinite(s.noise))
    throw Error("--anemometer-noise must be zero or more m/s, not " + format_number(s.noise));
  if (!(s.threshold >= 0) || !std::isfinite(s.threshold))
    throw Error("--anemometer-threshold must be zero or more m/s, not " +
                format_number(s.threshold));
}

GasSensor::GasSensor(const GasSensorSpec& spec, uint64_t seed) : spec_(spec), rng_(seed) {
  if (spec_.model == "gaden-mox") {
    curve_ = gaden_mox_curve(spec_.gaden_sensor, spec_.gas);
    ratio_ = curve_.air;
  }
  if (spec_.model == "gaden-pid" && spec_.gaden_pid_correction)
    pid_factor_ = gaden_pid_factor(spec_.gas);
}

// One GADEN MOX reading at time t of concentration c: the settled ratio, then the low-pass over
// the time since the last reading (the first reading is the clean-air ratio, as GADEN's).
double GasSensor::gaden_mox_sample(double c, double t, double dt) {
  if (!started_) {
    ratio_ = curve_.air;
  } else {
    double h = t - last_sample_t_;
    if (!(h > 0)) h = dt;
    double target = c > 0 ? std::min(curve_.air, curve_.a * std::pow(c, curve_.b)) : curve_.air;
    // (GADEN sums the drops below the clean-air ratio over the gases present; one gas here.)
    if (target <= 0) target = 0.01;
    double tau = target < ratio_ ? curve_.rise_s : curve_.decay_s;
    double alpha = h / (tau + h);
    ratio_ = alpha * target + (1 - alpha) * ratio_;
  }
  last_sample_t_ = t;
  if (spec_.gaden_output == "ratio") return ratio_;
  if (spec_.gaden_output == "ohm") return ratio_ * curve_.r0_ohm;
  return curve_.air / ratio_ - 1;
}

double GasSensor::settled_reading(double y) const {
  if (spec_.model == "pid") return y + spec_.pid_offset_ppm;
  if (spec_.model == "gaden-pid") {
    return pid_factor_ != 0 ? y / pid_factor_ : 0;
  }
  if (spec_.model == "gaden-mox") {
    double ratio = y > 0 ? std::min(curve_.air, curve_.a * std::pow(y, curve_.b)) : curve_.air;
    if (ratio <= 0) ratio = 0.01;
    if (spec_.gaden_output == "ratio") return ratio;
    if (spec_.gaden_output == "ohm") return ratio * curve_.r0_ohm;
    return curve_.air / ratio - 1;
  }
  if (spec_.model == "mox") {
    double ratio =
        y > 0 ? std::min(spec_.mox_air, spec_.mox_a * std::pow(y, spec_.mox_b)) : spec_.mox_air;
    return spec_.mox_air / ratio - 1;
  }
  return y;
}

double GasSensor::step(double c, double t, double dt) {
  if (spec_.model == "ideal") return c;
  if (spec_.model == "gaden-mox" || spec_.model == "gaden-pid") {
    if (started_ && spec_.rate_hz > 0 && t + 1e-9 < next_sample_) return reading_;
    if (spec_.rate_hz > 0)
      next_sample_ = std::floor(t * spec_.rate_hz + 1e-9) / spec_.rate_hz + 1 / spec_.rate_hz;
    if (spec_.model == "gaden-mox") {
      reading_ = gaden_mox_sample(c, t, dt);
    } else {
      reading_ = pid_factor_ != 0 ? c / pid_factor_ : 0;
      felt_ = c;
    }
    started_ = true;
    return reading_;
  }
  // The lag over this step, exact for a concentration held during it.
  double tau = spec_.model == "pid" ? spec_.pid_tau_s : (c > felt_ ? spec_.rise_s : spec_.decay_s);
  felt_ += (c - felt_) * -std::expm1(-dt / tau);
  if (started_ && spec_.rate_hz > 0 && t + 1e-9 < next_sample_) return reading_;
  started_ = true;
  if (spec_.rate_hz > 0)
    next_sample_ = std::floor(t * spec_.rate_hz + 1e-9) / spec_.rate_hz + 1 / spec_.rate_hz;
  if (spec_.model == "pid") {
    reading_ = felt_ + spec_.pid_offset_ppm + spec_.pid_noise_ppm * standard_normal(rng_);
  } else {
    double ratio = felt_ > 0 ? std::min(spec_.mox_air, spec_.mox_a * std::pow(felt_, spec_.mox_b))
                             : spec_.mox_air;
    ratio *= std::max(0.05, 1 + spec_.mox_noise * standard_normal(rng_));
    reading_ = spec_.mox_air / ratio - 1;
  }
  return reading_;
}

Vec2 anemometer_reading(const AnemometerSpec& spec, Vec2 wind, Rng& rng) {
  if (spec.ideal()) return wind;
  Vec2 v = wind;
  if (spec.noise > 0) v += Vec2{standard_normal(rng), standard_normal(rng)} * spec.noise;
  if (std::hypot(v.x, v.y) < spec.threshold) return {0, 0};
  return v;
}

}  // namespace autogdm
