// Time-step limits and the instability error (issue test 10).
#include <gtest/gtest.h>

#include <cmath>

#include "reference_sets.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/simulation.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

// Three particles in a row, necked with set A, one of them kicked.
dem::SimulationSpec necked_chain(double dt) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  const double R = test::kRadius;
  spec.positions_m = {Vec3(0, 0, 0), Vec3(2 * R, 0, 0), Vec3(4 * R, 0, 0)};
  spec.velocities_m_s = {Vec3(0, 0, 0), Vec3(1.0, 0.5, 0), Vec3(0, 0, 0)};
  spec.contact = test::set_a_contact();
  spec.necks = dem::NeckSetup{{dem::NeckModelKind::BondedContact, test::set_a_neck()}, {{0, 1, 1.0}, {1, 2, 1.0}}};
  spec.dt_s = dt;
  return spec;
}

}  // namespace

// Set A neck, three in a row. The limit of each spring-dashpot mode is
// dt = (sqrt(r^2 + 4 w^2) - r) / w^2 (velocity Verlet, damping at the half
// step); the neck normal mode (k = 1e5 N/m, gamma = 1.25e-7 kg/s on the
// inverse mass 2/m) gives 1.48e-13 s, the smallest of the modes. The middle
// particle holds two necks, which scales the limit by 0.85 / sqrt(2): 8.9e-14
// s. The automatic step is the smaller of 0.3 / w_max (w_max = sqrt(7 k_t / m)
// of the sliding spring: 5.0e-14 s) and half the limit (4.45e-14 s).
TEST(Stability, AutomaticStepFollowsTheStiffestSpringAndTheDamping) {
  const dem::TimeStepEstimate e = dem::estimate_time_step(necked_chain(0.0));
  const double m = test::set_a_particles().mass_kg();
  const double w_n = std::sqrt(2 * 1e5 / m), r_n = 1.25e-7 * 2 / m;
  const double pair_limit = (std::sqrt(r_n * r_n + 4 * w_n * w_n) - r_n) / (w_n * w_n);
  EXPECT_NEAR(pair_limit, 1.48e-13, 0.01e-13);
  EXPECT_NEAR(e.omega_max_rad_s / std::sqrt(7 * 1e5 / m), 1.0, 1e-12);
  EXPECT_EQ(e.omega_source, "neck sliding spring");
  EXPECT_EQ(e.coordination, 2);
  EXPECT_NEAR(e.dt_stability_limit_s / (pair_limit * 0.85 / std::sqrt(2.0)), 1.0, 1e-12);
  EXPECT_NE(e.limit_source.find("neck normal spring and damping"), std::string::npos) << e.limit_source;
  EXPECT_NEAR(e.dt_recommended_s / (0.5 * e.dt_stability_limit_s), 1.0, 1e-12);
  dem::Simulation sim(necked_chain(0.0));
  EXPECT_TRUE(sim.dt_automatic());
  EXPECT_EQ(sim.dt_s(), e.dt_recommended_s);
}

// The steep Hamaker force near a small h0 is a spring too: A = 1e-17 J,
// h0 = 0.1 nm between R = 14 nm spheres has slope about A R / (6 h0^3) =
// 2.3e4 N/m at h0, stiffer than the 1e4 N/m contact, so it sets the limit.
TEST(Stability, SteepHamakerForceLimitsTheStep) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  spec.positions_m = {Vec3::Zero(), Vec3(3 * test::kRadius, 0, 0)};
  dem::ContactParams normal_only;  // the tangential springs (with rotation) would be stiffer still
  normal_only.k_n = 1e4;
  spec.contact = normal_only;
  spec.hamaker = dem::HamakerLaw{1e-17, 1e-10, test::kRadius, dem::HamakerGeometry::SphereSphere};
  const dem::TimeStepEstimate e = dem::estimate_time_step(spec);
  EXPECT_NE(e.limit_source.find("Hamaker"), std::string::npos) << e.limit_source;
  const double m = test::set_a_particles().mass_kg();
  const double slope = 1e-17 * test::kRadius / (6 * 1e-30);
  EXPECT_NEAR(e.dt_stability_limit_s / (2.0 / std::sqrt(2 * slope / m)), 1.0, 0.05);
}

