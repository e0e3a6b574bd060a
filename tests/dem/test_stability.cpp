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

// Set A neck: the stiffest mode is the sliding spring k_t,b = 1e5 N/m acting
// on the inverse mass 2/m + 2R^2/I = 7/m: w = sqrt(7 k / m) = 5.99e12 rad/s,
// so the automatic step 0.3 / w is 5.0e-14 s (the published runs used
// 5e-14 s); the strongest damping is gamma_n,b = 1.25e-7 kg/s on 2/m, rate
// 1.28e13 1/s, which caps the automatic step at 0.5 / rate = 3.9e-14 s and the
// stability limit at min(2 / w, 2 / rate) = 1.56e-13 s.
TEST(Stability, AutomaticStepFollowsTheStiffestSpringAndTheDamping) {
  const dem::TimeStepEstimate e = dem::estimate_time_step(necked_chain(0.0));
  const double m = test::set_a_particles().mass_kg();
  EXPECT_NEAR(e.omega_max_rad_s / std::sqrt(7 * 1e5 / m), 1.0, 1e-12);
  EXPECT_EQ(e.omega_source, "neck sliding spring");
  EXPECT_NEAR(e.damping_rate_max_1_s / (1.25e-7 * 2 / m), 1.0, 1e-12);
  EXPECT_NEAR(e.dt_recommended_s, 0.5 / (1.25e-7 * 2 / m), 1e-20);
  EXPECT_NEAR(e.dt_stability_limit_s, 2 / (1.25e-7 * 2 / m), 1e-20);
  dem::Simulation sim(necked_chain(0.0));
  EXPECT_TRUE(sim.dt_automatic());
  EXPECT_EQ(sim.dt_s(), e.dt_recommended_s);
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
