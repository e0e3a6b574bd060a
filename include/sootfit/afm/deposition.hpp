#pragma once
// Deposition of a free aggregate onto the substrate: the aggregate of a scene
// is turned rigidly (a given rotation, or a uniformly random one from a seed),
// centred in x-y, lifted so that its lowest sphere is a small gap above the
// substrate, and dropped at a constant initial speed. It then moves under the
// scene's own physics (particle contact, necks, Hamaker, substrate) until it
// rests: for a given number of consecutive steps the kinetic energy per
// particle (translation and rotation) stayed below a threshold, a particle
// touched the substrate and no particle moved farther than a small distance
// (see DepositionOptions). A time limit ends runs that do not settle.
//
// The scene's necks were built by the scene reader from the touching pairs of
// its aggregate; the rotation and the translation are rigid, so they stay
// valid. Of the scene only `particles`, `aggregate` (through scene.dem), the
// interactions, `substrate` and `time.dt_s` / `time.pair_skin_m` are used: its
// initial velocity, run length, tip, protocol and cantilever are ignored.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sootfit/afm/scene.hpp"
#include "sootfit/dem/pair_list.hpp"
#include "sootfit/dem/particles.hpp"
#include "sootfit/dem/simulation.hpp"

namespace sootfit::afm {

struct DepositionProgress {
  std::uint64_t step = 0;
  std::uint64_t max_steps = 0;
  double time_s = 0.0;
  double wall_s = 0.0;
  double ke_per_particle_J = 0.0;  // at this step
  std::uint64_t quiet_steps = 0;   // consecutive steps meeting the rest conditions so far
};

struct DepositionOptions {
  // Orientation: this rotation vector (axis times angle, rad; zero: as given)
  // when set, otherwise a uniformly random rotation drawn from rotation_seed.
  std::optional<dem::Vec3> rotation_vector_rad;
  std::uint64_t rotation_seed = 1;
  double speed_m_s = 1.0;        // initial speed of every particle, downwards; >= 0
  double start_gap_R = 0.1;      // gap under the lowest sphere at the start, in units of R; >= 0
  // Rest: for rest_steps consecutive steps, (1) the total kinetic energy / N
  // stays below ke_per_particle_J, (2) some particle touches the substrate
  // and (3) no particle moves more than rest_displacement_m away from where
  // it was at the first of these steps. (3) is what rejects the turning
  // points of slow rocking: an aggregate standing on two or three contacts
  // rocks with periods of 50-200 ns and nm amplitudes; at each turning point
  // its kinetic energy passes through zero and stays below 1e-22 J for up to
  // 15 ns, but over a 10 ns window it moves by several 0.01 nm. A settled
  // aggregate still vibrates (kinetic energy 1e-24 ... 1e-29 J per particle)
  // with amplitudes of a few pm. Defaults are for dt = 5e-14 s (set A).
  double ke_per_particle_J = 1e-22;
  std::uint64_t rest_steps = 200000;  // >= 1 (10 ns at dt = 5e-14 s)
  double rest_displacement_m = 1e-11; // > 0
  double max_time_s = 2e-6;           // time limit (> 0): then came_to_rest is false
  // A particle touches the substrate when the gap under it, z - R - z_substrate,
  // is below this (an overlap is a negative gap). Used for the rest condition
  // and the count in the result.
  double touching_gap_m = 1e-10;
  // Called about every progress_interval_s of wall time; may be empty.
  std::function<void(const DepositionProgress&)> progress;
  double progress_interval_s = 2.0;
  const std::atomic<bool>* stop = nullptr;  // when set to true, the run stops (interrupted)
};

// Where an aggregate lies on the substrate.
struct RestingStats {
  double lowest_center_z_m = 0.0;
  double highest_center_z_m = 0.0;
  int touching = 0;  // particles with gap < touching_gap_m
};

struct DepositionResult {
  Eigen::Quaterniond rotation;              // applied about the mean centre
  std::vector<dem::Vec3> start_positions_m;  // placed, before the fall
  std::vector<dem::Vec3> positions_m;        // at the end
  std::vector<dem::PairIndex> initial_necks;  // sorted (i < j)
  std::vector<dem::PairIndex> intact_necks;   // at the end, sorted
  RestingStats resting;                      // of positions_m
  bool came_to_rest = false;
  bool interrupted = false;                  // stopped through options.stop
  std::uint64_t steps = 0;
  std::uint64_t max_steps = 0;               // ceil(max_time_s / dt)
  double time_s = 0.0;
  double dt_s = 0.0;
  double wall_s = 0.0;
  double final_ke_per_particle_J = 0.0;
  double substrate_z_m = 0.0;
  double start_gap_m = 0.0;
  // The simulation as it ended, to run it further (e.g. to check that the
  // deposited aggregate stays put).
  std::unique_ptr<dem::Simulation> simulation;
};

// Uniformly random rotation (Shoemake's method on the unit quaternions).
Eigen::Quaterniond random_rotation(std::uint64_t seed);
// Rotation of |v| radians about v / |v|; the identity for v = 0.
Eigen::Quaterniond rotation_from_vector(const dem::Vec3& v);

// The rigid placement deposit() does: rotate about the mean centre, put the
// mean centre at x = y = 0, and the lowest centre at z_bottom_m.
std::vector<dem::Vec3> place_rigidly(const std::vector<dem::Vec3>& x, const Eigen::Quaterniond& rotation,
                                     double z_bottom_m);

RestingStats resting_stats(const std::vector<dem::Vec3>& x, double radius_m, double substrate_z_m,
                           double touching_gap_m);

// How the errors of check_deposition_options name an option: `where` and
// the option's name there (by its DepositionOptions member; unnamed members
// keep their own name), e.g. the command line and its flags.
struct DepositionOptionNames {
  std::string where = "deposition options";
  std::map<std::string, std::string> names;
};

// Throws InputError naming the first option out of range.
void check_deposition_options(const DepositionOptions& options, const DepositionOptionNames& names = {});

// Runs the deposition. Throws InputError (naming scene.path) when the scene
// has no substrate or no substrate contact, or the options are out of range;
// InstabilityError when the simulation blows up.
DepositionResult deposit(const Scene& scene, const DepositionOptions& options);

}  // namespace sootfit::afm
