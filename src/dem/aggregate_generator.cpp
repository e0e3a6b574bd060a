// Tunable PC + CC aggregation (FracVAL-like), see aggregate_generator.hpp.
//
// Everything is computed in units of the sphere radius R (contact distance 2)
// and scaled to metres at the end, so R only scales the result. Random
// directions and angles are drawn by rejection from the unit square / cube
// (no trigonometric functions), and every other operation is +, -, *, / or
// sqrt, which IEEE 754 rounds exactly: with the project's Random the sequence
// is the same on every platform. (The target radii of gyration use std::pow.)
#include "sootfit/dem/aggregate_generator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "sootfit/core/number_text.hpp"
#include "sootfit/dem/pair_list.hpp"
#include "sootfit/dem/random.hpp"

namespace sootfit::dem {

namespace {

constexpr double kContact = 2.0;                       // centre distance of touching spheres, units of R
constexpr double kOverlapTolerance = 1e-9;             // no pair closer than kContact (1 - this)
constexpr double kMinDistance = kContact * (1.0 - kOverlapTolerance);
constexpr double kTouchTolerance = 1e-12;              // relative gap of a constructed contact
constexpr int kMinPcClusterSize = 16;                  // PC clusters have 16 to 32 particles (N >= 32)
constexpr int kPcAttemptsPerParticle = 2000;           // random placements per PC step
constexpr int kPcRestarts = 100;                       // rebuilds of one PC cluster before giving up
constexpr int kCcAttempts = 50000;                     // random orientations per CC join

// Uniform point on the unit circle, by rejection from the square (Marsaglia).
std::pair<double, double> random_on_circle(Random& rng) {
  for (;;) {
    const double a = 2.0 * rng.uniform() - 1.0, b = 2.0 * rng.uniform() - 1.0;
    const double s = a * a + b * b;
    if (s > 1e-8 && s < 1.0) {
      const double norm = std::sqrt(s);
      return {a / norm, b / norm};
    }
  }
}

// Uniform direction (Marsaglia 1972).
Vec3 random_direction(Random& rng) {
  for (;;) {
    const double a = 2.0 * rng.uniform() - 1.0, b = 2.0 * rng.uniform() - 1.0;
    const double s = a * a + b * b;
    if (s < 1.0) {
      const double f = 2.0 * std::sqrt(1.0 - s);
      return {a * f, b * f, 1.0 - 2.0 * s};
    }
  }
}

// Two unit vectors b1, b2 with (e, b1, b2) a right-handed orthonormal frame.
void perpendicular_basis(const Vec3& e, Vec3& b1, Vec3& b2) {
  const Vec3 helper = std::abs(e.x()) <= std::abs(e.y()) && std::abs(e.x()) <= std::abs(e.z()) ? Vec3::UnitX()
                      : std::abs(e.y()) <= std::abs(e.z())                                     ? Vec3::UnitY()
                                                                                               : Vec3::UnitZ();
  b1 = e.cross(helper).normalized();
  b2 = e.cross(b1);
}

// A uniformly random unit vector perpendicular to e (unit).
Vec3 random_perpendicular(const Vec3& e, Random& rng) {
  Vec3 b1, b2;
  perpendicular_basis(e, b1, b2);
  const auto [c, s] = random_on_circle(rng);
  return c * b1 + s * b2;
}

Vec3 centroid(const std::vector<Vec3>& x, int begin, int end) {
  Vec3 sum = Vec3::Zero();
  for (int k = begin; k < end; ++k) sum += x[k];
  return sum / static_cast<double>(end - begin);
}

double mean_square_distance(const std::vector<Vec3>& x, int begin, int end, const Vec3& c) {
  double sum = 0.0;
  for (int k = begin; k < end; ++k) sum += (x[k] - c).squaredNorm();
  return sum / static_cast<double>(end - begin);
}

// Gamma^2 of the header: squared distance between the centres of mass of
// clusters of n1 and n2 particles (squared radii of gyration rg1sq, rg2sq)
// for the joined cluster to have the squared radius of gyration rg3sq.
double gamma_squared(double n1, double rg1sq, double n2, double rg2sq, double rg3sq) {
  const double n3 = n1 + n2;
  return (n3 * n3 * rg3sq - n3 * (n1 * rg1sq + n2 * rg2sq)) / (n1 * n2);
}

bool touches(const Vec3& p, const Vec3& q) {
  return std::abs((p - q).norm() - kContact) <= kTouchTolerance * kContact;
}

// True when a sphere at p would overlap one of the spheres at x.
bool overlaps_any(const Vec3& p, const std::vector<Vec3>& x) {
  return std::any_of(x.begin(), x.end(), [&](const Vec3& q) { return (p - q).squaredNorm() < kMinDistance * kMinDistance; });
}

struct Builder {
  std::vector<double> rg2_target;  // target Rg^2 / R^2 = (n / kf)^(2 / Df), index n
  Random rng;

