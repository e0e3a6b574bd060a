// The bonded-neck force loop (structure of arrays, vectorised; issue 18)
// against the contact law it implements: contact_force<M, false> of
// contact_law.hpp with the geometry of sphere_pair_contact and the normal
// spring about the rest length, evaluated neck by neck as the loop did before.
// The two differ in the order of floating-point operations only, so they
// agree to rounding: forces, torques and history springs within 1e-12 of
// their size, step after step.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "reference_sets.hpp"
#include "sootfit/dem/neck_models.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

constexpr double R = test::kRadius;
constexpr double kDt = 5e-14;     // s, the benchmark step
constexpr int kPairs = 40;        // disjoint necked pairs: each particle feels one neck
constexpr double kTolerance = 1e-12;

// The previous loop: one contact_force call per neck.
struct ReferenceNecks {
  dem::ContactParams params;
  std::vector<double> rest_m;
  std::vector<dem::ContactHistory> history;

  void add_forces(dem::ParticleState& s, double hist_dt) {
    for (int k = 0; k < kPairs; ++k) {
      const int i = 2 * k, j = 2 * k + 1;
      const Vec3 d = s.x[i] - s.x[j];
      const double dist = d.norm();
      dem::ContactPoint c = dem::sphere_pair_contact(d, dist, R, s.v[i], s.v[j], s.w[i], s.w[j]);
      c.overlap = rest_m[k] - dist;
      const dem::ContactForce cf = dem::contact_force<false>(params, c, history[k], hist_dt);
      s.f[i] += cf.force_i;
      s.f[j] -= cf.force_i;
      s.tau[i] += cf.torque_i;
      s.tau[j] += cf.torque_j;
    }
  }
};

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  return Vec3(g(rng), g(rng), g(rng)).normalized();
}

// Pairs near touching (|d| within 1 % of 2R) with velocities of ~1 m/s and
// spins of ~1e8 rad/s (the contact speeds of the deposition benchmark).
dem::ParticleState random_pairs(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> x;
  for (int k = 0; k < kPairs; ++k) {
    const Vec3 centre(100 * R * k, 0, 0);
    const Vec3 half = (R * (1.0 + 0.01 * u(rng))) * random_unit(rng);
    x.push_back(centre + half);
    x.push_back(centre - half);
  }
  dem::ParticleState s(x);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.v[i] = u(rng) * random_unit(rng);
    s.w[i] = 1e8 * u(rng) * random_unit(rng);
  }
  return s;
}

void expect_close(const Vec3& got, const Vec3& want, const char* what, int step, std::size_t index) {
  EXPECT_LE((got - want).norm(), kTolerance * want.norm()) << what << " of " << index << " at step " << step;
}

void compare_over_steps(const dem::ContactParams& params) {
  std::mt19937_64 rng(18);
  dem::ParticleState s = random_pairs(rng);
  std::vector<dem::Neck> necks;
  for (int k = 0; k < kPairs; ++k) necks.push_back({2 * k, 2 * k + 1, INFINITY});
  dem::BondedContactNecks fast(params, necks, s, R, dem::NeckRestLength::AsCreated);
  ReferenceNecks ref{params, {}, std::vector<dem::ContactHistory>(kPairs)};
  for (int k = 0; k < kPairs; ++k) ref.rest_m.push_back(fast.rest_length_m(k));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int step = 0; step < 50; ++step) {
    // The pairs move and turn a little between evaluations, so that the
    // history springs build up and have to be turned into the new plane.
    for (std::size_t i = 0; i < s.size(); ++i) {
      s.x[i] += (1e-3 * R) * u(rng) * random_unit(rng);
      s.v[i] += 0.1 * u(rng) * random_unit(rng);
    }
    dem::ParticleState a = s, b = s;
    fast.add_forces(a, kDt, {});
    ref.add_forces(b, kDt);
    for (std::size_t i = 0; i < s.size(); ++i) {
      expect_close(a.f[i], b.f[i], "force", step, i);
      expect_close(a.tau[i], b.tau[i], "torque", step, i);
    }
    for (int k = 0; k < kPairs; ++k) {
      const dem::ContactHistory h = fast.history(k);
      expect_close(h.xi_t, ref.history[k].xi_t, "sliding spring", step, k);
      expect_close(h.xi_r, ref.history[k].xi_r, "rolling spring", step, k);
      EXPECT_LE(std::abs(h.xi_o - ref.history[k].xi_o), kTolerance * std::abs(ref.history[k].xi_o)) << k;
    }
  }
}

}  // namespace

TEST(NeckKernel, MatchesContactLawEveryMode) { compare_over_steps(test::set_a_neck()); }

TEST(NeckKernel, MatchesContactLawSomeModes) {
  dem::ContactParams sliding_only = test::set_a_neck();
  sliding_only.rolling.k = sliding_only.torsion.k = 0.0;
  compare_over_steps(sliding_only);
  dem::ContactParams no_sliding = test::set_a_neck();
  no_sliding.sliding.k = 0.0;
  compare_over_steps(no_sliding);
  dem::ContactParams normal_only = test::set_a_neck();
  normal_only.sliding.k = normal_only.rolling.k = normal_only.torsion.k = 0.0;
  compare_over_steps(normal_only);
}
