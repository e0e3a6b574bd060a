#include "sootfit/dem/neck_graph.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "sootfit/dem/random.hpp"

namespace sootfit::dem {

namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int root(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  bool join(int a, int b) {
    a = root(a);
    b = root(b);
    if (a == b) return false;
    parent[std::max(a, b)] = std::min(a, b);
    return true;
  }
};

}  // namespace

NeckGraph build_neck_graph(const std::vector<Vec3>& x, double radius_m, double d_crit_m) {
  struct Candidate {
    double gap;
    PairIndex pair;
  };
  std::vector<Candidate> candidates;
  for (const PairIndex& p : pairs_within(x, 2.0 * radius_m + d_crit_m)) {
    const double gap = (x[p.first] - x[p.second]).norm() - 2.0 * radius_m;
    if (std::abs(gap) < d_crit_m) candidates.push_back({std::abs(gap), p});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.gap < b.gap; });
  NeckGraph graph;
  UnionFind forest(x.size());
  for (const Candidate& c : candidates) {
    if (forest.join(c.pair.first, c.pair.second)) {
      graph.pairs.push_back(c.pair);
    } else {
      ++graph.dropped_loop_closing;
    }
  }
  std::sort(graph.pairs.begin(), graph.pairs.end());
  graph.components = static_cast<int>(x.size()) - static_cast<int>(graph.pairs.size());
  return graph;
}

std::vector<PairIndex> keep_fraction(const std::vector<PairIndex>& pairs, double fraction, std::uint64_t seed) {
  std::vector<PairIndex> shuffled = pairs;
  Random rng(seed);
  for (std::size_t k = shuffled.size(); k > 1; --k) {
    std::swap(shuffled[k - 1], shuffled[rng.below(k)]);
  }
  const auto keep = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(pairs.size())));
  shuffled.resize(std::min(keep, shuffled.size()));
  std::sort(shuffled.begin(), shuffled.end());
  return shuffled;
}

std::vector<Neck> make_necks(const std::vector<PairIndex>& pairs, const ECritSpec& spec) {
  std::vector<Neck> necks;
  necks.reserve(pairs.size());
  Random rng(spec.seed);
  for (const PairIndex& p : pairs) {
    double e = spec.value_J;
    if (spec.kind == ECritSpec::Kind::Normal) {
      do {
        e = spec.value_J + spec.stddev_J * rng.normal();
      } while (e < 0.0);
    }
    necks.push_back({p.first, p.second, e});
  }
  return necks;
}

}  // namespace sootfit::dem
