// The grid stage's profile intervals (fit::grid_profile) on costs whose
// profile is known in closed form.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sootfit/fit/optimizers.hpp"

namespace {

using namespace sootfit;

// A 2-D grid over [-1, 1]^2 with `points` nodes per axis and cost(u) at each.
template <class Cost>
fit::GridProfileInput grid_of(int points, Cost cost, const Eigen::Vector2d& best) {
  fit::GridProfileInput in;
  in.lower = Eigen::Vector2d(-1.0, -1.0);
  in.upper = Eigen::Vector2d(1.0, 1.0);
  in.points_per_axis = points;
  for (int i = 0; i < points; ++i) {
    for (int j = 0; j < points; ++j) {
      const Eigen::Vector2d u(-1.0 + 2.0 * i / (points - 1), -1.0 + 2.0 * j / (points - 1));
      in.nodes.push_back(u);
      in.costs.push_back(cost(u));
    }
  }
  in.best = best;
  in.best_cost = cost(best);
  in.threshold = 3.84;
  return in;
}

// A correlated Gaussian cost (u - m)^T C^-1 (u - m): minimised over u_1, its
// profile in u_0 is (u_0 - m_0)^2 / C_00, so the 95 % interval is
// m_0 +- sqrt(3.84 C_00) = 0.1 +- 0.39192 (sd 0.2, correlation 0.8), and for
// u_1: -0.2 +- sqrt(3.84) 0.1 = -0.2 +- 0.19596. On 81 nodes (spacing 0.025)
// the grid's minimum over u_1 and the linear interpolation of the crossing
// each err by a fraction of a spacing: both ends within 0.01 of the formula.
TEST(GridProfile, CorrelatedQuadraticGivesTheAnalyticProfileInterval) {
  const Eigen::Vector2d m(0.1, -0.2);
  Eigen::Matrix2d c;
  c << 0.04, 0.8 * 0.2 * 0.1, 0.8 * 0.2 * 0.1, 0.01;
  const Eigen::Matrix2d inv = c.inverse();
  const auto cost = [&](const Eigen::Vector2d& u) { return (u - m).dot(inv * (u - m)); };
  const std::vector<fit::ProfileInterval> r = fit::grid_profile(grid_of(81, cost, m));
  ASSERT_EQ(r.size(), 2u);
  const double half0 = std::sqrt(3.84 * 0.04), half1 = std::sqrt(3.84 * 0.01);
  EXPECT_NEAR(r[0].lower_scaled, 0.1 - half0, 0.01);
  EXPECT_NEAR(r[0].upper_scaled, 0.1 + half0, 0.01);
  EXPECT_NEAR(r[1].lower_scaled, -0.2 - half1, 0.01);
  EXPECT_NEAR(r[1].upper_scaled, -0.2 + half1, 0.01);
  for (const fit::ProfileInterval& p : r) {
    EXPECT_FALSE(p.open_below || p.open_above);
    EXPECT_EQ(p.runs, 0);
    EXPECT_DOUBLE_EQ(p.lowest_cost, 0.0);
  }
}

// A well narrower than the grid's spacing: no node lies within the threshold,
// but the best point (from a local stage after the grid) does; the interval
// then runs from it to where the root of the rise, interpolated to its
// neighbouring nodes in the profile, reaches sqrt(3.84). Cost 400 u_0^2 +
// u_1^2 on 5 nodes (spacing 0.5): the nodes u_0 = +-0.5 cost 100, so the ends
// are +-0.5 sqrt(3.84) / 10 = +-0.09798, the quadratic's own sqrt(3.84 / 400).
TEST(GridProfile, ANarrowWellBetweenNodesIsBracketedByTheBestPoint) {
  const auto cost = [](const Eigen::Vector2d& u) { return 400.0 * u[0] * u[0] + u[1] * u[1]; };
  fit::GridProfileInput in = grid_of(5, cost, Eigen::Vector2d(0.0, 0.0));
  in.costs[12] = 1e9;  // the centre node (0, 0) itself misses the well
  for (std::size_t j = 0; j < in.nodes.size(); ++j)
    if (in.nodes[j][0] == 0.0 && in.nodes[j][1] != 0.0) in.costs[j] = 1e9;
  const std::vector<fit::ProfileInterval> r = fit::grid_profile(in);
  EXPECT_NEAR(r[0].lower_scaled, -std::sqrt(3.84 / 400.0), 1e-12);
  EXPECT_NEAR(r[0].upper_scaled, std::sqrt(3.84 / 400.0), 1e-12);
}

// Two wells of equal depth at u_0 = -0.6 and 0.6 (each 0.05 wide in sd): the
// interval is the hull of both, from about -0.6 - 0.098 to 0.6 + 0.098; a
// profile still below the level at a bound is open there (u_1's, flat).
TEST(GridProfile, TwoWellsGiveTheirHullAndAFlatDirectionIsOpen) {
  const auto cost = [](const Eigen::Vector2d& u) {
    const double d = std::min(std::abs(u[0] - 0.6), std::abs(u[0] + 0.6)) / 0.05;
    return d * d;
  };
  const std::vector<fit::ProfileInterval> r = fit::grid_profile(grid_of(161, cost, Eigen::Vector2d(0.6, 0.0)));
  const double half = std::sqrt(3.84) * 0.05;
  EXPECT_NEAR(r[0].lower_scaled, -0.6 - half, 0.005);
  EXPECT_NEAR(r[0].upper_scaled, 0.6 + half, 0.005);
  EXPECT_TRUE(r[1].open_below && r[1].open_above);
  EXPECT_DOUBLE_EQ(r[1].lower_scaled, -1.0);
  EXPECT_DOUBLE_EQ(r[1].upper_scaled, 1.0);
}

}  // namespace
