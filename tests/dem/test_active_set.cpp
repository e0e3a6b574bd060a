// The relaxation's active set (Simulation::set_active_set, ForceScope): the
// terms among resting particles, evaluated once and kept, plus the terms
// evaluated at each step must be the whole force on every particle, and the
// resting particles must not move. Expected: the forces of a full evaluation
// to round-off (1e-12 of the largest force; the two ways add the same terms
// in another order), and resting positions bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "sootfit/dem/simulation.hpp"
#include "sootfit/io/scene_reader.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

// The deposited 20-particle aggregate of the quasi-static study (necks, pair
// contacts with friction and Hamaker forces, the substrate with both), set
// moving for a while so that velocities, dashpots and history springs are
// all non-zero.
dem::Simulation moving_aggregate() {
  const afm::Scene scene = io::read_scene(SOOTFIT_SOURCE_DIR "/data/scenes/study_quasi_static/aggregate20_rigid_tip.json");
  dem::SimulationSpec spec = scene.dem;
  spec.velocities_m_s.assign(spec.positions_m.size(), Vec3::Zero());
  spec.angular_velocities_rad_s.assign(spec.positions_m.size(), Vec3::Zero());
  for (std::size_t i = 0; i < spec.positions_m.size(); ++i) {
    const double a = static_cast<double>(i);
    spec.velocities_m_s[i] = 0.05 * Vec3(std::sin(a), std::cos(1.7 * a), std::sin(2.3 * a));
    spec.angular_velocities_rad_s[i] = 2e6 * Vec3(std::cos(a), std::sin(0.7 * a), std::cos(3.1 * a));
  }
  dem::Simulation sim(spec);
  sim.run(200);
  return sim;
}

// Every third particle moves; the others rest (with zero velocities, as a
// relaxation leaves them).
std::vector<std::uint8_t> every_third(dem::Simulation& sim) {
  dem::ParticleState& s = sim.mutable_state();
  std::vector<std::uint8_t> active(s.size(), 0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    active[i] = i % 3 == 0;
    if (!active[i]) {
      s.v[i].setZero();
      s.w[i].setZero();
    }
  }
  return active;
}

double largest(const std::vector<Vec3>& f) {
  double m = 0.0;
  for (const Vec3& v : f) m = std::max(m, v.norm());
  return m;
}

void expect_same_forces(const dem::ParticleState& a, const dem::ParticleState& b) {
  const double f_scale = largest(a.f), t_scale = largest(a.tau);
  ASSERT_GT(f_scale, 0.0);
  ASSERT_GT(t_scale, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_LE((a.f[i] - b.f[i]).norm(), 1e-12 * f_scale) << "force on particle " << i;
    EXPECT_LE((a.tau[i] - b.tau[i]).norm(), 1e-12 * t_scale) << "torque on particle " << i;
  }
}

// The forces with the set standing (its kept part and all), taken again at
// the present state, against a full evaluation at the same state.
void expect_forces_whole(dem::Simulation& sim) {
  sim.refresh_forces();
  const dem::ParticleState with_set = sim.state();
  sim.set_active_set({});
  expect_same_forces(sim.state(), with_set);
}

}  // namespace

TEST(ActiveSet, FrozenAndActivePartsAddUpToTheWholeForce) {
  dem::Simulation sim = moving_aggregate();
  const std::vector<std::uint8_t> active = every_third(sim);
  sim.refresh_forces();
  const dem::ParticleState whole = sim.state();
  sim.set_active_set(active);
  expect_same_forces(whole, sim.state());
  sim.set_active_set({});
  expect_same_forces(whole, sim.state());
}

TEST(ActiveSet, RestingParticlesStayPutAndTheirForcesStayWhole) {
  dem::Simulation sim = moving_aggregate();
  const std::vector<std::uint8_t> active = every_third(sim);
  sim.set_active_set(active);
  const std::vector<Vec3> x0 = sim.state().x;
  sim.run(300);
  bool moved = false;
  for (std::size_t i = 0; i < x0.size(); ++i) {
    if (!active[i]) {
      EXPECT_EQ(sim.state().x[i], x0[i]) << "resting particle " << i << " moved";
      EXPECT_EQ(sim.state().v[i], Vec3::Zero()) << "resting particle " << i;
    } else {
      moved = moved || sim.state().x[i] != x0[i];
    }
  }
  EXPECT_TRUE(moved) << "the active particles should have moved";
  // The forces after those steps (the step's own evaluation saw the
  // velocities of the half step, so they are taken again).
  expect_forces_whole(sim);
}

// A resting particle moved from outside (as the tip's hanging cluster is
// shifted, quasi_static.cpp) makes the kept part stale: it is evaluated again.
TEST(ActiveSet, ARestingParticleMovedFromOutsideIsEvaluatedAgain) {
  dem::Simulation sim = moving_aggregate();
  const std::vector<std::uint8_t> active = every_third(sim);
  sim.set_active_set(active);
  sim.mutable_state().x[1].z() += 0.2e-9;  // particle 1 rests
  expect_forces_whole(sim);
}

TEST(ActiveSet, AMaskOfTheWrongLengthIsRefused) {
  dem::Simulation sim = moving_aggregate();
  EXPECT_THROW(sim.set_active_set(std::vector<std::uint8_t>(3, 1)), std::invalid_argument);
}
