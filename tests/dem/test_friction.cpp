// Sliding, rolling and torsion history springs (issue test 4).
#include <gtest/gtest.h>

#include <cmath>

#include "reference_sets.hpp"
#include "sootfit/dem/contact_law.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

constexpr double R = test::kRadius;

// A sphere resting on the plane z = 0 with the given overlap, moving at v and
// spinning at w.
dem::ContactPoint on_plane(double overlap, const Vec3& v, const Vec3& w) {
  return dem::sphere_surface_contact(Vec3::UnitZ(), -overlap, R, v, w, Vec3::Zero());
}

dem::ContactParams sliding_only(double mu) {
  dem::ContactParams p;
  p.k_n = 1e4;
  p.sliding = {1e4, 0.0, mu, 0.8};  // dynamic friction 0.8 of static
  return p;
}

}  // namespace

// Dragged at 1 m/s along x under a load f_n = k_n delta = 1e-8 N: the spring
// loads as -k_t x while k_t x <= mu f_n, then the sphere slides. With phi = 1
// it slides at exactly mu f_n; with phi = 0.8 the spring is reset to the
// dynamic force and reloads (stick-slip), always within [phi mu f_n, mu f_n].
TEST(Friction, DraggedSphereNeverExceedsCoulombAndSticksBelowIt) {
  for (double phi : {1.0, 0.8}) {
    const double mu = 0.5;
    dem::ContactParams p = sliding_only(mu);
    p.sliding.phi = phi;
    const double overlap = 1e-12;
    const double f_n = p.k_n * overlap;
    const double dt = 1e-15;
    dem::ContactHistory h;
    bool slipped = false;
    for (int s = 1; s <= 4000; ++s) {
      const dem::ContactForce cf = dem::contact_force<true>(p, on_plane(overlap, Vec3(1, 0, 0), Vec3::Zero()), h, dt);
      const double f_t = std::abs(cf.force_i.x());
      ASSERT_LE(f_t, mu * f_n * (1 + 1e-12)) << "step " << s;
      const double travelled = s * dt;  // m
      if (!slipped && p.sliding.k * travelled <= mu * f_n) {
        // sticking: the force is exactly the spring, -k_t x
        EXPECT_NEAR(cf.force_i.x(), -p.sliding.k * travelled, 1e-12 * f_n);
      } else {
        slipped = true;
        EXPECT_GE(f_t, phi * mu * f_n * (1 - 1e-12));
        if (phi == 1.0) EXPECT_NEAR(f_t, mu * f_n, 1e-12 * f_n);
      }
      EXPECT_NEAR(cf.force_i.z(), f_n, 1e-12 * f_n);
    }
    EXPECT_TRUE(slipped);
  }
}

// A tensile normal force (f_n < 0, possible with damping while separating)
// gives no friction at all: the limit is mu max(f_n, 0).
TEST(Friction, TensileNormalForceGivesNoFriction) {
  dem::ContactParams p = sliding_only(0.5);
  p.gamma_n = 1e-8;
  dem::ContactHistory h;
  h.xi_t = Vec3(1e-12, 0, 0);
  // separating fast: f_n = k delta + gamma v_n = 1e4*1e-13 - 1e-8*10 < 0
  const dem::ContactForce cf =
      dem::contact_force<true>(p, on_plane(1e-13, Vec3(0.5, 0, 10.0), Vec3::Zero()), h, 1e-15);
  ASSERT_LT(cf.normal_force, 0.0);
  EXPECT_EQ(cf.force_i.x(), 0.0);
  EXPECT_EQ(cf.force_i.y(), 0.0);
}

