// Neck models: small-displacement stiffness, breaking at E_crit, and what a
// broken neck leaves behind (issue test 6).
#include <gtest/gtest.h>

#include <cmath>

#include "reference_sets.hpp"
#include "sootfit/dem/neck_models.hpp"
#include "sootfit/dem/simulation.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

constexpr double R = test::kRadius;
constexpr double k = 1e5;  // N/m, every neck spring

// Particle 1 at the origin, particle 0 touching it along +z, so the neck
// normal n (from j = 1 to i = 0) is +z; e1 = x, e2 = y span the contact plane.
dem::ParticleState touching_pair() { return dem::ParticleState({Vec3(0, 0, 2 * R), Vec3::Zero()}); }

dem::NeckParams neck_params(dem::NeckModelKind model) {
  dem::NeckParams p;
  p.model = model;
  p.bonded.k_n = k;
  p.bonded.sliding.k = k;
  p.bonded.rolling.k = k;
  p.bonded.torsion.k = k;
  return p;
}

// Moves particle 0 by dx and turns it by the rotation vector dtheta over one
// history step, then evaluates the neck: the force and torque on particle 0.
struct Response {
  Vec3 force, torque;
};
Response displace(dem::NeckModelKind model, const Vec3& dx, const Vec3& dtheta) {
  dem::ParticleState s = touching_pair();
  auto necks = dem::NeckModel::create(neck_params(model), {{0, 1, 1.0}}, s, R);
  const double h = 1.0;  // history step: velocity * h = displacement
  s.x[0] += dx;
  s.v[0] = dx / h;
  if (dtheta.norm() > 0) s.q[0] = Eigen::Quaterniond(Eigen::AngleAxisd(dtheta.norm(), dtheta.normalized()));
  s.w[0] = dtheta / h;
  necks->add_forces(s, h, {});
  return {s.f[0], s.tau[0]};
}

}  // namespace

// Bonded contact (the published model): stretch k_n,b, shear k_t,b, bending
// of one particle by theta about e1: sliding and rolling springs each give
// k R'^2 theta, and torsion k_o R^2 theta.
TEST(Necks, BondedContactSmallDisplacementStiffness) {
  const auto model = dem::NeckModelKind::BondedContact;
  const double x = 1e-13, theta = 1e-6;
  EXPECT_NEAR(displace(model, Vec3(0, 0, x), Vec3::Zero()).force.z() / (-k * x), 1.0, 1e-6);
  EXPECT_NEAR(displace(model, Vec3(x, 0, 0), Vec3::Zero()).force.x() / (-k * x), 1.0, 1e-6);
  EXPECT_NEAR(displace(model, Vec3::Zero(), Vec3(theta, 0, 0)).torque.x() / (-2 * k * R * R * theta), 1.0, 1e-6);
  EXPECT_NEAR(displace(model, Vec3::Zero(), Vec3(0, 0, theta)).torque.z() / (-k * R * R * theta), 1.0, 1e-6);
}

// Connector springs (the seed's model): stretching loads all five springs
// (5k); shear loads only the centre spring at first order (k); bending about
// e1 stretches the +-e2 springs by R theta and moves the centre point by
// R theta: energy 3/2 k R^2 theta^2, torque 3 k R^2 theta. Torsion has no
// first-order stiffness: the side springs, parallel to the axis, lengthen to
// sqrt(4R^2 + 2R^2 (1 - cos theta)), so E = 2k (that - 2R)^2 and the torque
// is its derivative, about k R^2 theta^3 / 2.
TEST(Necks, ConnectorSpringsSmallDisplacementStiffness) {
  const auto model = dem::NeckModelKind::ConnectorSprings;
  const double x = 1e-13, theta = 1e-6;
  EXPECT_NEAR(displace(model, Vec3(0, 0, x), Vec3::Zero()).force.z() / (-5 * k * x), 1.0, 1e-6);
  EXPECT_NEAR(displace(model, Vec3(x, 0, 0), Vec3::Zero()).force.x() / (-k * x), 1.0, 1e-6);
  EXPECT_NEAR(displace(model, Vec3::Zero(), Vec3(theta, 0, 0)).torque.x() / (-3 * k * R * R * theta), 1.0, 1e-6);
  const double twist = 0.05;
  const auto energy = [](double t) {
    const double stretch = std::sqrt(4 * R * R + 2 * R * R * (1 - std::cos(t))) - 2 * R;
    return 2.0 * k * stretch * stretch;
  };
  const double torque_expected = -(energy(twist * (1 + 1e-5)) - energy(twist * (1 - 1e-5))) / (2e-5 * twist);
  EXPECT_NEAR(displace(model, Vec3::Zero(), Vec3(0, 0, twist)).torque.z() / torque_expected, 1.0, 1e-6);
  EXPECT_NEAR(torque_expected / (-0.5 * k * R * R * twist * twist * twist), 1.0, 0.01);
}

