// Air drag (dem/air_drag.hpp) against its closed forms: the slip correction
// and the relaxation times of a free sphere, whose velocity and spin decay as
// exp(-t/tau) when nothing else acts on it.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sootfit/dem/air_drag.hpp"
#include "sootfit/dem/simulation.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

constexpr double kR = 14e-9;
constexpr double kPi = std::numbers::pi;

dem::SimulationSpec free_sphere(const Vec3& v, const Vec3& w) {
  dem::SimulationSpec spec;
  spec.particles = {kR, 1700.0};
  spec.positions_m = {Vec3::Zero()};
  spec.velocities_m_s = {v};
  spec.angular_velocities_rad_s = {w};
  spec.air_drag = dem::AirDragParams{};
  spec.dt_s = 5e-14;
  return spec;
}

}  // namespace

// Davies' correction by hand: Kn = 68 nm / 14 nm = 4.857,
// Cc = 1 + 4.857 (1.257 + 0.4 exp(-1.1 / 4.857)) = 8.654; no slip at Kn = 0;
// for Kn >> 1 it tends to 1 + 1.657 Kn.
TEST(AirDrag, CunninghamCorrection) {
  EXPECT_NEAR(dem::cunningham_correction(68.0 / 14.0), 8.654, 1e-3);
  EXPECT_EQ(dem::cunningham_correction(0.0), 1.0);
  EXPECT_NEAR(dem::cunningham_correction(1e4) / (1.0 + 1.657 * 1e4), 1.0, 1e-4);
  const dem::AirDrag drag(dem::AirDragParams{}, kR);
  const double cc = dem::cunningham_correction(6.8e-8 / kR);
  EXPECT_NEAR(drag.translational_coefficient_kg_s(), 6 * kPi * 1.81e-5 * kR / cc, 1e-25);
  EXPECT_NEAR(drag.rotational_coefficient_kg_m2_s(), 8 * kPi * 1.81e-5 * kR * kR * kR / cc, 1e-40);
}

// m dv/dt = -b v: after one relaxation time tau = m / b (35.4 ns for the
// soot sphere in air) the speed is v0 / e, to the O(dt^2) error of velocity
// Verlet with the half-step velocity in the drag (dt / tau = 1.4e-6 here).
// Spin likewise, with tau_rot = I / b_rot = 0.3 tau. The direction is kept.
TEST(AirDrag, FreeSphereSlowsDownExponentially) {
  const dem::ParticleProperties p{kR, 1700.0};
  const dem::AirDrag drag(dem::AirDragParams{}, kR);
  const double tau = p.mass_kg() / drag.translational_coefficient_kg_s();
  const double tau_rot = p.inertia_kg_m2() / drag.rotational_coefficient_kg_m2_s();
  EXPECT_NEAR(tau, 3.54e-8, 0.01e-8);
  EXPECT_NEAR(tau_rot / tau, 0.3, 1e-12);  // (2/5 m R^2) / (8 pi mu R^3) * (6 pi mu R) / m

  const Vec3 v0(0.3, -0.4, 1.2), w0(2e6, 0.0, -1e6);
  dem::Simulation sim(free_sphere(v0, w0));
  const auto steps = static_cast<std::uint64_t>(std::llround(tau_rot / sim.dt_s()));
  sim.run(steps);
  const double t1 = sim.time_s();
  EXPECT_NEAR(sim.state().w[0].norm() / w0.norm(), std::exp(-t1 / tau_rot), 1e-6);
  EXPECT_NEAR(sim.state().v[0].norm() / v0.norm(), std::exp(-t1 / tau), 1e-6);
  EXPECT_NEAR(sim.state().v[0].normalized().dot(v0.normalized()), 1.0, 1e-12);
  // The distance travelled: v0 tau (1 - exp(-t/tau)).
  EXPECT_NEAR(sim.state().x[0].norm(), v0.norm() * tau * (1.0 - std::exp(-t1 / tau)), 1e-6 * sim.state().x[0].norm());
  EXPECT_EQ(sim.potential_energy_J(), 0.0);
}

// A scene that does not enable it has no such interaction (costs nothing).
TEST(AirDrag, OnlyWhenEnabled) {
  dem::SimulationSpec spec = free_sphere(Vec3::UnitX(), Vec3::Zero());
  EXPECT_EQ(dem::Simulation(spec).active_interactions(), std::vector<std::string>{"air_drag"});
  spec.air_drag.reset();
  EXPECT_TRUE(dem::Simulation(spec).active_interactions().empty());
}