// Rolling by theta about y: xi_r = a theta, restoring torque k_r a^2 theta
// (a = R - delta). Torsion by theta about n: torque k_o R^2 theta.
TEST(Friction, RollingAndTorsionSpringsGiveTheExpectedTorques) {
  dem::ContactParams p;
  p.k_n = 1e4;
  p.rolling = {1e4, 0.0, 10.0, 1.0};
  p.torsion = {2e4, 0.0, 10.0, 1.0};
  const double overlap = 1e-11;
  const double a = R - overlap;
  const double theta = 1e-4, dt = 1e-15;
  const int steps = 100;
  dem::ContactHistory roll, twist;
  dem::ContactForce cr, ct;
  for (int s = 0; s < steps; ++s) {
    cr = dem::contact_force<true>(p, on_plane(overlap, Vec3::Zero(), Vec3(0, theta / (steps * dt), 0)), roll, dt);
    ct = dem::contact_force<true>(p, on_plane(overlap, Vec3::Zero(), Vec3(0, 0, theta / (steps * dt))), twist, dt);
  }
  EXPECT_NEAR(cr.torque_i.y() / (-p.rolling.k * a * a * theta), 1.0, 1e-9);
  EXPECT_NEAR(cr.torque_i.x(), 0.0, 1e-12 * std::abs(cr.torque_i.y()));
  EXPECT_NEAR(ct.torque_i.z() / (-p.torsion.k * R * R * theta), 1.0, 1e-9);
  EXPECT_EQ(cr.force_i.x(), 0.0);  // rolling and torsion act only through torques
  EXPECT_EQ(ct.force_i.y(), 0.0);
}

// The torsion spring is a twist about n: tilting n by 1e-9 rad per step (a
// million times) leaves the torque along n with its magnitude; twisting back
// and forth returns the spring to where it was instead of growing it.
TEST(Friction, TorsionSpringStaysAlongNormalAndDoesNotGrow) {
  dem::ContactParams p;
  p.k_n = 1e4;
  p.torsion = {1e4, 0.0, 10.0, 1.0};
  dem::ContactHistory h;
  h.xi_o = 1e-12;
  const double twist_torque = p.torsion.k * h.xi_o * R;
  for (int s = 0; s < 1000000; s += 1000) {
    const double angle = 1e-9 * s;
    const Vec3 n(std::sin(angle), 0.0, std::cos(angle));
    const dem::ContactPoint c =
        dem::sphere_surface_contact(n, -1e-11, R, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
    const dem::ContactForce cf = dem::contact_force<true>(p, c, h, 1e-15);
    EXPECT_LT(cf.torque_i.cross(n).norm(), 1e-12 * twist_torque);
    EXPECT_NEAR(cf.torque_i.dot(n), -twist_torque, 1e-12 * twist_torque);
  }
  const double start = h.xi_o;
  for (int cycle = 0; cycle < 100; ++cycle) {
    for (int s = 0; s < 200; ++s) {
      const double w = (s < 100 ? 1.0 : -1.0) * 1e9;
      const dem::ContactPoint c = on_plane(1e-11, Vec3::Zero(), Vec3(0, 0, w));
      dem::contact_force<true>(p, c, h, 1e-15);
    }
  }
  EXPECT_NEAR(h.xi_o, start, 1e-12 * std::abs(start) + 1e-25);
}

// A spring loaded beyond the Coulomb limit slips: the force is the dynamic
// limit and the spring is reset to hold exactly that force.
TEST(Friction, SlipResetsSpringToTheCoulombForce) {
  const dem::ContactParams p = sliding_only(0.5);
  const double overlap = 1e-12, f_n = p.k_n * overlap;
  dem::ContactHistory h;
  h.xi_t = Vec3(1e-9, 0, 0);  // far beyond the Coulomb limit
  const dem::ContactForce cf = dem::contact_force<true>(p, on_plane(overlap, Vec3::Zero(), Vec3::Zero()), h, 1e-15);
  // slipping: f = F_d f0/|f0| and xi = -f / k (no damping)
  EXPECT_NEAR(cf.force_i.x(), -p.sliding.phi * 0.5 * f_n, 1e-15 * f_n);
  EXPECT_NEAR(h.xi_t.x(), p.sliding.phi * 0.5 * f_n / p.sliding.k, 1e-27);
}
