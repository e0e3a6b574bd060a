// Pair list: the cell-grid search against brute force, the forces of a whole
// aggregate against an all-pairs loop (issue test 8), rebuilds and history.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "reference_sets.hpp"
#include "sootfit/dem/contact_law.hpp"
#include "sootfit/dem/pair_list.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/dem/simulation.hpp"
#include "sootfit/io/aggregate_io.hpp"

using namespace sootfit;
using dem::PairIndex;
using dem::Vec3;

namespace {

constexpr double kR = test::kRadius;

// Every pair closer than range, by the same comparison as pairs_within, sorted.
std::vector<PairIndex> brute_force_pairs(const std::vector<Vec3>& x, double range) {
  std::vector<PairIndex> pairs;
  for (int i = 0; i < static_cast<int>(x.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(x.size()); ++j)
      if ((x[i] - x[j]).squaredNorm() < range * range) pairs.emplace_back(i, j);
  return pairs;
}

Vec3 uniform_in_box(Random& rng, double side) {
  return side * Vec3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
}

std::vector<Vec3> random_points(std::size_t n, double side, std::uint64_t seed) {
  Random rng(seed);
  std::vector<Vec3> x;
  for (std::size_t k = 0; k < n; ++k) x.push_back(uniform_in_box(rng, side));
  return x;
}

// A shipped aggregate (data/aggregates, Mackowski format).
std::vector<Vec3> read_mackowski(const std::string& name) {
  return io::read_aggregate(SOOTFIT_SOURCE_DIR "/data/aggregates/" + name, io::AggregateFormat::Mackowski, kR)
      .positions_m;
}

double max_norm(const std::vector<Vec3>& v) {
  double m = 0.0;
  for (const Vec3& a : v) m = std::max(m, a.norm());
  return m;
}

}  // namespace

TEST(PairList, PairsWithinMatchesBruteForceOnRandomPoints) {
  // Expected: exactly the brute-force list (same pairs, same order).
  const double range = 1.0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const std::vector<Vec3> x = random_points(400, 8.0, seed);  // ~0.8 neighbours per unit ball
    const std::vector<PairIndex> expected = brute_force_pairs(x, range);
    ASSERT_GT(expected.size(), 50u);
    EXPECT_EQ(dem::pairs_within(x, range), expected) << "seed " << seed;
  }
  // A flat set (zero extent in z) and a set on a line.
  std::vector<Vec3> flat = random_points(200, 6.0, 4);
  for (Vec3& p : flat) p.z() = 0.0;
  EXPECT_EQ(dem::pairs_within(flat, range), brute_force_pairs(flat, range));
  std::vector<Vec3> line = random_points(100, 30.0, 5);
  for (Vec3& p : line) p.y() = p.z() = 0.0;
  EXPECT_EQ(dem::pairs_within(line, range), brute_force_pairs(line, range));
}

TEST(PairList, PairsWithinMatchesBruteForceOnSparseClusters) {
  // 40 tight clusters of 3 points scattered over a box 1e4 ranges wide: a grid
  // of range-sized cells would have 1e12 cells, so the cell size gets capped.
  // Expected: still exactly the brute-force list.
  Random rng(7);
  std::vector<Vec3> x;
  for (int c = 0; c < 40; ++c) {
    const Vec3 centre = uniform_in_box(rng, 1e4);
    for (int k = 0; k < 3; ++k) x.push_back(centre + uniform_in_box(rng, 1.0));
  }
  const std::vector<PairIndex> expected = brute_force_pairs(x, 1.0);
  ASSERT_GT(expected.size(), 40u);
  EXPECT_EQ(dem::pairs_within(x, 1.0), expected);
}

TEST(PairList, PairsWithinEdgeCases) {
  // Expected: no pairs for 0 and 1 particle; for 2, the pair iff closer than the range (strictly).
  EXPECT_TRUE(dem::pairs_within({}, 1.0).empty());
  EXPECT_TRUE(dem::pairs_within({Vec3(1, 2, 3)}, 1.0).empty());
  EXPECT_EQ(dem::pairs_within({Vec3(0, 0, 0), Vec3(0.5, 0, 0)}, 1.0), (std::vector<PairIndex>{{0, 1}}));
  EXPECT_TRUE(dem::pairs_within({Vec3(0, 0, 0), Vec3(1.5, 0, 0)}, 1.0).empty());
  EXPECT_TRUE(dem::pairs_within({Vec3(0, 0, 0), Vec3(1.0, 0, 0)}, 1.0).empty());
  EXPECT_EQ(dem::pairs_within({Vec3(0, 0, 0), Vec3(0, 0, 0)}, 1.0), (std::vector<PairIndex>{{0, 1}}));
}

