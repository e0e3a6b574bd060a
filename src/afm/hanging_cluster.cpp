#include "sootfit/afm/hanging_cluster.hpp"

#include <algorithm>

namespace sootfit::afm {

std::vector<std::size_t> hanging_cluster(const dem::ParticleState& s, const std::vector<std::size_t>& seeds,
                                         const std::vector<dem::PairIndex>& necks, const ClusterReach& reach) {
  const std::size_t n = s.size();
  std::vector<std::vector<std::size_t>> bonded(n);
  for (const dem::PairIndex& p : necks) {
    bonded[static_cast<std::size_t>(p.first)].push_back(static_cast<std::size_t>(p.second));
    bonded[static_cast<std::size_t>(p.second)].push_back(static_cast<std::size_t>(p.first));
  }
  const double pair_reach = 2.0 * reach.radius_m + reach.pair_gap_m;
  auto near_substrate = [&](std::size_t i) {
    return reach.substrate_z_m && s.x[i].z() - reach.radius_m - *reach.substrate_z_m < reach.substrate_gap_m;
  };
  std::vector<char> in(n, 0);
  std::vector<std::size_t> todo;
  auto add = [&](std::size_t i) {
    if (in[i]) return;
    in[i] = 1;
    todo.push_back(i);
  };
  for (std::size_t i : seeds) add(i);
  while (!todo.empty()) {
    const std::size_t i = todo.back();
    todo.pop_back();
    if (near_substrate(i)) return {};
    for (std::size_t j : bonded[i]) add(j);
    for (std::size_t j = 0; j < n; ++j) {
      if (!in[j] && (s.x[j] - s.x[i]).squaredNorm() < pair_reach * pair_reach) add(j);
    }
  }
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i]) out.push_back(i);
  }
  return out;
}

}  // namespace sootfit::afm
