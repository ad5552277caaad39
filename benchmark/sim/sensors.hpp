#pragma once

#include <cstdint>
#include <string>

#include "autogdm/pipeline/random.hpp"
#include "sim/vec2.hpp"

namespace autogdm {

// The gas sensor an agent carries (docs/benchmark.md, "Sensor models"). Every controller kind
// sees its reading as Observation::gas (and its neighbours' as theirs).
//
// - ideal: the concentration at the agent as the world rules sample it (ppm); nothing else.
// - mox: a metal-oxide sensor. The concentration the sensing layer feels, y, follows the air's c
//   through a first-order lag with a rise and a decay time constant (dy/dt = (c - y) / tau, tau =
//   rise while c > y, else decay); the resistance ratio Rs/R0 = min(air, A y^B) (a line in
//   log-log, the datasheet's sensitivity curve; `air` the ratio in clean air) times (1 + noise
//   N(0, 1)); the reading is air / (Rs/R0) - 1: 0 in clean air, higher for more gas, as the paper
//   reports its TGS8100's corrected V_RL. Defaults: Figaro TGS2620 to ethanol as GADEN's
//   simulated MOX sensor models it (tau 2.96 s rise, 15.71 s decay; A 62.32, B -0.7155, air 21;
//   MAPIRlab/gaden, package simulated_gas_sensor, its MOX model header); the paper's TGS8100 is of
//   the same family, with no published time constants.
// - pid: a photo-ionisation detector: a fast first-order lag (tau 0.2 s), plus an offset and
//   Gaussian noise, in ppm.
// Readings are taken `rate_hz` times a second and held between (0: every step). The lag is
// integrated exactly for each control step: y += (c - y)(1 - exp(-dt / tau)).
struct GasSensorSpec {
  std::string model = "ideal";
  double rate_hz = 0;
  double rise_s = 2.96, decay_s = 15.71;
  double mox_a = 62.32, mox_b = -0.7155, mox_air = 21;
  double mox_noise = 0.01;  // relative, on Rs/R0
  double pid_tau_s = 0.2;
  double pid_offset_ppm = 0, pid_noise_ppm = 0.05;
  bool ideal() const { return model == "ideal"; }
};

// A standard normal draw (Box-Muller, one of the pair), for sensor and ranging noise.
double standard_normal(Rng& rng);

// Throws Error naming the option when a value makes no sense.
void validate(const GasSensorSpec& spec);

class GasSensor {
 public:
  GasSensor(const GasSensorSpec& spec, uint64_t seed);
  // The air's concentration c (ppm) during the step that starts at t and lasts dt; returns the
  // reading held for that step.
  double step(double c, double t, double dt);
  double felt() const { return felt_; }  // y, the concentration the sensing layer feels
  // The noiseless reading of a sensor that has settled at concentration y.
  double settled_reading(double y) const;

 private:
  GasSensorSpec spec_;
  Rng rng_;
  double felt_ = 0, reading_ = 0, next_sample_ = 0;
  bool started_ = false;
};

// The anemometer: Gaussian noise of `noise` m/s on each horizontal component, and readings whose
// speed is under `threshold` m/s reported as calm (0, 0), as a cup or hot-wire sensor's stall
// speed.
struct AnemometerSpec {
  double noise = 0, threshold = 0;
  bool ideal() const { return noise == 0 && threshold == 0; }
};
void validate(const AnemometerSpec& spec);
Vec2 anemometer_reading(const AnemometerSpec& spec, Vec2 wind, Rng& rng);

}  // namespace autogdm
