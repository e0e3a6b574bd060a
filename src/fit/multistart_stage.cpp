// Multistart stage: K local fits from a space-filling design over the
// bounds, and the distinct minima they reach. A user sees from the list
// whether the optimum is unique; a single local fit cannot tell.
//
// The design is a Halton sequence (bases 2, 3, 5, ...) in the scaled
// parameters, shifted modulo 1 by seeded offsets (a Cranley-Patterson
// rotation), so that different seeds give different, equally even designs.
// Its first point is the pipeline's current point. The local fits run one
// after the other; each spreads its own forward runs over the threads, so
// the record of evaluations, and the result, do not depend on the thread count.
#include <algorithm>
#include <cmath>

#include "sootfit/dem/random.hpp"
#include "sootfit/fit/optimizers.hpp"

namespace sootfit::fit {

namespace {

// Radical inverse of i in base b: the Halton coordinate.
double radical_inverse(unsigned long i, unsigned b) {
  double f = 1.0, r = 0.0;
  while (i > 0) {
    f /= b;
    r += f * static_cast<double>(i % b);
    i /= b;
  }
  return r;
}

unsigned nth_prime(std::size_t n) {
  static const unsigned primes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71};
  if (n < std::size(primes)) return primes[n];
  unsigned p = primes[std::size(primes) - 1];
  for (std::size_t k = std::size(primes) - 1; k < n;) {
    ++p;
    bool prime = true;
    for (unsigned d = 2; d * d <= p && prime; ++d) prime = p % d != 0;
    if (prime) ++k;
  }
  return p;
}

std::vector<Eigen::VectorXd> design(const Eigen::VectorXd& start, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                                    int count, std::uint64_t seed) {
  std::vector<Eigen::VectorXd> points{start.cwiseMax(lo).cwiseMin(hi)};
  Random rng(seed);
  Eigen::VectorXd shift(lo.size());
  for (Eigen::Index k = 0; k < shift.size(); ++k) shift[k] = rng.uniform();
  for (unsigned long i = 1; static_cast<int>(points.size()) < count; ++i) {
    Eigen::VectorXd p(lo.size());
    for (Eigen::Index k = 0; k < p.size(); ++k) {
      const double t = std::fmod(radical_inverse(i, nth_prime(static_cast<std::size_t>(k))) + shift[k], 1.0);
      p[k] = lo[k] + t * (hi[k] - lo[k]);
    }
    points.push_back(p);
  }
  return points;
}

// Two end points are one minimum when every parameter agrees to within this
// fraction of its (scaled) bound width.
constexpr double kSameMinimum = 0.01;

bool same_minimum(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  for (Eigen::Index k = 0; k < a.size(); ++k) {
    if (std::abs(a[k] - b[k]) > kSameMinimum * (hi[k] - lo[k])) return false;
  }
  return true;
}

}  // namespace

StageResult run_local_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                            const Eigen::VectorXd& start) {
  return stage.method == "ceres" ? run_ceres_stage(objective, stage, residual, start)
                                 : run_nlopt_stage(objective, stage, residual, start);
}

MultistartResult run_multistart_stage(Objective& objective, const StageSpec& stage, const ResidualSpec& residual,
                                      const Eigen::VectorXd& start) {
  MultistartResult out;
  out.stage.method = "multistart";
  const long before = objective.evaluations();
  const ParameterSet& params = objective.model().parameters();
  const Eigen::VectorXd lo = params.lower_scaled(), hi = params.upper_scaled();
  StageSpec local = stage;
  local.method = stage.local;
  local.starts = 1;

  int finished = 0;
  for (const Eigen::VectorXd& point : design(start, lo, hi, stage.starts, stage.seed)) {
    if (objective.stop_requested()) break;
    const StageResult r = run_local_stage(objective, local, residual, point);
    if (r.interrupted) {
      out.stage.interrupted = true;
      break;
    }
    ++finished;
    const Evaluation& end = objective.best_since(objective.evaluations() - r.evaluations);
    auto same = std::find_if(out.minima.begin(), out.minima.end(),
                             [&](const LocalMinimum& m) { return same_minimum(m.scaled, end.scaled, lo, hi); });
    if (same == out.minima.end()) {
      out.minima.push_back({end.scaled, end.chi_square, 1});
    } else {
      ++same->starts;
      if (end.chi_square < same->chi_square) {
        same->scaled = end.scaled;
        same->chi_square = end.chi_square;
      }
    }
  }
  std::stable_sort(out.minima.begin(), out.minima.end(),
                   [](const LocalMinimum& a, const LocalMinimum& b) { return a.chi_square < b.chi_square; });
  out.stage.best_scaled = objective.best().scaled;
  out.stage.local_best_scaled = objective.best_since(before).scaled;
  out.stage.evaluations = objective.evaluations() - before;
  out.stage.termination = std::to_string(finished) + " of " + std::to_string(stage.starts) + " local " + stage.local +
                          " fits, " + std::to_string(out.minima.size()) + " distinct minima";
  if (out.stage.interrupted) out.stage.termination = "interrupted after " + out.stage.termination;
  return out;
}

}  // namespace sootfit::fit
