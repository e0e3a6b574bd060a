#pragma once
// Checks of a scene that need more than one key (src/io/scene_reader.cpp
// calls them): where the particles start against the substrate, and whether
// the springs and dampers give a finite time step. Each throws the
// InputError of the key to blame.
#include <string>
#include <vector>

#include "sootfit/dem/particles.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/io/json_object.hpp"

namespace sootfit::io {

// A particle may start touching the substrate at z_m, and overlap it as much
// as two particles may overlap each other (aggregate.max_overlap_fraction of
// the diameter): refused at substrate.z_m beyond it, a warning above 0.5 %.
void check_above_substrate(const std::vector<dem::Vec3>& x, double radius, double z_m, const JsonObject& aggregate,
                           const JsonObject& substrate, std::vector<std::string>& warnings);

// Refuses springs and dampers whose angular frequency or damping rate is not
// finite for the particle mass (the stability check would then compare with
// NaN and pass), naming the scene key behind the mode.
void check_time_step_estimate(const dem::TimeStepEstimate& e, double mass_kg, const JsonObject& root);

}  // namespace sootfit::io