  explicit Builder(const AggregateTarget& t) : rg2_target(static_cast<std::size_t>(t.n) + 1, 0.0), rng(t.seed) {
    for (int n = 1; n <= t.n; ++n)
      rg2_target[n] = std::pow(static_cast<double>(n) / t.prefactor, 2.0 / t.fractal_dimension);
  }

  // ---- Tunable particle-cluster aggregation -------------------------------
  //
  // One PC cluster of `count` particles in x (local coordinates): the first
  // at the origin, the second touching it in a random direction, then each
  // next particle k at the distance Gamma from the cluster's centre of mass.
  // Its possible positions touching particle j form the circle where the
  // sphere |p - cm| = Gamma meets the sphere |p - x_j| = 2; a candidate j (one
  // whose circle exists) and a point on its circle are drawn at random until
  // the point overlaps no particle (or place_closest, when none does). False
  // when a step finds no placement at all.
  bool build_pc_cluster(int count, std::vector<Vec3>& x) {
    x.assign(1, Vec3::Zero());
    if (count >= 2) x.push_back(kContact * random_direction(rng));
    std::vector<int> candidates;
    while (static_cast<int>(x.size()) < count) {
      const int n = static_cast<int>(x.size());
      const Vec3 cm = centroid(x, 0, n);
      const double g2 = gamma_squared(n, mean_square_distance(x, 0, n, cm), 1.0, 0.0, rg2_target[n + 1]);
      const double gamma = g2 > 0.0 ? std::sqrt(g2) : 0.0;
      candidates.clear();
      for (int j = 0; j < n && g2 > 0.0; ++j) {
        const double d = (x[j] - cm).norm();
        if (d > 1e-9 && std::abs(gamma - d) < kContact && gamma + d > kContact) candidates.push_back(j);
      }
      bool placed = false;
      for (int attempt = 0; attempt < kPcAttemptsPerParticle && !placed && !candidates.empty(); ++attempt) {
        const Vec3& xj = x[candidates[rng.below(candidates.size())]];
        const Vec3 offset = xj - cm;
        const double d = offset.norm();
        const Vec3 e = offset / d;
        const double along = (g2 - kContact * kContact + d * d) / (2.0 * d);  // of p - cm on e
        const double r2 = g2 - along * along;                               // circle radius^2
        if (!(r2 > 0.0)) continue;
        const Vec3 p = cm + along * e + std::sqrt(r2) * random_perpendicular(e, rng);
        if (!touches(p, xj)) continue;
        if (overlaps_any(p, x)) continue;
        x.push_back(p);
        placed = true;
      }
      if (!placed && !place_closest(x, cm, gamma)) return false;
    }
    return true;
  }

  // Fallback of a PC step when no placement is at the distance Gamma: for the
  // first few particles the target Rg can be out of reach (three spheres have
  // Rg at most 1.633 R, in a line, and at least 1.155 R, in a triangle).
  // Of kPcAttemptsPerParticle random positions touching a random particle and
  // overlapping none, takes the one whose distance from the centre of mass is
  // closest to Gamma; the next steps, which use the measured Rg, make up for
  // the difference as far as the geometry allows. False if all overlapped.
  bool place_closest(std::vector<Vec3>& x, const Vec3& cm, double gamma) {
    const int n = static_cast<int>(x.size());
    double best_miss = std::numeric_limits<double>::infinity();
    Vec3 best = Vec3::Zero();
    for (int attempt = 0; attempt < kPcAttemptsPerParticle; ++attempt) {
      const Vec3& xj = x[rng.below(static_cast<std::uint64_t>(n))];
      const Vec3 p = xj + kContact * random_direction(rng);
      const double miss = std::abs((p - cm).norm() - gamma);
      if (miss >= best_miss || !touches(p, xj)) continue;
      if (overlaps_any(p, x)) continue;
      best_miss = miss;
      best = p;
    }
    if (!std::isfinite(best_miss)) return false;
    x.push_back(best);
    return true;
  }

