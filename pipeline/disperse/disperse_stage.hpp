#pragma once

#include <cstddef>
#include <vector>

#include "autogdm/pipeline/stage.hpp"

namespace autogdm {

// Stage disperse: filaments through wind.h5 -> gas.h5 (+ gas.xdmf).
const Stage& disperse_stage();

// Which of a wind's frames (at TIMES, evenly spaced; T counted from the dispersion's start, frame
// k blowing over the k-th interval whatever time the CFD gave it) blows at time T, by
// GADEN's rule (filament_simulator's main loop: allow_looping, loop_from_step, loop_to_step): the
// frames in order, each for one interval; at the end, with LOOP, back to frame LOOP_FROM and on
// to the last again, for ever; without LOOP, the last frame held (GADEN reads
// floor(t / windTime_step), past its last file keeping the last one it read).
size_t wind_frame_index(const std::vector<double>& times, double t, bool loop, size_t loop_from);

}  // namespace autogdm
