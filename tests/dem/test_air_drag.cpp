// Air drag (dem/air_drag.hpp) against its closed forms: the slip correction
// and the relaxation times of a free sphere, whose velocity and spin decay as
// exp(-t/tau) when nothing else acts on it.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sootfit/core/errors.hpp"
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
// for Kn >> 1 it tends to 1 + 1.657 Kn. The soot sphere in air is then
// dragged by 6 pi mu R / Cc = 5.52e-13 kg/s.
TEST(AirDrag, CunninghamCorrection) {
  EXPECT_NEAR(dem::cunningham_correction(68.0 / 14.0), 8.654, 1e-3);
  EXPECT_EQ(dem::cunningham_correction(0.0), 1.0);
  EXPECT_NEAR(dem::cunningham_correction(1e4) / (1.0 + 1.657 * 1e4), 1.0, 1e-4);
  EXPECT_NEAR(dem::AirDrag(dem::AirDragParams{}, kR).translational_coefficient_kg_s(), 5.52e-13, 0.01e-13);
}

// Rotation: Stokes' 8 pi mu R^3 with no slip (1.0 Pa s, lambda = 0), and in the
// free-molecular limit the torque of diffuse reflection, found by summing the
// tangential momentum (1/4) rho c u per unit area over the sphere, u = omega R
// sin(theta): (2 pi / 3) rho c R^4, with rho c = mu / (0.499 lambda). For air
// and R = 14 nm: Cr = 1 + 5.988 x 4.857 = 30.08, coefficient 4.149e-29 kg m^2/s.
TEST(AirDrag, RotationalDragJoinsStokesAndFreeMolecularFlow) {
  EXPECT_NEAR(dem::AirDrag({1.0, 0.0}, kR).rotational_coefficient_kg_m2_s(), 8 * kPi * kR * kR * kR, 1e-36);
  const double lambda = 1e-3, mu = 1.81e-5;  // Kn = 7e4
  const double rho_c = mu / (0.499 * lambda);
  const double free_molecular = 2 * kPi / 3 * rho_c * kR * kR * kR * kR;
  EXPECT_NEAR(dem::AirDrag({mu, lambda}, kR).rotational_coefficient_kg_m2_s() / free_molecular, 1.0, 1e-4);
  EXPECT_NEAR(dem::rotational_slip_correction(68.0 / 14.0), 30.08, 0.01);
  EXPECT_NEAR(dem::AirDrag(dem::AirDragParams{}, kR).rotational_coefficient_kg_m2_s(), 4.149e-29, 0.002e-29);
}

// m dv/dt = -b v: after one relaxation time tau = m / b (35.4 ns for the
// soot sphere in air) the speed is v0 / e; velocity Verlet with the half-step
// velocity in the drag makes a relative error of order dt / tau = 1.4e-6 here.
// Spin likewise, with tau_rot = I / b_rot = 36.9 ns. The direction is kept.
TEST(AirDrag, FreeSphereSlowsDownExponentially) {
  const dem::ParticleProperties p{kR, 1700.0};
  const dem::AirDrag drag(dem::AirDragParams{}, kR);
  const double tau = p.mass_kg() / drag.translational_coefficient_kg_s();
  const double tau_rot = p.inertia_kg_m2() / drag.rotational_coefficient_kg_m2_s();
  EXPECT_NEAR(tau, 3.54e-8, 0.01e-8);
  EXPECT_NEAR(tau_rot, 3.69e-8, 0.01e-8);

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

// The drag is a damper for the time step: alone it sets the stability limit,
// 2 m / b = 2 tau = 70.8 ns (translation; rotation's 2 tau_rot = 73.8 ns).
TEST(AirDrag, BoundsTheTimeStep) {
  dem::SimulationSpec spec = free_sphere(Vec3::UnitX(), Vec3::Zero());
  spec.dt_s = 0.0;
  const dem::Simulation sim(spec);
  EXPECT_TRUE(sim.dt_automatic());
  EXPECT_NEAR(sim.time_step_estimate().dt_stability_limit_s, 7.08e-8, 0.01e-8);
  EXPECT_EQ(sim.time_step_estimate().limit_source, "air drag (translation) damping");
  spec.dt_s = 1e-7;
  EXPECT_THROW(dem::Simulation{spec}, InstabilityError);
}

// A scene that does not enable it has no such interaction (costs nothing).
TEST(AirDrag, OnlyWhenEnabled) {
  dem::SimulationSpec spec = free_sphere(Vec3::UnitX(), Vec3::Zero());
  EXPECT_EQ(dem::Simulation(spec).active_interactions(), std::vector<std::string>{"air_drag"});
  spec.air_drag.reset();
  EXPECT_TRUE(dem::Simulation(spec).active_interactions().empty());
}
