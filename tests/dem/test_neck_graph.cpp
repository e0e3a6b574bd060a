// Neck graph: spanning forest of touching pairs (issue test 7), kept
// fractions and critical energies (physics.md section 4).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "reference_sets.hpp"
#include "sootfit/dem/neck_graph.hpp"
#include "sootfit/io/aggregate_io.hpp"

using namespace sootfit;
using dem::PairIndex;
using dem::Vec3;

namespace {

constexpr double kR = test::kRadius;
constexpr double kDCrit = 1e-9;

// Connected components of n nodes joined by `pairs`, counted independently
// of the engine (repeated label propagation).
int count_components(int n, const std::vector<PairIndex>& pairs) {
  std::vector<int> label(n);
  std::iota(label.begin(), label.end(), 0);
  for (bool changed = true; changed;) {
    changed = false;
    for (const PairIndex& p : pairs) {
      const int m = std::min(label[p.first], label[p.second]);
      if (label[p.first] != m || label[p.second] != m) changed = true;
      label[p.first] = label[p.second] = m;
    }
  }
  std::sort(label.begin(), label.end());
  return static_cast<int>(std::unique(label.begin(), label.end()) - label.begin());
}

std::vector<PairIndex> chain_pairs(int n) {
  std::vector<PairIndex> pairs;
  for (int k = 0; k < n; ++k) pairs.emplace_back(k, k + 1);
  return pairs;
}

}  // namespace

TEST(NeckGraph, FractalN150IsOneTree) {
  // Issue test 7: an aggregate made by cluster aggregation is a tree (the
  // shipped fractal_N150_seed1.txt, tunable PC + CC aggregation).
  // Expected: N - 1 = 149 necks and 1 component (physics.md section 4).
  const std::vector<Vec3> x =
      io::read_aggregate(SOOTFIT_SOURCE_DIR "/data/aggregates/fractal_N150_seed1.txt", io::AggregateFormat::Mackowski, kR)
          .positions_m;
  ASSERT_EQ(x.size(), 150u);
  const dem::NeckGraph g = dem::build_neck_graph(x, kR, kDCrit);
  std::printf("[ measured ] N150: %zu necks, %d components, %d loop-closing candidates dropped\n", g.pairs.size(),
              g.components, g.dropped_loop_closing);
  EXPECT_EQ(g.pairs.size(), 149u);
  EXPECT_EQ(g.components, 1);
  EXPECT_EQ(count_components(150, g.pairs), 1);
  EXPECT_GE(g.dropped_loop_closing, 0);
  EXPECT_TRUE(std::is_sorted(g.pairs.begin(), g.pairs.end()));
  for (const PairIndex& p : g.pairs) {
    EXPECT_LT(p.first, p.second);
    EXPECT_LT(std::abs((x[p.first] - x[p.second]).norm() - 2.0 * kR), kDCrit);
  }
}

TEST(NeckGraph, SmallGeometries) {
  // Three mutually touching spheres: 3 candidates, one closes the loop.
  // Expected: 2 necks, 1 dropped, 1 component.
  const double s = 2.0 * kR;
  const std::vector<Vec3> triangle = {Vec3(0, 0, 0), Vec3(s, 0, 0), Vec3(0.5 * s, std::sqrt(0.75) * s, 0)};
  const dem::NeckGraph t = dem::build_neck_graph(triangle, kR, kDCrit);
  EXPECT_EQ(t.pairs.size(), 2u);
  EXPECT_EQ(t.dropped_loop_closing, 1);
  EXPECT_EQ(t.components, 1);

  // A gap of 2 nm (beyond d_crit = 1 nm). Expected: no neck, 2 components.
  const dem::NeckGraph apart = dem::build_neck_graph({Vec3(0, 0, 0), Vec3(s + 2e-9, 0, 0)}, kR, kDCrit);
  EXPECT_TRUE(apart.pairs.empty());
  EXPECT_EQ(apart.components, 2);
  EXPECT_EQ(apart.dropped_loop_closing, 0);

  // An overlap of 0.5 nm (| |d| - 2R | < d_crit). Expected: one neck (0, 1).
  const dem::NeckGraph overlap = dem::build_neck_graph({Vec3(0, 0, 0), Vec3(0, 0, s - 0.5e-9)}, kR, kDCrit);
  EXPECT_EQ(overlap.pairs, (std::vector<PairIndex>{{0, 1}}));
  EXPECT_EQ(overlap.components, 1);
}