  // ---- Tunable cluster-cluster aggregation --------------------------------
  //
  // Joins cluster b = x[b.begin, b.end) onto cluster a = x[a.begin, a.end),
  // with b.begin == a.end: b is rotated and translated, a stays. Gamma as in
  // the header. One attempt: draw a pair (i in a, j in b) that can touch at
  // that Gamma (their distances d_i, d_j from the own centres of mass allow
  // it), the position v of j relative to a's centre of mass uniformly on the
  // sphere |v - (x_i - cm_a)| = 2 among the points with | |v| - Gamma | <= d_j
  // <= |v| + Gamma, the direction u of b's centre of mass on the circle
  // |v - Gamma u| = d_j, and a rotation of b that takes j to v (random about
  // that axis). Kept if no pair of a and b overlaps (found with pairs_within).
  // Returns the number of attempts used, 0 when every attempt overlapped, -1
  // when no pair can touch at that Gamma (it exceeds d_i + d_j + 2 for every
  // pair, or Gamma^2 <= 0).
  int join_clusters(std::vector<Vec3>& x, SubCluster a, SubCluster b) {
    const int na = a.size(), nb = b.size();
    const Vec3 cma = centroid(x, a.begin, a.end), cmb = centroid(x, b.begin, b.end);
    const double g2 = gamma_squared(na, mean_square_distance(x, a.begin, a.end, cma), nb,
                                    mean_square_distance(x, b.begin, b.end, cmb), rg2_target[na + nb]);
    if (!(g2 > 0.0)) return -1;
    const double gamma = std::sqrt(g2);

    std::vector<double> da(na);
    for (int i = 0; i < na; ++i) da[i] = (x[a.begin + i] - cma).norm();
    // b's particles sorted by distance from its centre of mass: the partners a
    // particle of a can touch form one range of that order.
    std::vector<std::pair<double, int>> db(nb);
    for (int j = 0; j < nb; ++j) db[j] = {(x[b.begin + j] - cmb).norm(), j};
    std::sort(db.begin(), db.end());
    std::vector<int> first(na), count(na);
    std::vector<long long> cumulative(na + 1, 0);
    for (int i = 0; i < na; ++i) {
      // |v| ranges over [|d_i - 2|, d_i + 2]; it must meet [|Gamma - d_j|, Gamma + d_j].
      const double lo = std::max(gamma - da[i] - kContact, std::abs(da[i] - kContact) - gamma);
      const double hi = gamma + da[i] + kContact;
      const auto begin = std::lower_bound(db.begin(), db.end(), std::make_pair(lo, -1));
      const auto end = std::upper_bound(db.begin(), db.end(), std::make_pair(hi, nb));
      first[i] = static_cast<int>(begin - db.begin());
      count[i] = da[i] > 1e-9 ? std::max(0, static_cast<int>(end - begin)) : 0;
      cumulative[i + 1] = cumulative[i] + count[i];
    }
    const long long pairs = cumulative[na];
    if (pairs == 0) return -1;

    std::vector<Vec3> joined(x.begin() + a.begin, x.begin() + b.end);
    for (int attempt = 1; attempt <= kCcAttempts; ++attempt) {
      const long long pick = static_cast<long long>(rng.below(static_cast<std::uint64_t>(pairs)));
      const int i = static_cast<int>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) -
                                     cumulative.begin()) - 1;
      const auto [dj, j] = db[first[i] + static_cast<int>(pick - cumulative[i])];
      if (dj < 1e-9) continue;
      const double di = da[i];
      const double lo = std::max(std::abs(di - kContact), std::abs(gamma - dj));
      const double hi = std::min(di + kContact, gamma + dj);
      if (!(hi >= lo)) continue;
      // |v|^2 is uniform on [(d_i - 2)^2, (d_i + 2)^2] for v uniform on the sphere.
      const double v2 = lo * lo + (hi * hi - lo * lo) * rng.uniform();
      const Vec3 ai = (x[a.begin + i] - cma) / di;
      const double cos_t = std::clamp((v2 - di * di - kContact * kContact) / (2.0 * kContact * di), -1.0, 1.0);
      const Vec3 v = di * ai + kContact * (cos_t * ai + std::sqrt(1.0 - cos_t * cos_t) * random_perpendicular(ai, rng));
      const double vn = v.norm();
      if (vn < 1e-9) continue;
      const Vec3 ev = v / vn;
      const double cos_p = std::clamp((vn * vn + g2 - dj * dj) / (2.0 * gamma * vn), -1.0, 1.0);
      const Vec3 u = cos_p * ev + std::sqrt(1.0 - cos_p * cos_p) * random_perpendicular(ev, rng);
      const Vec3 w = v - gamma * u;  // j relative to b's new centre of mass, |w| = d_j
      const double wn = w.norm();
      if (wn < 1e-9) continue;
      // Rotation taking j's direction from cm_b onto w, turned randomly about w.
      Eigen::Matrix3d source, target;
      Vec3 s1, s2, t1, t2;
      const Vec3 es = (x[b.begin + j] - cmb) / dj, et = w / wn;
      perpendicular_basis(es, s1, s2);
      perpendicular_basis(et, t1, t2);
      const auto [c, s] = random_on_circle(rng);
      source << es, s1, s2;
      target << et, c * t1 + s * t2, c * t2 - s * t1;
      const Eigen::Matrix3d rotation = target * source.transpose();
      const Vec3 new_cmb = cma + gamma * u;
      for (int k = 0; k < nb; ++k) joined[na + k] = new_cmb + rotation * (x[b.begin + k] - cmb);
      if (!touches(joined[i], joined[na + j])) continue;
      bool overlap = false;
      for (const PairIndex& p : pairs_within(joined, kMinDistance)) {
        if (p.first < na && p.second >= na) {
          overlap = true;
          break;
        }
      }
      if (overlap) continue;
      std::copy(joined.begin() + na, joined.end(), x.begin() + b.begin);
      return attempt;
    }
    return 0;
  }
};

