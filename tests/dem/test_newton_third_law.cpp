// Newton's third law and angular momentum balance of every pair interaction:
// f_j = -f_i and sum over the pair of (x_k x f_k + tau_k) = 0 (physics.md
// section 3: "torques follow from the same contact point"). Expected: both to
// round-off, 1e-12 of (force scale x lever), the lever being the largest
// distance of a centre from the origin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include "reference_sets.hpp"
#include "sootfit/dem/contact_law.hpp"
#include "sootfit/dem/necks.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/dem/simulation.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

constexpr double kR = test::kRadius;

Vec3 random_vector(Random& rng, double scale) {
  return scale * Vec3(2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0);
}

Vec3 random_unit(Random& rng) {
  for (;;) {
    const Vec3 u = random_vector(rng, 1.0);
    if (u.norm() > 0.1 && u.norm() < 1.0) return u.normalized();
  }
}

// Two particles: i at a random point a few R from the origin, j at distance
// `dist` from it in a random direction, with random velocities and spins.
dem::ParticleState random_pair(Random& rng, double dist, double speed = 1.0) {
  const Vec3 xi = random_vector(rng, 5.0 * kR);
  dem::ParticleState s({xi, xi - dist * random_unit(rng)});
  for (int k = 0; k < 2; ++k) {
    s.v[k] = random_vector(rng, speed);       // m/s
    s.w[k] = random_vector(rng, speed / kR);  // rad/s: ~speed at the surface
  }
  return s;
}

// Checks f_1 = -f_0 and the total torque about the origin; `what` names the case.
void expect_balanced(const std::vector<Vec3>& x, const std::vector<Vec3>& f, const std::vector<Vec3>& tau,
                     const char* what) {
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  double f_scale = 0.0, lever = 0.0, tau_scale = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    force += f[k];
    torque += x[k].cross(f[k]) + tau[k];
    f_scale = std::max(f_scale, f[k].norm());
    lever = std::max(lever, x[k].norm());
    tau_scale = std::max(tau_scale, tau[k].norm());
  }
  ASSERT_GT(f_scale, 0.0) << what;
  EXPECT_LE(force.norm(), 1e-12 * f_scale) << what;
  EXPECT_LE(torque.norm(), 1e-12 * std::max(f_scale * lever, tau_scale))
      << what << ": torque imbalance " << torque.norm() << " N m against f*lever " << f_scale * lever;
}

// Evaluates a neck model on s `steps` times, moving the particles rigidly
// with their velocities between calls, and checks the balance each time.
void check_neck_model(dem::NeckModel& model, dem::ParticleState& s, double dt, int steps, const char* what) {
  for (int step = 0; step < steps; ++step) {
    for (std::size_t k = 0; k < s.size(); ++k) {
      s.f[k].setZero();
      s.tau[k].setZero();
    }
    model.add_forces(s, dt, {});
    EXPECT_EQ(s.f[1], Vec3(-s.f[0])) << what;  // applied as +f and -f to zeroed accumulators
    expect_balanced(s.x, s.f, s.tau, what);
    for (std::size_t k = 0; k < s.size(); ++k) {
      s.x[k] += dt * s.v[k];
      const double angle = s.w[k].norm() * dt;
      s.q[k] = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, s.w[k].normalized())) * s.q[k]).normalized();
    }
  }
}

}  // namespace

TEST(NewtonThirdLaw, FrictionalContactWithLoadedHistorySprings) {
  // A random pair overlapping by 1 % of R, all modes of set A, random
  // velocities; the history springs are loaded over 20 calls with hist_dt > 0.
  // At 1 m/s the springs stick; at 100 m/s they reach the Coulomb limits and slip.
  Random rng(3);
  const dem::ContactParams p = test::set_a_contact();
  for (int trial = 0; trial < 6; ++trial) {
    dem::ParticleState s = random_pair(rng, 2.0 * kR - 0.01 * kR, trial % 2 == 0 ? 1.0 : 100.0);
    dem::ContactHistory h;
    const double dt = 2e-13;
    for (int step = 0; step < 20; ++step) {
      const Vec3 d = s.x[0] - s.x[1];
      const dem::ContactPoint c = dem::sphere_pair_contact(d, d.norm(), kR, s.v[0], s.v[1], s.w[0], s.w[1]);
      const dem::ContactForce cf = dem::contact_force<true>(p, c, h, dt);
      expect_balanced(s.x, {cf.force_i, Vec3(-cf.force_i)}, {cf.torque_i, cf.torque_j}, "frictional contact");
      for (int k = 0; k < 2; ++k) s.x[k] += dt * s.v[k];
    }
    EXPECT_GT(h.xi_t.norm(), 0.0);
    EXPECT_GT(h.xi_r.norm(), 0.0);
    EXPECT_NE(h.xi_o, 0.0);
  }
}