TEST(NeckGraph, KeepFraction) {
  const std::vector<PairIndex> all = chain_pairs(149);
  // Expected: round(0.95 * 149) = round(141.55) = 142 pairs, a sorted subset.
  const std::vector<PairIndex> a = dem::keep_fraction(all, 0.95, 11);
  EXPECT_EQ(a.size(), 142u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_TRUE(std::includes(all.begin(), all.end(), a.begin(), a.end()));
  // Same seed, same selection; another seed another one (the chance of the
  // same 142 of 149 is 1 / C(149, 7) ~ 1e-11).
  EXPECT_EQ(dem::keep_fraction(all, 0.95, 11), a);
  EXPECT_NE(dem::keep_fraction(all, 0.95, 12), a);
  // Expected: round(0.3 * 10) = 3 of a short list.
  EXPECT_EQ(dem::keep_fraction(chain_pairs(10), 0.3, 5).size(), 3u);
  // Expected: fraction 0 keeps none, fraction 1 keeps all.
  EXPECT_TRUE(dem::keep_fraction(all, 0.0, 11).empty());
  EXPECT_EQ(dem::keep_fraction(all, 1.0, 11), all);
}

TEST(NeckGraph, MakeNecksConstant) {
  const std::vector<PairIndex> pairs = {{0, 1}, {1, 2}, {1, 5}};
  dem::ECritSpec spec;
  spec.value_J = 2.5e-19;
  const std::vector<dem::Neck> necks = dem::make_necks(pairs, spec);
  ASSERT_EQ(necks.size(), pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(necks[k].i, pairs[k].first);
    EXPECT_EQ(necks[k].j, pairs[k].second);
    EXPECT_EQ(necks[k].e_crit_J, 2.5e-19);  // expected: the constant, exactly
  }
}

TEST(NeckGraph, MakeNecksNormal) {
  const std::vector<PairIndex> pairs = chain_pairs(20000);
  dem::ECritSpec spec;
  spec.kind = dem::ECritSpec::Kind::Normal;
  spec.value_J = 5e-19;
  spec.stddev_J = 1e-19;
  spec.seed = 42;
  const std::vector<dem::Neck> a = dem::make_necks(pairs, spec);
  ASSERT_EQ(a.size(), pairs.size());

  // Deterministic for a seed; another seed draws other values.
  const std::vector<dem::Neck> b = dem::make_necks(pairs, spec);
  spec.seed = 43;
  const std::vector<dem::Neck> c = dem::make_necks(pairs, spec);
  int differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].e_crit_J, b[k].e_crit_J);
    differ += a[k].e_crit_J != c[k].e_crit_J;
  }
  EXPECT_GT(differ, 19000);

  // Expected: mean 5e-19 J and standard deviation 1e-19 J within 2 %. The
  // truncation at 0 is 5 standard deviations away: P(X < 0) = 2.9e-7, so it
  // shifts the mean by ~1e-7 relative and is negligible. The sampling errors
  // are 1e-19 / sqrt(20000) = 0.14 % of the mean and 1 / sqrt(2 * 20000) =
  // 0.5 % of the standard deviation, so 2 % is a safe bound.
  double sum = 0.0, sum2 = 0.0;
  for (const dem::Neck& n : a) {
    EXPECT_GE(n.e_crit_J, 0.0);
    sum += n.e_crit_J;
  }
  const double mean = sum / static_cast<double>(a.size());
  for (const dem::Neck& n : a) sum2 += (n.e_crit_J - mean) * (n.e_crit_J - mean);
  const double sd = std::sqrt(sum2 / static_cast<double>(a.size() - 1));
  std::printf("[ measured ] E_crit draws: mean %.5e J, sd %.5e J\n", mean, sd);
  EXPECT_NEAR(mean / 5e-19, 1.0, 0.02);
  EXPECT_NEAR(sd / 1e-19, 1.0, 0.02);

  // A wide distribution (set B: Normal(5e-19, 4e-19)) is truncated: all draws >= 0.
  spec.stddev_J = 4e-19;
  for (const dem::Neck& n : dem::make_necks(chain_pairs(5000), spec)) EXPECT_GE(n.e_crit_J, 0.0);
}
