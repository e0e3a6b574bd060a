// Conservation of momentum and energy in undamped runs (issue test 2).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <vector>

#include "reference_sets.hpp"
#include "sootfit/dem/simulation.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

struct EnergyTrace {
  double max_error = 0.0;        // max |E - E0| / E0 over the run
  double mean_error = 0.0;       // mean |E - E0| / E0 over the steps with springs loaded
  double first_tenth = 0.0;      // same over the first tenth of the steps
  double last_tenth = 0.0;       // and over the last tenth
  double momentum_error = 0.0;   // max |p - p0| / sum |m v|
  double angular_error = 0.0;    // max |L - L0| / sum |m x x v| + |I w|
};

double momentum_scale(const dem::Simulation& sim) {
  double s = 0.0;
  const double m = sim.particles().mass_kg();
  const double inertia = sim.particles().inertia_kg_m2();
  for (std::size_t i = 0; i < sim.state().size(); ++i) {
    s += m * sim.state().v[i].norm() + (m * sim.state().x[i].cross(sim.state().v[i])).norm() / test::kRadius +
         inertia * sim.state().w[i].norm() / test::kRadius;
  }
  return s;
}

EnergyTrace trace(const dem::SimulationSpec& spec, int steps) {
  dem::Simulation sim(spec);
  const double e0 = sim.kinetic_energy_J() + sim.potential_energy_J();
  const Vec3 p0 = sim.linear_momentum();
  const Vec3 l0 = sim.angular_momentum();
  const double scale = momentum_scale(sim);
  EnergyTrace t;
  int loaded = 0;
  for (int s = 1; s <= steps; ++s) {
    sim.step();
    const double potential = sim.potential_energy_J();
    const double err = std::abs(sim.kinetic_energy_J() + potential - e0) / e0;
    t.max_error = std::max(t.max_error, err);
    if (potential != 0.0) {
      t.mean_error += err;
      ++loaded;
    }
    if (s <= steps / 10) t.first_tenth = std::max(t.first_tenth, err);
    if (s > steps - steps / 10) t.last_tenth = std::max(t.last_tenth, err);
    t.momentum_error = std::max(t.momentum_error, (sim.linear_momentum() - p0).norm() / scale);
    t.angular_error = std::max(t.angular_error, (sim.angular_momentum() - l0).norm() / (scale * test::kRadius));
  }
  t.mean_error /= std::max(loaded, 1);
  return t;
}

// Oblique, frictionless, undamped collision of two spheres; `phase` in
// [0, 1) shifts where the contact opens within a step.
dem::SimulationSpec collision(double dt, double phase) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  const double R = test::kRadius;
  const Vec3 u = Vec3(1.0, 0.4, -0.1).normalized();  // centre line, off the velocity
  const double gap = 1e-11 + phase * 4.0 * 2e-15;  // approach ~4 m/s, coarse dt 2e-15 s
  spec.positions_m = {-(R + 0.5 * gap) * u, (R + 0.5 * gap) * u};
  spec.velocities_m_s = {Vec3(2.0, 0.3, 0.0), Vec3(-2.0, -0.3, 0.1)};
  spec.angular_velocities_rad_s = {Vec3(1e8, 0, 0), Vec3(0, -2e8, 0)};
  dem::ContactParams c;
  c.k_n = 1e4;
  spec.contact = c;
  spec.dt_s = dt;
  return spec;
}