TEST(NewtonThirdLaw, BondedContactNeck) {
  // A set-A bonded neck stretched by 1 % of R (tension), random motion, 20 calls with hist_dt > 0.
  Random rng(5);
  dem::ParticleState s = random_pair(rng, 2.0 * kR + 0.01 * kR);
  dem::NeckParams params{dem::NeckModelKind::BondedContact, test::set_a_neck()};
  auto model = dem::NeckModel::create(params, {{0, 1, 1e300}}, s, kR);
  check_neck_model(*model, s, 1e-13, 20, "bonded-contact neck");
}

TEST(NewtonThirdLaw, ConnectorSpringNeckElastic) {
  // Connector springs without damping on rotated particles: the neck is made
  // at touching, then the particles are turned and moved so all five springs stretch.
  Random rng(7);
  dem::ParticleState s = random_pair(rng, 2.0 * kR);
  for (int k = 0; k < 2; ++k) s.q[k] = Eigen::Quaterniond(Eigen::AngleAxisd(rng.uniform() * 3.0, random_unit(rng)));
  dem::NeckParams params{dem::NeckModelKind::ConnectorSprings, {}};
  params.bonded.k_n = 1e5;
  auto model = dem::NeckModel::create(params, {{0, 1, 1e300}}, s, kR);
  for (int k = 0; k < 2; ++k) {
    s.x[k] += random_vector(rng, 0.01 * kR);
    s.q[k] = Eigen::Quaterniond(Eigen::AngleAxisd(0.05, random_unit(rng))) * s.q[k];
  }
  check_neck_model(*model, s, 1e-13, 20, "connector-spring neck, elastic");
}

TEST(NewtonThirdLaw, ConnectorSpringNeckDamped) {
  // Same scene as the elastic case, with set-A neck damping gamma = 1.25e-7
  // kg/s and moving particles. Every dashpot acts along its own spring, so
  // the force pairs are central and the torque about the origin vanishes.
  // (A centre dashpot on the full relative velocity would leave the net
  // torque -gamma d x v_rel, about 1e-5 of the scale here.)
  Random rng(7);
  dem::ParticleState s = random_pair(rng, 2.0 * kR);
  for (int k = 0; k < 2; ++k) s.q[k] = Eigen::Quaterniond(Eigen::AngleAxisd(rng.uniform() * 3.0, random_unit(rng)));
  dem::NeckParams params{dem::NeckModelKind::ConnectorSprings, {}};
  params.bonded.k_n = 1e5;
  params.bonded.gamma_n = 1.25e-7;
  auto model = dem::NeckModel::create(params, {{0, 1, 1e300}}, s, kR);
  for (int k = 0; k < 2; ++k) {
    s.x[k] += random_vector(rng, 0.01 * kR);
    s.q[k] = Eigen::Quaterniond(Eigen::AngleAxisd(0.05, random_unit(rng))) * s.q[k];
  }
  check_neck_model(*model, s, 1e-13, 1, "connector-spring neck, damped");
}

TEST(NewtonThirdLaw, HamakerPairInSimulation) {
  // Two particles 3 nm apart (no contact), Hamaker only, with random spins:
  // expected f_0 + f_1 = 0 and no net torque, after construction and for 50 steps.
  Random rng(9);
  dem::ParticleState pair = random_pair(rng, 2.0 * kR + 3e-9);
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  spec.positions_m = pair.x;
  spec.velocities_m_s = {Vec3::Zero(), Vec3::Zero()};
  spec.angular_velocities_rad_s = pair.w;
  spec.hamaker = test::set_a_hamaker();
  spec.dt_s = 5e-14;
  dem::Simulation sim(spec);
  for (int step = 0; step <= 50; ++step) {
    if (step > 0) sim.step();
    expect_balanced(sim.state().x, sim.state().f, sim.state().tau, "Hamaker pair");
  }
  // And with contact too: the same pair pushed into a 1 % overlap, moving.
  dem::ParticleState touching = random_pair(rng, 2.0 * kR - 0.01 * kR);
  spec.positions_m = touching.x;
  spec.velocities_m_s = touching.v;
  spec.angular_velocities_rad_s = touching.w;
  spec.contact = test::set_a_contact();
  spec.dt_s = 0.0;
  dem::Simulation both(spec);
  for (int step = 0; step <= 50; ++step) {
    if (step > 0) both.step();
    expect_balanced(both.state().x, both.state().f, both.state().tau, "contact + Hamaker pair");
  }
}
