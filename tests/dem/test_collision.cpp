// Head-on collision of two set-A spheres, contact only (issue test 1).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "reference_sets.hpp"
#include "sootfit/dem/simulation.hpp"

using namespace sootfit;
using dem::Vec3;

TEST(Collision, HeadOnRestitutionAndContactTimeMatchTheDampedOscillator) {
  const dem::ParticleProperties particles = test::set_a_particles();
  const dem::ContactParams contact = test::set_a_contact();
  const double m_eff = 0.5 * particles.mass_kg();
  const double w0 = std::sqrt(contact.k_n / m_eff);
  const double zeta = contact.gamma_n / (2.0 * std::sqrt(contact.k_n * m_eff));
  // physics.md section 10: zeta = 0.25 and e = exp(-pi zeta / sqrt(1 - zeta^2)) = 0.44 for set A.
  const double e_expected = std::exp(-std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));
  const double t_expected = std::numbers::pi / (w0 * std::sqrt(1.0 - zeta * zeta));
  ASSERT_NEAR(zeta, 0.25, 0.01);
  ASSERT_NEAR(e_expected, 0.44, 0.005);

  const double v = 0.5;  // m/s each, towards each other
  dem::SimulationSpec spec;
  spec.particles = particles;
  spec.positions_m = {Vec3(-test::kRadius - 1e-12, 0, 0), Vec3(test::kRadius + 1e-12, 0, 0)};
  spec.velocities_m_s = {Vec3(v, 0, 0), Vec3(-v, 0, 0)};
  spec.contact = contact;
  spec.dt_s = t_expected / 2000.0;
  dem::Simulation sim(spec);

  double t_first = -1.0;
  double t_last = -1.0;
  for (int step = 0; step < 20000; ++step) {
    sim.step();
    const double overlap = 2.0 * test::kRadius - (sim.state().x[1] - sim.state().x[0]).norm();
    if (overlap > 0.0) {
      if (t_first < 0.0) t_first = sim.time_s();
      t_last = sim.time_s();
    } else if (t_last > 0.0) {
      break;
    }
  }
  const double v_after = sim.state().v[1].x() - sim.state().v[0].x();
  const double restitution = v_after / (2.0 * v);
  EXPECT_NEAR(restitution / e_expected, 1.0, 0.01) << "restitution " << restitution;
  EXPECT_NEAR((t_last - t_first) / t_expected, 1.0, 0.02) << "contact time " << (t_last - t_first);
}
