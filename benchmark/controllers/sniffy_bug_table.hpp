#pragma once

#include "builtin.hpp"

namespace autogdm {

// Table I of the Sniffy Bug paper: each parameter with its manual and evolved (with doping) values
// and its evolution range, as the presets "manual" and "evolved". The code's names
// (bug_repulsion.h at Duisterhof/sniffybug-swarmulator b3fec82, conf/policies/gas_params.txt in
// that order) are in each help text.
inline void add_sniffy_bug_table1(BuiltinController& c) {
  // manual and evolved: Table I; no-doping: evolved without doping, the code's
  // conf/policies/gas_no_doping.txt (Table II's middle row; the paper prints no values).
  struct Row {
    const char* name;
    double manual, evolved, no_doping, lo, hi;
    const char* help;
  };
  const Row rows[] = {
      {"w", 0.5, 0.271, 0.02, -5, 5, "inertia when seeking (omega; code: omega)"},
      {"phi_p", 0.8, -0.333, 0.938, -5, 5,
       "pull towards the agent's own best position (code: phi_p)"},
      {"phi_g", 2.0, 1.856, 3.439, -5, 5, "pull towards the swarm's best position (code: phi_g)"},
      {"w_explore", 0.3, 1.571, 2.948, -5, 5, "inertia when exploring (omega'; code: omega_pre)"},
      {"r_r", 0.7, 2.034, 1.2, 0, 5,
       "weight of the random point when exploring (code: rand_p_pre)"},
      {"t_wp", 10.0, 51.979, 12.141, 0, 100,
       "seconds before a waypoint times out (code: update_time)"},
      {"d_wp", 0.5, 2.690, 4.125, 0, 5,
       "distance at which a waypoint counts as reached, m (code: dist_reached_goal)"},
      {"d_laser", 1.5, 1.407, 1.623, 0, 5,
       "laser reading below which a direction is blocked, m (code: laser_warning)"},
      {"d_swarm", 1.5, 0.782, 1.269, 0, 5,
       "distance below which agents swarm apart, m (code: swarm_warning)"},
      {"d_line", 0.2, 0.469, 0.461, 0, 1,
       "largest distance from the line to the waypoint, m (code: line_max_dist)"},
      {"k_laser", 5.0, 16.167, 1.968, 0, 20,
       "laser repulsion gain when swarming (code: k_swarm_laser_rep)"},
      {"k_swarm", 15.0, 10.032, 2.814, 0, 20,
       "agent repulsion gain when swarming (code: k_swarm_avoidance)"},
      {"d_laser_repulse", 1.5, 0.594, 1.032, 0, 5,
       "laser reading below which swarming repulses, m (d'_laser; code: swarm_laser_warning)"},
  };
  for (const Row& r : rows) {
    c.params.push_back({r.name, r.manual, r.lo, r.hi, r.help, true});
    c.presets["manual"][r.name] = r.manual;
    c.presets["evolved"][r.name] = r.evolved;
    c.presets["no-doping"][r.name] = r.no_doping;
  }
}

}  // namespace autogdm
