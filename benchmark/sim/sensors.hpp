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
// - gaden-mox: GADEN's own MOX model (MAPIRlab/gaden, simulated_gas_sensor, its sensor node's
//   simulate_mox_as_line_loglog and its characterisation table; our code, their numbers): per
//   reading, the settled ratio Rs/R0 = A c^B per gas (capped at the clean-air ratio; several gases
//   add their drops below it; at least 0.01), then a first-order low-pass of the ratio itself,
//   out = a target + (1 - a) out with a = h / (tau + h), h the time since the last reading and
//   tau the rise constant when the target is below the last output, else the decay constant;
//   the first reading is the clean-air ratio. Per Figaro type (`gaden_sensor`): TGS2620 (the
//   default), TGS2600, TGS2611, TGS2610, TGS2612. No noise, as GADEN. The reading
//   (`gaden_output`): response = (Rs/R0 in air) / (Rs/R0) - 1 (0 in clean air, rising with gas,
//   what the built-in controllers expect), ratio = Rs/R0, or ohm = Rs/R0 x R0 (GADEN's raw value,
//   falling with gas).
// - gaden-pid: GADEN's PID: the concentration in ppm, no lag; with `gaden_pid_correction` each
//   gas divided by its correction factor for an 11.7 eV lamp (ethanol 10.47, acetone 1.4; 0, a
//   gas the lamp does not see, adds nothing).
// Readings are taken `rate_hz` times a second and held between (0: every step). The lag is
// integrated exactly for each control step: y += (c - y)(1 - exp(-dt / tau)).
struct GasSensorSpec {
  std::string model = "ideal";
  std::string gaden_sensor = "TGS2620";
  std::string gaden_output = "response";  // response, ratio or ohm
  bool gaden_pid_correction = false;
  std::string gas = "ethanol";  // the environment's gas (gas.h5), set by the simulator
  double rate_hz = 0;
  double rise_s = 2.96, decay_s = 15.71;
  double mox_a = 62.32, mox_b = -0.7155, mox_air = 21;
  double mox_noise = 0.01;  // relative, on Rs/R0
  double pid_tau_s = 0.2;
  double pid_offset_ppm = 0, pid_noise_ppm = 0.05;
  bool ideal() const { return model == "ideal"; }
};

// GADEN's characterisation of one Figaro MOX type to one gas: Rs/R0 = a c^b, the ratio in clean
// air, R0 in ohms, the rise and decay time constants in seconds.
struct GadenMoxCurve {
  double a = 0, b = 0, air = 0, r0_ohm = 0, rise_s = 0, decay_s = 0;
};
// Throws Error naming the sensor or the gas when GADEN has no such characterisation.
GadenMoxCurve gaden_mox_curve(const std::string& sensor, const std::string& gas);
// GADEN's PID correction factor of a gas (0: the lamp does not see it); throws for a gas it lacks.
double gaden_pid_factor(const std::string& gas);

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
  double felt() const { return felt_; }          // y, the concentration the sensing layer feels
  double gaden_ratio() const { return ratio_; }  // gaden-mox: the filtered Rs/R0
  // The noiseless reading of a sensor that has settled at concentration y.
  double settled_reading(double y) const;

 private:
  GasSensorSpec spec_;
  Rng rng_;
  double felt_ = 0, reading_ = 0, next_sample_ = 0;
  bool started_ = false;
  GadenMoxCurve curve_;
  double ratio_ = 0, last_sample_t_ = 0;
  double pid_factor_ = 1;  // gaden-pid: the gas's correction factor (1 without correction)
  double gaden_mox_sample(double c, double t, double dt);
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
