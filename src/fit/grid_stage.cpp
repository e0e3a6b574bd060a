// Grid stage: the objective at every node of a regular grid over the scaled
// bounds, and the profile intervals that grid gives.
//
// A cost with narrow wells (features that change in jumps, such as rupture
// counts and drops) can hide its minimum from a local search started a few
// wells away and from a sparse global design. A grid sees every well wider
// than its spacing; a local stage after it polishes the best node. Its cost,
// points_per_axis^p forward evaluations, suits two or three parameters.
#include <algorithm>
#include <cmath>
#include <limits>

#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

// The grid's node values along one scaled axis, bounds included.
double node(double lo, double hi, int i, int points) {
  return lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(points - 1);
}

double finite_cost(const Evaluation& e) {
  return e.failed || !std::isfinite(e.cost) ? std::numeric_limits<double>::infinity() : e.cost;
}

}  // namespace

StageResult run_grid_stage(Objective& objective, const StageSpec& stage) {
  StageResult out;
  out.method = "grid";
  const long before = objective.evaluations();
  const ParameterSet& params = objective.model().parameters();
  const Eigen::VectorXd lo = params.lower_scaled(), hi = params.upper_scaled();
  const auto p = static_cast<std::size_t>(lo.size());
  const int points = stage.points_per_axis;
  const long total = stage.max_evaluations;  // points^p, as read_stage set it
  // Node index i, first parameter slowest; one line of the grid (the last
  // parameter's points) per batch, so that progress shows and a stop request
  // ends the stage at a line.
  std::vector<Eigen::VectorXd> line;
  for (long i = 0; i < total; ++i) {
    Eigen::VectorXd u(lo.size());
    long rest = i;
    for (std::size_t k = p; k-- > 0;) {
      const auto e = static_cast<Eigen::Index>(k);
      u[e] = node(lo[e], hi[e], static_cast<int>(rest % points), points);
      rest /= points;
    }
    line.push_back(u);
    if (static_cast<int>(line.size()) == points || i + 1 == total) {
      if (objective.stop_requested()) {
        out.interrupted = true;
        break;
      }
      objective.evaluate(line);
      line.clear();
    }
  }
  out.evaluations = objective.evaluations() - before;
  out.best_scaled = objective.best().scaled;
  out.local_best_scaled = objective.best_since(before).scaled;
  out.termination = out.interrupted ? "interrupted after " + std::to_string(out.evaluations) + " of " +
                                          std::to_string(total) + " grid points"
                                    : std::to_string(total) + " grid points (" + std::to_string(points) +
                                          " per parameter)";
  return out;
}

std::vector<ProfileInterval> grid_profile(const GridProfileInput& in) {
  const double inf = std::numeric_limits<double>::infinity();
  const double level = in.best_cost + in.threshold;
  const auto p = static_cast<std::size_t>(in.lower.size());
  std::vector<ProfileInterval> out(p);
  for (std::size_t k = 0; k < p; ++k) {
    const auto e = static_cast<Eigen::Index>(k);
    const double lo = in.lower[e], hi = in.upper[e];
    // The profile: at each node value of parameter k, the lowest cost over
    // the grid's other parameters; the best point joins it at its own value.
    std::vector<std::pair<double, double>> profile;
    for (int i = 0; i < in.points_per_axis; ++i) profile.emplace_back(node(lo, hi, i, in.points_per_axis), inf);
    for (std::size_t j = 0; j < in.nodes.size(); ++j) {
      const auto i = static_cast<std::size_t>(std::lround((in.nodes[j][e] - lo) / (hi - lo) * (in.points_per_axis - 1)));
      profile[i].second = std::min(profile[i].second, in.costs[j]);
    }
    profile.emplace_back(in.best[e], in.best_cost);
    std::stable_sort(profile.begin(), profile.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    // The best point on a node's value is one point with it, at the lower cost.
    for (std::size_t i = 1; i < profile.size(); ++i) {
      if (profile[i].first == profile[i - 1].first) {
        profile[i - 1].second = std::min(profile[i - 1].second, profile[i].second);
        profile.erase(profile.begin() + static_cast<std::ptrdiff_t>(i));
        break;
      }
    }
    // The interval spans every profile point at or below the level (a profile
    // with several wells gets the hull of them); each end moves on to where
    // the square root of the rise above the best cost, interpolated linearly
    // to the next point beyond, reaches the root of the threshold: exact for
    // a quadratic profile, whose root rise is linear in the parameter
    // (interpolating the rise itself would cut the interval short).
    std::size_t first = profile.size(), last = 0;
    double lowest = inf;
    for (std::size_t i = 0; i < profile.size(); ++i) {
      lowest = std::min(lowest, profile[i].second);
      if (profile[i].second <= level) {
        first = std::min(first, i);
        last = i;
      }
    }
    const auto root_rise = [&](double c) { return std::sqrt(std::max(c - in.best_cost, 0.0)); };
    const auto crossing = [&](std::size_t inside, std::size_t outside) {
      const auto [x0, c0] = profile[inside];
      const auto [x1, c1] = profile[outside];
      if (!std::isfinite(c1)) return x1;  // a failed node: the interval reaches it
      const double r0 = root_rise(c0), r1 = root_rise(c1);
      return x0 + (x1 - x0) * (std::sqrt(in.threshold) - r0) / (r1 - r0);
    };
    ProfileInterval& r = out[k];
    r.runs = 0;  // the grid's runs are the stage's
    r.lowest_cost = lowest;
    r.open_below = first == 0;
    r.open_above = last + 1 == profile.size();
    r.lower_scaled = r.open_below ? profile.front().first : crossing(first, first - 1);
    r.upper_scaled = r.open_above ? profile.back().first : crossing(last, last + 1);
  }
  return out;
}

std::vector<ProfileInterval> grid_profile_intervals(const Objective& objective, const GridRecord& grid,
                                                    const Evaluation& best, double threshold) {
  const ParameterSet& params = objective.model().parameters();
  GridProfileInput in{params.lower_scaled(), params.upper_scaled(), grid.points_per_axis, {}, {}, best.scaled,
                      finite_cost(best), threshold};
  for (long j = grid.first; j < grid.first + grid.count; ++j) {
    const Evaluation& g = objective.history()[static_cast<std::size_t>(j)];
    in.nodes.push_back(g.scaled);
    in.costs.push_back(finite_cost(g));
  }
  return grid_profile(in);
}

}  // namespace sootfit::fit
