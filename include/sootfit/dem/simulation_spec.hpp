#pragma once
// What is simulated: plain data, no behaviour. A scene file is read into
// this; Simulation turns it into state and the enabled interactions.
#include <optional>
#include <string>
#include <vector>

#include "sootfit/dem/air_drag.hpp"
#include "sootfit/dem/hamaker.hpp"
#include "sootfit/dem/necks.hpp"
#include "sootfit/dem/substrate.hpp"

namespace sootfit::dem {

struct NeckSetup {
  NeckParams params;
  std::vector<Neck> necks;
};

// A surface other than the substrate that particles touch (the AFM tip),
// listed so that its contact springs bound the time step.
struct SurfaceContact {
  std::string name;
  ContactParams contact;
  double body_mass_kg = 0.0;  // 0: immovable
};

struct SimulationSpec {
  ParticleProperties particles;
  std::vector<Vec3> positions_m;
  std::vector<Vec3> velocities_m_s;          // empty: all at rest
  std::vector<Vec3> angular_velocities_rad_s;  // empty: none spinning

  std::optional<ContactParams> contact;  // particle-particle frictional contact
  std::optional<HamakerLaw> hamaker;     // particle-particle (its cut-off sets the pair range)
  std::optional<NeckSetup> necks;
  std::optional<SubstrateParams> substrate;
  std::optional<AirDragParams> air_drag;  // drag of the surrounding gas on every sphere
  std::vector<SurfaceContact> other_surfaces;  // for the time step only; their forces come with add_interaction

  double skin_m = 0.0;  // pair-list skin; 0 chooses R/10
  double dt_s = 0.0;    // 0 chooses it from the stiffest spring and the damping
  // When false, a given dt above the stability limit is allowed to run (the
  // instability detector still stops it). For tests of that detector.
  bool enforce_stability_limit = true;
};

}  // namespace sootfit::dem