namespace {

// Two necked particles pulled apart at 0.5 m/s each (no damping, no other
// interaction). Returns the break and the stretch before it.
struct PullResult {
  dem::NeckBreak event;
  double stretch_before, stretch_at_break;
};
PullResult pull_until_break(dem::NeckModelKind model, double e_crit) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  spec.positions_m = {Vec3(0, 0, 2 * R), Vec3::Zero()};
  spec.velocities_m_s = {Vec3(0, 0, 0.5), Vec3(0, 0, -0.5)};
  spec.necks = dem::NeckSetup{neck_params(model), {{0, 1, e_crit}}};
  spec.dt_s = 1e-15;
  dem::Simulation sim(spec);
  PullResult r{};
  double stretch = 0.0;
  for (int s = 0; s < 100000 && sim.breaks().empty(); ++s) {
    r.stretch_before = stretch;
    sim.step();
    stretch = (sim.state().x[0] - sim.state().x[1]).norm() - 2 * R;
  }
  EXPECT_EQ(sim.breaks().size(), 1u);
  if (!sim.breaks().empty()) r.event = sim.breaks().front();
  r.stretch_at_break = stretch;
  EXPECT_TRUE(sim.necks()->necks().empty());
  return r;
}

}  // namespace

// A neck breaks in the first step at which its stored energy 1/2 k x^2
// (x the stretch, k the stretching stiffness of the model) reaches E_crit:
// x_c = sqrt(2 E_crit / k) lies between the stretch one step before the
// break and the stretch at the break.
TEST(Necks, PulledNeckBreaksWhenHalfKx2ReachesECrit) {
  const double e_crit = 1e-21;
  for (auto [model, k_stretch] : {std::pair{dem::NeckModelKind::BondedContact, k},
                                  std::pair{dem::NeckModelKind::ConnectorSprings, 5 * k}}) {
    const PullResult r = pull_until_break(model, e_crit);
    const double x_c = std::sqrt(2 * e_crit / k_stretch);
    EXPECT_LT(r.stretch_before, x_c);
    EXPECT_GE(r.stretch_at_break, x_c);
    EXPECT_GE(r.event.energy_J, e_crit);
    EXPECT_NEAR(r.event.energy_J / (0.5 * k_stretch * r.stretch_at_break * r.stretch_at_break), 1.0, 1e-9);
    EXPECT_EQ(r.event.i, 0);
    EXPECT_EQ(r.event.j, 1);
  }
}

// After breaking, the pair is an ordinary frictional contact with Hamaker
// cohesion: from the step after the break, the run is bitwise the run of a
// scene that never had the neck, started from the same state.
TEST(Necks, BrokenNeckLeavesAFrictionalContactWithCohesion) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  // slightly overlapping, moving apart slowly enough that Hamaker pulls them back
  spec.positions_m = {Vec3(0, 0, 2 * R - 1e-12), Vec3::Zero()};
  spec.velocities_m_s = {Vec3(0.05, 0, 0.4), Vec3(-0.05, 0, -0.4)};
  spec.contact = test::set_a_contact();
  spec.hamaker = test::set_a_hamaker();
  spec.necks = dem::NeckSetup{neck_params(dem::NeckModelKind::BondedContact), {{0, 1, 1e-22}}};
  spec.dt_s = 2e-15;
  dem::Simulation necked(spec);
  while (necked.breaks().empty()) necked.step();
  necked.step();  // forces of this step no longer include the neck

  dem::SimulationSpec plain = spec;
  plain.necks.reset();
  plain.positions_m = necked.state().x;
  plain.velocities_m_s = necked.state().v;
  plain.angular_velocities_rad_s = necked.state().w;
  plain.dt_s = spec.dt_s;
  dem::Simulation free_pair(plain);
  for (int s = 0; s < 20000; ++s) {
    necked.step();
    free_pair.step();
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(necked.state().x[i], free_pair.state().x[i]);
    EXPECT_EQ(necked.state().v[i], free_pair.state().v[i]);
  }
  // Cohesion held them: they came back into contact range (gap below h0 or overlapping).
  const double gap = (necked.state().x[0] - necked.state().x[1]).norm() - 2 * R;
  EXPECT_LT(gap, 5e-9);
}
