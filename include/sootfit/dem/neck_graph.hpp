#pragma once
// Which pairs get a neck, and each neck's critical energy (physics.md section 4).
#include <cstdint>
#include <vector>

#include "sootfit/dem/necks.hpp"

namespace sootfit::dem {

struct NeckGraph {
  std::vector<PairIndex> pairs;   // sorted (i < j)
  int dropped_loop_closing = 0;   // candidates left out to keep a spanning forest
  int components = 0;             // connected components of the neck graph
};

// Candidate necks are touching pairs, | |d| - 2R | < d_crit. Candidates are
// taken closest first (ties by index) and one that would close a loop is
// dropped, so the result is a spanning forest of the contact graph.
NeckGraph build_neck_graph(const std::vector<Vec3>& x, double radius_m, double d_crit_m);

// Keeps round(fraction * n) of the pairs, chosen with a seeded shuffle; sorted.
std::vector<PairIndex> keep_fraction(const std::vector<PairIndex>& pairs, double fraction, std::uint64_t seed);

struct ECritSpec {
  enum class Kind { Constant, Normal } kind = Kind::Constant;
  double value_J = 0.0;   // the constant, or the mean of the normal
  double stddev_J = 0.0;  // normal only; negative draws are redrawn (truncated normal)
  std::uint64_t seed = 1;
};

// One E_crit per neck, in the order of `pairs`.
std::vector<Neck> make_necks(const std::vector<PairIndex>& pairs, const ECritSpec& e_crit);

}  // namespace sootfit::dem