// PC clusters: 2^L of them, L the largest with N / 2^L >= kMinPcClusterSize,
// sizes differing by at most one; then L levels of pairwise CC joins.
std::vector<int> pc_cluster_sizes(int n) {
  int clusters = 1;
  while (n / (2 * clusters) >= kMinPcClusterSize) clusters *= 2;
  std::vector<int> sizes(clusters, n / clusters);
  for (int k = 0; k < n % clusters; ++k) ++sizes[k];
  return sizes;
}

std::string describe(const AggregateTarget& t) {
  return "N = " + std::to_string(t.n) + ", Df = " + number_text(t.fractal_dimension) + ", kf = " + number_text(t.prefactor) +
         ", seed " + std::to_string(t.seed);
}

}  // namespace

double radius_of_gyration(const std::vector<Vec3>& positions, int begin, int end) {
  if (begin < 0 || end > static_cast<int>(positions.size()) || end <= begin)
    throw std::invalid_argument("radius_of_gyration: empty or out-of-range particle range");
  return std::sqrt(mean_square_distance(positions, begin, end, centroid(positions, begin, end)));
}

double radius_of_gyration(const std::vector<Vec3>& positions) {
  return radius_of_gyration(positions, 0, static_cast<int>(positions.size()));
}

FractalFit fit_fractal_parameters(const std::vector<Vec3>& positions_m, double radius_m,
                                  const std::vector<SubCluster>& subclusters, int min_size) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int points = 0, smallest = std::numeric_limits<int>::max(), largest = 0;
  for (const SubCluster& s : subclusters) {
    if (s.size() < std::max(3, min_size)) continue;
    const double x = std::log(radius_of_gyration(positions_m, s.begin, s.end) / radius_m);
    const double y = std::log(static_cast<double>(s.size()));
    sx += x, sy += y, sxx += x * x, sxy += x * y;
    ++points;
    smallest = std::min(smallest, s.size());
    largest = std::max(largest, s.size());
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (points < 2 || smallest == largest) return {nan, nan, points};
  const double np = points;
  const double slope = (np * sxy - sx * sy) / (np * sxx - sx * sx);
  const double intercept = (sy - slope * sx) / np;
  return {slope, std::exp(intercept), points};
}

int default_fit_min_size(int n) { return std::min(kMinPcClusterSize, (n + 1) / 2); }

