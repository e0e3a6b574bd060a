// Issue test 9: the same scene run twice gives bitwise-identical results.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "reference_sets.hpp"
#include "sootfit/dem/neck_graph.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/dem/simulation.hpp"
#include "sootfit/io/aggregate_io.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

constexpr double kR = test::kRadius;

// The shipped 50-particle fractal aggregate (data/aggregates) with a bonded
// neck on every edge of its neck graph (set A neck, E_crit ~ Normal(4e-20,
// 2e-20) J so that some break), set-A contact and Hamaker, a substrate under
// the lowest particle, and random velocities up to +-5 m/s per component
// drawn from `seed`.
dem::SimulationSpec scene(std::uint64_t seed) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  spec.positions_m =
      io::read_aggregate(SOOTFIT_SOURCE_DIR "/data/aggregates/fractal_N50_seed1.txt", io::AggregateFormat::Mackowski, kR)
          .positions_m;
  Random rng(seed);
  for (std::size_t k = 0; k < spec.positions_m.size(); ++k) {
    spec.velocities_m_s.push_back(10.0 * Vec3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5));
    spec.angular_velocities_rad_s.push_back(Vec3::Zero());
  }
  spec.contact = test::set_a_contact();
  spec.hamaker = test::set_a_hamaker();
  dem::ECritSpec e_crit{dem::ECritSpec::Kind::Normal, 4e-20, 2e-20, seed};
  const dem::NeckGraph graph = dem::build_neck_graph(spec.positions_m, kR, 1e-9);
  spec.necks = dem::NeckSetup{{dem::NeckModelKind::BondedContact, test::set_a_neck()},
                              dem::make_necks(graph.pairs, e_crit)};
  double z_min = spec.positions_m[0].z();
  for (const Vec3& p : spec.positions_m) z_min = std::min(z_min, p.z());
  dem::SubstrateParams substrate;
  substrate.z_m = z_min - kR;
  substrate.contact = test::set_a_contact();
  substrate.hamaker = dem::HamakerLaw{1e-19, 1e-9, kR, dem::HamakerGeometry::SpherePlane};
  spec.substrate = substrate;
  return spec;
}

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

}  // namespace

TEST(Determinism, SameSceneTwiceIsBitwiseIdentical) {
  // Expected: identical bytes of x, v, w and q after 2000 steps, and the same
  // break events (time, pair, energy compared with ==).
  dem::Simulation a(scene(77));
  dem::Simulation b(scene(77));
  ASSERT_EQ(a.state().size(), 50u);
  ASSERT_EQ(a.necks()->necks().size(), 49u);
  a.run(2000);
  b.run(2000);

  EXPECT_TRUE(same_bytes(a.state().x, b.state().x));
  EXPECT_TRUE(same_bytes(a.state().v, b.state().v));
  EXPECT_TRUE(same_bytes(a.state().w, b.state().w));
  EXPECT_TRUE(same_bytes(a.state().q, b.state().q));
  ASSERT_EQ(a.breaks().size(), b.breaks().size());
  for (std::size_t k = 0; k < a.breaks().size(); ++k) {
    EXPECT_EQ(a.breaks()[k].time_s, b.breaks()[k].time_s);
    EXPECT_EQ(a.breaks()[k].i, b.breaks()[k].i);
    EXPECT_EQ(a.breaks()[k].j, b.breaks()[k].j);
    EXPECT_EQ(a.breaks()[k].energy_J, b.breaks()[k].energy_J);
  }
  std::printf("[ measured ] dt %.3e s, %zu of 49 necks broke in 2000 steps\n", a.dt_s(), a.breaks().size());
  // The scene must exercise breaking, and not break everything.
  EXPECT_GT(a.breaks().size(), 0u);
  EXPECT_LT(a.breaks().size(), 49u);
}