// A given step 10x above the stability limit is refused up front with a
// message naming the limit.
TEST(Stability, StepAboveTheLimitIsRefusedNamingTheLimit) {
  const double limit = dem::estimate_time_step(necked_chain(0.0)).dt_stability_limit_s;
  try {
    dem::Simulation sim(necked_chain(10 * limit));
    FAIL() << "expected InstabilityError";
  } catch (const InstabilityError& e) {
    EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("neck"), std::string::npos) << e.what();
  }
}

// Forced to run at 10x the limit, the run stops with the instability error
// (it never produces non-finite numbers silently).
TEST(Stability, RunAt10xTheLimitStopsWithTheInstabilityError) {
  const double limit = dem::estimate_time_step(necked_chain(0.0)).dt_stability_limit_s;
  dem::SimulationSpec spec = necked_chain(10 * limit);
  spec.enforce_stability_limit = false;
  dem::Simulation sim(spec);
  bool stopped = false;
  try {
    sim.run(100000);
  } catch (const InstabilityError& e) {
    stopped = true;
    EXPECT_NE(std::string(e.what()).find("unstable"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("try dt <="), std::string::npos) << e.what();
  }
  EXPECT_TRUE(stopped);
  EXPECT_LT(sim.steps_done(), 100000u);
}

// At the automatic step the same chain runs 1e4 steps with its kinetic
// energy bounded by the initial energy (damped, no source).
TEST(Stability, AutomaticStepRunsStably) {
  dem::Simulation sim(necked_chain(0.0));
  const double e0 = sim.kinetic_energy_J() + sim.potential_energy_J();
  sim.run(10000);
  EXPECT_LE(sim.kinetic_energy_J() + sim.potential_energy_J(), e0);
}

// Mass scaling for the quasi-static relaxation (time_step.hpp,
// inertia_scale_for): a step dt is stable for a mode when
// (w dt)^2 + 2 r dt < 4 (crowding aside). With the masses multiplied by s,
// w^2 and r fall by s, so the smallest stable factor of one mode is
// s = (w^2 dt^2 + 2 r dt) / 4. For the set-A neck's normal mode (k = 1e5 N/m,
// gamma = 1.25e-7 kg/s on the inverse mass 2/m, the crowding of 2 necks on
// the middle particle taken out of dt first) at dt = 1e-12 s that is 17.7;
// the rotation-only modes (rolling, torsion) need their own, smaller factor,
// and the sliding mode, which moves both, raises both by one common factor.
TEST(Stability, MassScalingMakesTheAskedStepStable) {
  const dem::TimeStepEstimate e = dem::estimate_time_step(necked_chain(0.0));
  const double m = test::set_a_particles().mass_kg();
  const double dt = 1e-12;
  const dem::InertiaScale s = dem::inertia_scale_for(e, dt);
  EXPECT_GE(dem::stability_limit_s(e, s), dt);
  // 1 % lighter is unstable: the factors are the smallest (to their 1 % bisection).
  EXPECT_LT(dem::stability_limit_s(e, {s.mass / 1.02, s.inertia / 1.02}), dt);
  // The normal mode alone, in closed form, bounds the translation factor from below.
  const double dt_free = dt / (0.85 / std::sqrt(2.0));
  const double w2 = 2 * 1e5 / m, r = 2 * 1.25e-7 / m;
  const double s_normal = (w2 * dt_free * dt_free + 2 * r * dt_free) / 4;
  EXPECT_NEAR(s_normal, 17.7, 0.1);
  EXPECT_GE(s.mass, s_normal * 0.99);
  // At the physical limit no scaling is needed; the unscaled limit is the estimate's.
  EXPECT_EQ(dem::stability_limit_s(e, {}), e.dt_stability_limit_s);
  const dem::InertiaScale none = dem::inertia_scale_for(e, 0.9 * e.dt_stability_limit_s);
  EXPECT_EQ(none.mass, 1.0);
  EXPECT_EQ(none.inertia, 1.0);
}