double correlation_dimension(const std::vector<Vec3>& positions_m, double radius_m) {
  constexpr int kPoints = 8;
  const double rg = radius_of_gyration(positions_m);
  if (!(rg >= 3.0 * radius_m)) return std::numeric_limits<double>::quiet_NaN();
  std::array<double, kPoints> r{};
  std::array<double, kPoints> pairs_below{};  // C(r_k)
  for (int k = 0; k < kPoints; ++k) r[k] = 3.0 * radius_m * std::pow(rg / (3.0 * radius_m), k / (kPoints - 1.0));
  for (std::size_t i = 0; i < positions_m.size(); ++i)
    for (std::size_t j = i + 1; j < positions_m.size(); ++j) {
      const double d = (positions_m[i] - positions_m[j]).norm();
      for (int k = kPoints - 1; k >= 0 && d < r[k]; --k) pairs_below[k] += 1.0;
    }
  if (pairs_below[0] == 0.0) return std::numeric_limits<double>::quiet_NaN();  // no pair within 3R: not an aggregate
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < kPoints; ++k) {
    const double x = std::log(r[k]), y = std::log(pairs_below[k]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  return (kPoints * sxy - sx * sy) / (kPoints * sxx - sx * sx);
}

double prefactor_for(const std::vector<Vec3>& positions_m, double radius_m, double fractal_dimension) {
  return static_cast<double>(positions_m.size()) *
         std::pow(radius_m / radius_of_gyration(positions_m), fractal_dimension);
}

GeneratedAggregate generate_aggregate(const AggregateTarget& target) {
  if (target.n < 2) throw std::invalid_argument("generate_aggregate: need at least 2 particles");
  if (!(target.fractal_dimension > 1.0 && target.fractal_dimension < 3.0))
    throw std::invalid_argument("generate_aggregate: the fractal dimension must be in (1, 3)");
  if (!(target.prefactor > 0.0) || !std::isfinite(target.prefactor))
    throw std::invalid_argument("generate_aggregate: the prefactor must be positive and finite");
  if (!(target.radius_m > 0.0) || !std::isfinite(target.radius_m))
    throw std::invalid_argument("generate_aggregate: the particle radius must be positive and finite");

  Builder builder(target);
  GeneratedAggregate out;
  std::vector<Vec3> x;
  x.reserve(target.n);
  std::vector<SubCluster> level;

  std::vector<Vec3> cluster;
  for (const int size : pc_cluster_sizes(target.n)) {
    int restarts = 0;
    while (!builder.build_pc_cluster(size, cluster)) {
      if (++restarts > kPcRestarts)
        throw GenerationError("aggregate (" + describe(target) + "): particle-cluster aggregation found no " +
                                 "place for a particle in a cluster of " + std::to_string(size) +
                                 " particles after " + std::to_string(kPcRestarts) +
                                 " rebuilds; try another seed or Df/kf closer to soot's 1.8/1.3");
    }
    const int begin = static_cast<int>(x.size());
    x.insert(x.end(), cluster.begin(), cluster.end());
    for (int k = 3; k <= size; ++k) out.subclusters.push_back({begin, begin + k});
    level.push_back({begin, begin + size});
  }

  while (level.size() > 1) {
    std::vector<SubCluster> next;
    for (std::size_t k = 0; k + 1 < level.size(); k += 2) {
      const int used = builder.join_clusters(x, level[k], level[k + 1]);
      if (used <= 0)
        throw GenerationError(
            "aggregate (" + describe(target) + "): cluster-cluster aggregation could not join clusters of " +
            std::to_string(level[k].size()) + " and " + std::to_string(level[k + 1].size()) + " particles: " +
            (used < 0 ? std::string("no pair of their particles can touch at the distance the target Rg asks for")
                      : "every one of " + std::to_string(kCcAttempts) + " random orientations overlapped") +
            "; try another seed, or Df/kf closer to soot's 1.8/1.3 (this algorithm does not reach every pair)");
      next.push_back({level[k].begin, level[k + 1].end});
      out.subclusters.push_back(next.back());
    }
    level = std::move(next);
  }

  const Vec3 cm = centroid(x, 0, target.n);
  out.positions_m.reserve(target.n);
  for (const Vec3& p : x) out.positions_m.push_back((p - cm) * target.radius_m);
  out.rg_m = radius_of_gyration(out.positions_m);
  const FractalFit fit = fit_fractal_parameters(out.positions_m, target.radius_m, out.subclusters,
                                                  default_fit_min_size(target.n));
  out.fitted_df = fit.fractal_dimension;
  out.fitted_kf = fit.prefactor;
  return out;
}

}  // namespace sootfit::dem
