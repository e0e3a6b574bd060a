#pragma once
// Verlet pair list built from a cell grid, with a skin and a rebuild
// triggered by displacement. Pairs are unordered (i < j), sorted by (i, j),
// and carry their own contact history, which survives rebuilds.
#include <cstdint>
#include <utility>
#include <vector>

#include "sootfit/dem/contact_law.hpp"

namespace sootfit::dem {

using PairIndex = std::pair<int, int>;  // always first < second

// Every unordered pair with centre distance below `range`, sorted by (i, j),
// found with a cell grid (cost O(N) for a bounded density).
std::vector<PairIndex> pairs_within(const std::vector<Vec3>& x, double range);

struct PairEntry {
  int i;
  int j;
  bool bonded;  // joined by an intact neck: no frictional contact
  bool history_active;  // in contact at the last evaluation
  ContactHistory history;
};

class PairList {
 public:
  // cutoff: centre distance within which pairs interact; skin: extra range kept
  // so that the list stays valid until some particle moved more than skin/2.
  PairList(double cutoff_m, double skin_m);

  // Rebuilds from positions; `bonded` is sorted. History of surviving pairs is kept.
  void build(const std::vector<Vec3>& x, const std::vector<PairIndex>& bonded);
  bool needs_rebuild(const std::vector<Vec3>& x) const;
  // Marks pair (i, j) as no longer bonded (its neck broke), with fresh history.
  void unbond(int i, int j);

  std::vector<PairEntry>& entries() { return entries_; }
  const std::vector<PairEntry>& entries() const { return entries_; }
  double cutoff() const { return cutoff_; }
  double skin() const { return skin_; }
  std::uint64_t builds() const { return builds_; }

 private:
  double cutoff_;
  double skin_;
  std::vector<PairEntry> entries_;
  std::vector<Vec3> x_at_build_;
  std::uint64_t builds_ = 0;
};

}  // namespace sootfit::dem
