// Profile-likelihood intervals. Along one parameter the profile is the cost
// minimised over all the others; the interval ends where it has risen by the
// threshold above the optimum. Unlike the Wald interval (from the curvature
// at the optimum), it follows a curved or one-sided valley, and it says when
// the data leave a side open up to the bound.
//
// The search on each side steps out from the optimum, first by 1.96 Wald
// standard errors (the answer for a quadratic valley), then by the factor
// that would reach the threshold in a quadratic valley, until the rise is
// within 10 % of the threshold, brackets it, or a bound is reached (the side
// is then open). A bracket is narrowed by the secant of sqrt(rise). Each
// profile point starts the other parameters from the previous point's.
#include <algorithm>
#include <cmath>
#include <limits>

#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

struct Side {
  double distance = std::numeric_limits<double>::quiet_NaN();  // from the optimum, scaled
  bool open = false;
};

class Profiler {
 public:
  Profiler(Objective& objective, const ResidualSpec& residual, const Eigen::VectorXd& best, const ProfileSpec& spec)
      : objective_(objective), residual_(residual), best_(best), spec_(spec),
        best_cost_(objective.best().scaled == best ? objective.best().cost : objective.evaluate(best).cost) {
    lowest_ = best_cost_;
  }

  // The cost rise with parameter j held at `value`, the others minimised
  // from `warm` (updated to the minimiser).
  double rise(std::size_t j, double value, Eigen::VectorXd& warm) {
    warm[static_cast<Eigen::Index>(j)] = value;
    const long first = objective_.evaluations();
    double cost;
    if (best_.size() == 1) {
      cost = objective_.evaluate(warm).cost;
    } else {
      StageSpec stage;
      stage.method = "ceres";
      stage.max_iterations = spec_.max_iterations;
      stage.max_evaluations = 1000000;
      stage.relative_step = spec_.relative_step;
      std::vector<bool> held(static_cast<std::size_t>(best_.size()), false);
      held[j] = true;
      run_ceres_stage(objective_, stage, residual_, warm, held);
      const Evaluation& e = objective_.best_since(first);
      warm = e.scaled;
      cost = e.cost;
    }
    lowest_ = std::min(lowest_, cost);
    return cost - best_cost_;
  }

  Side side(std::size_t j, double direction, double first_step) {
    const Eigen::Index k = static_cast<Eigen::Index>(j);
    const ParameterSet& params = objective_.model().parameters();
    const double limit = direction > 0 ? params.upper_scaled()[k] - best_[k] : best_[k] - params.lower_scaled()[k];
    const double target = spec_.threshold;
    Side out;
    if (!(limit > 0.0)) {
      out.distance = 0.0;
      out.open = true;
      return out;
    }
    Eigen::VectorXd warm = best_;
    // Bracket [below, above] of the crossing, with the rises found there.
    double below = 0.0, below_rise = 0.0, above = 0.0, above_rise = 0.0;
    double t = std::min(first_step, limit);
    int point = 0;
    for (; point < spec_.max_points; ++point) {
      if (objective_.stop_requested()) return out;
      const double r = rise(j, best_[k] + direction * t, warm);
      if (std::abs(r - target) <= 0.1 * target) {
        out.distance = t;
        return out;
      }
      if (r > target) {
        above = t;
        above_rise = r;
        break;
      }
      below = t;
      below_rise = std::max(r, 0.0);
      if (t >= limit) {
        out.distance = limit;
        out.open = true;
        return out;
      }
      const double grow = r > 0.0 ? std::sqrt(target / r) : 4.0;
      t = std::min(t * std::clamp(grow, 1.25, 4.0), limit);
    }
    if (above == 0.0) return out;  // not bracketed within max_points
    // Refine inside the bracket by the secant of sqrt(rise), which is linear
    // in the distance for a quadratic valley. The bracket only shrinks, so a
    // rough profile (discrete events make chi-square jitter) cannot throw
    // the search out of it.
    const auto secant = [&] {
      const double a = std::sqrt(below_rise), b = std::sqrt(above_rise), c = std::sqrt(target);
      return below + (above - below) * (c - a) / (b - a);
    };
    for (++point; point < spec_.max_points && above - below > 0.05 * above; ++point) {
      if (objective_.stop_requested()) return out;
      const double width = above - below;
      t = std::clamp(secant(), below + 0.1 * width, above - 0.1 * width);
      const double r = rise(j, best_[k] + direction * t, warm);
      if (std::abs(r - target) <= 0.1 * target) {
        out.distance = t;
        return out;
      }
      if (r < target) {
        below = t;
        below_rise = std::max(r, 0.0);
      } else {
        above = t;
        above_rise = r;
      }
    }
    out.distance = secant();
    return out;
  }

  double lowest_cost() const { return lowest_; }

 private:
  Objective& objective_;
  const ResidualSpec& residual_;
  Eigen::VectorXd best_;
  ProfileSpec spec_;
  double best_cost_;
  double lowest_;
};

}  // namespace

std::vector<ProfileInterval> profile_intervals(Objective& objective, const ResidualSpec& residual,
                                               const Eigen::VectorXd& best, const Eigen::VectorXd& sd_scaled,
                                               const ProfileSpec& spec) {
  const ParameterSet& params = objective.model().parameters();
  const Eigen::VectorXd width = params.upper_scaled() - params.lower_scaled();
  Profiler profiler(objective, residual, best, spec);
  std::vector<ProfileInterval> out;
  for (Eigen::Index k = 0; k < best.size(); ++k) {
    const long before = objective.evaluations();
    const double sd = sd_scaled[k];
    const double first_step = std::isfinite(sd) && sd > 0.0 ? 1.96 * sd : 0.1 * width[k];
    const Side below = profiler.side(static_cast<std::size_t>(k), -1.0, first_step);
    const Side above = profiler.side(static_cast<std::size_t>(k), +1.0, first_step);
    ProfileInterval p;
    p.lower_scaled = best[k] - below.distance;
    p.upper_scaled = best[k] + above.distance;
    p.open_below = below.open;
    p.open_above = above.open;
    p.runs = objective.evaluations() - before;
    out.push_back(p);
  }
  for (ProfileInterval& p : out) p.lowest_cost = profiler.lowest_cost();
  return out;
}

}  // namespace sootfit::fit
