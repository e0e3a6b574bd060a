#pragma once
// The quasi-static AFM protocol (README, "The quasi-static protocol"): the
// cantilever base (or a rigidly held tip) moves along its path in steps, and
// after each step the particles and the tip relax to mechanical equilibrium
// (dem::relax, FIRE). A step whose relaxation changes what touches what (a
// neck ruptures, the tip or a particle jumps into or out of contact) or
// moves a particle far is a snap: the step is taken again from the last
// equilibrium at half the size, down to min_step_m, so that each snap is
// located to within min_step_m of the base position. The located snap's step
// is then taken once more along the path of the ordinary dynamics (for up to
// snap_dynamics_s, until its kinetic energy has died down) before the final
// relaxation, so that what happens on the way (an impact breaking a neck) is
// the model's, not the relaxation's.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sootfit::afm {

struct QuasiStaticPath {
  double start_z_m = 0.0;                // base height at the start
  std::optional<double> turnaround_z_m;  // approach to this base height ...
  std::optional<double> trigger_force_N; // ... or until the apparent force reaches this
  double approach_limit_z_m = 0.0;       // with a trigger: the approach gives up here
  double dwell_s = 0.0;                  // ordinary dynamics at the turnaround, then relaxed again
  double final_z_m = 0.0;                // retract to this base height
  double step_m = 0.0;                   // nominal step of the base
  double min_step_m = 0.0;               // snaps are located to within this
  double max_step_m = 0.0;               // coarsest step where the force changes little
  double force_tolerance_N = 0.0;        // equilibrium: every net force below this ...
  std::uint64_t max_relax_steps = 0;     // ... within this many relaxation steps
  double snap_dynamics_s = 0.0;          // a located snap first runs this long with ordinary dynamics
  bool mass_scaling = true;              // relaxation inertia scaled (dem::RelaxationParams::mass_scaling)
  bool active_set = false;               // only unbalanced particles move (dem::RelaxationParams::active_set)
};

// A snap between two equilibria of the curve.
struct SnapEvent {
  int id = 0;                      // 1, 2, ...: the curve's `event` column
  std::string kind;                // e.g. "neck_rupture", "tip_contact", "substrate_release+neck_rupture"
  double base_z_m = 0.0;           // base height of the equilibrium after the snap
  double step_m = 0.0;             // the base step it happened in (<= min_step_m unless the path ended)
  std::size_t row_before = 0;      // curve rows of the equilibria before and after
  std::size_t row_after = 0;
  double force_apparent_before_N = 0.0;
  double force_apparent_after_N = 0.0;
  double energy_released_J = 0.0;  // potential energy lost in the relaxation (the work of the step is negligible)
  int necks_broken = 0;
};

}  // namespace sootfit::afm
