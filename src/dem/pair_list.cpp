#include "sootfit/dem/pair_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sootfit::dem {

namespace {

// A uniform grid of cubic cells of side >= range over the particles' bounding
// box; particles are sorted into cells by a counting sort (deterministic).
struct CellGrid {
  Eigen::Vector3i dims;
  Vec3 origin;
  double cell;
  std::vector<int> start;   // per cell, offset into order (size cells + 1)
  std::vector<int> order;   // particle indices grouped by cell

  CellGrid(const std::vector<Vec3>& x, double range) {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 hi = -lo;
    for (const Vec3& p : x) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    // Cap the cell count near 8 per particle: sparse aggregates get larger cells.
    const double max_cells = 8.0 * static_cast<double>(x.size()) + 64.0;
    cell = range;
    for (;;) {
      const Vec3 extent = (hi - lo) / cell;
      const double cells = (std::floor(extent.x()) + 1) * (std::floor(extent.y()) + 1) *
                           (std::floor(extent.z()) + 1);
      if (cells <= max_cells) break;
      cell *= 1.5;
    }
    origin = lo;
    for (int a = 0; a < 3; ++a) dims[a] = static_cast<int>(std::floor((hi[a] - lo[a]) / cell)) + 1;
    const int n_cells = dims.prod();
    std::vector<int> cell_of(x.size());
    start.assign(static_cast<std::size_t>(n_cells) + 1, 0);
    for (std::size_t i = 0; i < x.size(); ++i) {
      cell_of[i] = linear(coords(x[i]));
      ++start[static_cast<std::size_t>(cell_of[i]) + 1];
    }
    for (int c = 0; c < n_cells; ++c) start[c + 1] += start[c];
    order.resize(x.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < x.size(); ++i) order[fill[cell_of[i]]++] = static_cast<int>(i);
  }

  Eigen::Vector3i coords(const Vec3& p) const {
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a) {
      c[a] = std::clamp(static_cast<int>(std::floor((p[a] - origin[a]) / cell)), 0, dims[a] - 1);
    }
    return c;
  }
  int linear(const Eigen::Vector3i& c) const { return (c.z() * dims.y() + c.y()) * dims.x() + c.x(); }
};

}  // namespace

std::vector<PairIndex> pairs_within(const std::vector<Vec3>& x, double range) {
  std::vector<PairIndex> pairs;
  if (x.size() < 2) return pairs;
  if (!(range > 0.0) || !std::isfinite(range)) throw std::invalid_argument("pair range must be positive");
  const CellGrid grid(x, range);
  const double range2 = range * range;
  std::vector<int> partners;
  for (std::size_t i = 0; i < x.size(); ++i) {
    partners.clear();
    const Eigen::Vector3i c = grid.coords(x[i]);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i nc = c + Eigen::Vector3i(dx, dy, dz);
          if ((nc.array() < 0).any() || (nc.array() >= grid.dims.array()).any()) continue;
          const int cell = grid.linear(nc);
          for (int k = grid.start[cell]; k < grid.start[cell + 1]; ++k) {
            const int j = grid.order[k];
            if (j > static_cast<int>(i) && (x[i] - x[j]).squaredNorm() < range2) partners.push_back(j);
          }
        }
    std::sort(partners.begin(), partners.end());
    for (int j : partners) pairs.emplace_back(static_cast<int>(i), j);
  }
  return pairs;
}

PairList::PairList(double cutoff_m, double skin_m) : cutoff_(cutoff_m), skin_(skin_m) {
  if (!(cutoff_m > 0.0) || !(skin_m >= 0.0)) {
    throw std::invalid_argument("pair list needs a positive cut-off and a non-negative skin");
  }
}

void PairList::build(const std::vector<Vec3>& x, const std::vector<PairIndex>& bonded) {
  const std::vector<PairIndex> found = pairs_within(x, cutoff_ + skin_);
  std::vector<PairEntry> next;
  next.reserve(found.size());
  auto old = entries_.begin();
  auto bond = bonded.begin();
  for (const PairIndex& p : found) {
    while (bond != bonded.end() && *bond < p) ++bond;
    while (old != entries_.end() && PairIndex(old->i, old->j) < p) ++old;
    PairEntry e{p.first, p.second, bond != bonded.end() && *bond == p, false, ContactHistory{}};
    if (old != entries_.end() && old->i == p.first && old->j == p.second) {
      e.history_active = old->history_active;
      e.history = old->history;
    }
    next.push_back(e);
  }
  entries_ = std::move(next);
  x_at_build_ = x;
  ++builds_;
}

bool PairList::needs_rebuild(const std::vector<Vec3>& x) const {
  if (x_at_build_.size() != x.size()) return true;
  const double limit2 = 0.25 * skin_ * skin_;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if ((x[i] - x_at_build_[i]).squaredNorm() > limit2) return true;
  }
  return false;
}

void PairList::unbond(int i, int j) {
  const PairIndex key(std::min(i, j), std::max(i, j));
  auto it = std::lower_bound(entries_.begin(), entries_.end(), key, [](const PairEntry& e, const PairIndex& k) {
    return PairIndex(e.i, e.j) < k;
  });
  if (it != entries_.end() && it->i == key.first && it->j == key.second) {
    it->bonded = false;
    it->history_active = false;
    it->history.reset();
  }
}

}  // namespace sootfit::dem