TEST(PairList, AggregateForcesMatchAllPairsLoop) {
  // Issue test 8: forces and torques of Simulation's evaluation at
  // construction (fresh histories, hist_dt = 0) against an O(N^2) loop over
  // every pair with gap < cut-off. Expected: equal to round-off, 1e-12 of the
  // largest force (torque); the summation orders agree, so in practice bitwise.
  std::vector<Vec3> x = read_mackowski("fractal_N300_seed1.txt");
  ASSERT_EQ(x.size(), 300u);
  Random rng(2024);
  std::vector<Vec3> v, w;
  for (Vec3& p : x) {
    p += 0.01 * kR * uniform_in_box(rng, 1.0);  // up to +-0.5 % of R per coordinate
    v.push_back(2.0 * uniform_in_box(rng, 1.0));             // up to +-1 m/s
    w.push_back(2.0 / kR * uniform_in_box(rng, 1.0));        // up to +-1 m/s at the surface
  }
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  spec.positions_m = x;
  spec.velocities_m_s = v;
  spec.angular_velocities_rad_s = w;
  spec.contact = test::set_a_contact();
  spec.hamaker = test::set_a_hamaker();  // A = 1e-19 J, h0 = 1 nm, cut-off gap 14 nm
  spec.skin_m = 0.01 * kR;
  dem::Simulation sim(spec);

  std::vector<Vec3> f(x.size(), Vec3::Zero()), tau(x.size(), Vec3::Zero());
  int contacts = 0, attractions = 0;
  for (int i = 0; i < static_cast<int>(x.size()); ++i) {
    for (int j = i + 1; j < static_cast<int>(x.size()); ++j) {
      const Vec3 d = x[i] - x[j];
      const double dist = d.norm();
      const double gap = dist - 2.0 * kR;
      if (!(gap < spec.hamaker->cutoff_gap_m)) continue;
      Vec3 f_i = Vec3::Zero();
      if (gap < 0.0) {
        dem::ContactHistory fresh;
        const dem::ContactForce cf = dem::contact_force<true>(
            *spec.contact, dem::sphere_pair_contact(d, dist, kR, v[i], v[j], w[i], w[j]), fresh, 0.0);
        f_i += cf.force_i;
        tau[i] += cf.torque_i;
        tau[j] += cf.torque_j;
        ++contacts;
      }
      f_i -= spec.hamaker->attraction(kR, gap) / dist * d;
      ++attractions;
      f[i] += f_i;
      f[j] -= f_i;
    }
  }
  std::printf("[ measured ] N300: %d overlapping pairs, %d pairs inside the Hamaker cut-off\n", contacts,
              attractions);
  ASSERT_GT(contacts, 50);

  const double f_tol = 1e-12 * max_norm(f);
  const double tau_tol = 1e-12 * max_norm(tau);
  double df = 0.0, dtau = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_LE((sim.state().f[i] - f[i]).norm(), f_tol) << "force on particle " << i;
    EXPECT_LE((sim.state().tau[i] - tau[i]).norm(), tau_tol) << "torque on particle " << i;
    df = std::max(df, (sim.state().f[i] - f[i]).norm());
    dtau = std::max(dtau, (sim.state().tau[i] - tau[i]).norm());
  }
  std::printf("[ measured ] largest force %.3e N, deviation %.3e N; largest torque %.3e N m, deviation %.3e N m\n",
              max_norm(f), df, max_norm(tau), dtau);

  // A skin of R/100 forces rebuilds. Expected: after every step the list holds
  // every pair closer than the cut-off range 2R + 14 nm at the current positions.
  const double range = sim.pair_list()->cutoff();
  EXPECT_DOUBLE_EQ(range, 2.0 * kR + spec.hamaker->cutoff_gap_m);
  for (int s = 0; s < 300; ++s) {
    sim.step();
    std::vector<PairIndex> listed;
    for (const dem::PairEntry& e : sim.pair_list()->entries()) listed.emplace_back(e.i, e.j);
    const std::vector<PairIndex> needed = dem::pairs_within(sim.state().x, range);
    EXPECT_TRUE(std::includes(listed.begin(), listed.end(), needed.begin(), needed.end())) << "step " << s + 1;
  }
  std::printf("[ measured ] pair-list builds in 300 steps: %llu\n",
              static_cast<unsigned long long>(sim.pair_list()->builds()));
  EXPECT_GT(sim.pair_list()->builds(), 1u);
}

TEST(PairList, BuildKeepsHistoryOfSurvivingPairsOnly) {
  dem::PairList list(1.0, 0.1);  // pairs within 1.1
  std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(0.5, 0, 0), Vec3(5, 0, 0)};
  list.build(x, {});
  ASSERT_EQ(list.entries().size(), 1u);
  list.entries()[0].history.xi_t = Vec3(1, 2, 3);
  list.entries()[0].history_active = true;

  // Particle 2 joins: (0, 1) keeps its history, the new pairs start fresh.
  x[2] = Vec3(0.8, 0, 0);
  list.build(x, {{1, 2}});
  ASSERT_EQ(list.entries().size(), 3u);
  const dem::PairEntry& kept = list.entries()[0];
  EXPECT_EQ(PairIndex(kept.i, kept.j), PairIndex(0, 1));
  EXPECT_EQ(kept.history.xi_t, Vec3(1, 2, 3));
  EXPECT_TRUE(kept.history_active);
  EXPECT_FALSE(kept.bonded);
  for (std::size_t k = 1; k < 3; ++k) {
    EXPECT_EQ(list.entries()[k].history.xi_t, Vec3::Zero());
    EXPECT_FALSE(list.entries()[k].history_active);
  }
  EXPECT_TRUE(list.entries()[2].bonded);  // (1, 2)

  // Particle 1 leaves and comes back: (0, 1) was dropped, so its history is gone.
  x[1] = Vec3(10, 0, 0);
  list.build(x, {});
  ASSERT_EQ(list.entries().size(), 1u);  // only (0, 2)
  x[1] = Vec3(0.5, 0, 0);
  list.build(x, {});
  ASSERT_EQ(list.entries().size(), 3u);
  EXPECT_EQ(list.entries()[0].history.xi_t, Vec3::Zero());
  EXPECT_FALSE(list.entries()[0].history_active);
  EXPECT_EQ(list.builds(), 4u);
}
