#pragma once
// The particles the tip on its cantilever holds (quasi-static protocol):
// those it acts on and everything joined to them. When none of them touches
// the substrate, tip and cluster move together on the cantilever spring and
// whatever weak attraction the substrate still exerts: a mode some sqrt(n)
// times slower than the tip by itself (n particles; 150 ns for the published
// aggregate's 150 particles on 5e-3 N/m), which a per-particle force
// criterion cannot see: n particles each pulled by just under the tolerance
// add up to n tolerances on the tip. QuasiStaticRun (quasi_static.cpp) sets
// that coordinate directly, by a rigid shift of tip and cluster, which
// changes no force between them.
#include <cstddef>
#include <optional>
#include <vector>

#include "sootfit/dem/pair_list.hpp"
#include "sootfit/dem/particles.hpp"

namespace sootfit::afm {

struct ClusterReach {
  double radius_m = 0.0;
  double pair_gap_m = 0.0;                // two particles act on each other below this gap (contact, Hamaker cut-off)
  std::optional<double> substrate_z_m;    // none: no substrate
  double substrate_gap_m = 0.0;           // a particle below this gap counts as held by the substrate
};

// The particles in `seeds` and every particle joined to them by a neck or
// within pair reach, transitively, ascending. Empty when `seeds` is empty or
// when any of them lies within the substrate's reach.
std::vector<std::size_t> hanging_cluster(const dem::ParticleState& state, const std::vector<std::size_t>& seeds,
                                         const std::vector<dem::PairIndex>& necks, const ClusterReach& reach);

}  // namespace sootfit::afm