// A bent trimer 0-1-2 joined by undamped necks, spinning and vibrating.
dem::SimulationSpec trimer(dem::NeckModelKind model, double dt) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  const double R = test::kRadius;
  spec.positions_m = {Vec3(-2 * R, 0, 0), Vec3(0, 0, 0), Vec3(2 * R * std::cos(1.0), 2 * R * std::sin(1.0), 0)};
  const Vec3 spin(2e8, -1e8, 3e8);  // rad/s
  for (const Vec3& x : spec.positions_m) spec.velocities_m_s.push_back(spin.cross(x));
  spec.velocities_m_s[0] += Vec3(0.3, 0.2, -0.1);  // sets the necks vibrating
  spec.velocities_m_s[2] += Vec3(-0.1, 0.1, 0.2);
  spec.velocities_m_s[1] -= spec.velocities_m_s[0] + spec.velocities_m_s[2] - 2.0 * Vec3::Zero() -
                            (spin.cross(spec.positions_m[0]) + spin.cross(spec.positions_m[2]));
  spec.angular_velocities_rad_s.assign(3, spin);
  spec.angular_velocities_rad_s[1] += Vec3(0, 0, 5e8);
  dem::NeckSetup necks;
  necks.params.model = model;
  necks.params.bonded = test::undamped(test::set_a_neck());
  necks.necks = {{0, 1, 1.0}, {1, 2, 1.0}};  // E_crit 1 J: never breaks
  spec.necks = necks;
  spec.dt_s = dt;
  return spec;
}

// Runs each spec at dt and dt/2 and averages the traces.
void expect_second_order(const std::vector<dem::SimulationSpec>& coarse, const std::vector<dem::SimulationSpec>& fine,
                         int steps) {
  EnergyTrace a, b;
  for (std::size_t k = 0; k < coarse.size(); ++k) {
    const EnergyTrace ta = trace(coarse[k], steps);
    const EnergyTrace tb = trace(fine[k], 2 * steps);
    a.mean_error += ta.mean_error / static_cast<double>(coarse.size());
    b.mean_error += tb.mean_error / static_cast<double>(coarse.size());
    a.momentum_error = std::max({a.momentum_error, ta.momentum_error, tb.momentum_error});
    a.angular_error = std::max({a.angular_error, ta.angular_error, tb.angular_error});
  }
  std::cout << "mean energy error " << a.mean_error << " -> " << b.mean_error << ", momentum " << a.momentum_error
            << ", angular momentum " << a.angular_error << "\n";
  // Velocity Verlet: energy error ~ dt^2, halving dt divides it by about 4.
  // The mean over the steps in contact is used (Verlet's bounded O(dt^2)
  // oscillation), and collisions are averaged over where the step falls when
  // the contact opens: the kink of the force there adds an error of a
  // different order whose size depends on that phase.
  const double ratio = a.mean_error / b.mean_error;
  EXPECT_GT(ratio, 3.5) << "ratio of mean energy errors";
  EXPECT_LT(ratio, 4.5) << "ratio of mean energy errors";
  EXPECT_LT(a.momentum_error, 1e-10);
  EXPECT_LT(a.angular_error, 1e-10);
}

}  // namespace

TEST(Energy, UndampedObliqueCollisionIsSecondOrderAndConservesMomentum) {
  std::vector<dem::SimulationSpec> coarse, fine;
  for (int k = 0; k < 8; ++k) {
    coarse.push_back(collision(2e-15, k / 8.0));
    fine.push_back(collision(1e-15, k / 8.0));
  }
  expect_second_order(coarse, fine, 5000);  // 10 ps: through the contact
}

TEST(Energy, SpinningBondedTrimerIsSecondOrderAndConservesMomentum) {
  expect_second_order({trimer(dem::NeckModelKind::BondedContact, 2e-15)},
                      {trimer(dem::NeckModelKind::BondedContact, 1e-15)}, 20000);
}

TEST(Energy, SpinningConnectorTrimerIsSecondOrderAndConservesMomentum) {
  expect_second_order({trimer(dem::NeckModelKind::ConnectorSprings, 2e-15)},
                      {trimer(dem::NeckModelKind::ConnectorSprings, 1e-15)}, 20000);
}

// No secular drift over 1e5 steps: the error in the last tenth of the run is
// no larger than in the first tenth (a bounded, oscillating error).
TEST(Energy, NoSecularDriftOver1e5Steps) {
  for (auto model : {dem::NeckModelKind::BondedContact, dem::NeckModelKind::ConnectorSprings}) {
    const EnergyTrace t = trace(trimer(model, 5e-15), 100000);
    std::cout << "energy error first tenth " << t.first_tenth << ", last tenth " << t.last_tenth << "\n";
    EXPECT_LE(t.last_tenth, 1.05 * t.first_tenth);
    EXPECT_LT(t.max_error, 1e-3);
  }
}
