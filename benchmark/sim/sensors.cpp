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

void validate(const GasSensorSpec& s) {
  if (s.model != "ideal" && s.model != "mox" && s.model != "pid")
    throw Error("--gas-sensor must be one of ideal, mox, pid, not '" + s.model + "'");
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

GasSensor::GasSensor(const GasSensorSpec& spec, uint64_t seed) : spec_(spec), rng_(seed) {}

double GasSensor::settled_reading(double y) const {
  if (spec_.model == "pid") return y + spec_.pid_offset_ppm;
  if (spec_.model == "mox") {
    double ratio =
        y > 0 ? std::min(spec_.mox_air, spec_.mox_a * std::pow(y, spec_.mox_b)) : spec_.mox_air;
    return spec_.mox_air / ratio - 1;
  }
  return y;
}

double GasSensor::step(double c, double t, double dt) {
  if (spec_.model == "ideal") return c;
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
