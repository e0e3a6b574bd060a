#include "sootfit/dem/necks.hpp"

#include <algorithm>
#include <cmath>

#include "sootfit/dem/neck_models.hpp"

namespace sootfit::dem {

NeckModel::NeckModel(std::vector<Neck> necks) : necks_(std::move(necks)), energy_(necks_.size(), 0.0) {
  for (Neck& n : necks_) {
    if (n.i > n.j) std::swap(n.i, n.j);
    breakable_ = breakable_ || std::isfinite(n.e_crit_J);
  }
}

std::unique_ptr<NeckModel> NeckModel::create(const NeckParams& params, std::vector<Neck> necks,
                                             const ParticleState& state, double radius_m) {
  if (params.model == NeckModelKind::BondedContact) {
    return std::make_unique<BondedContactNecks>(params.bonded, std::move(necks), radius_m);
  }
  return std::make_unique<ConnectorSpringNecks>(params.bonded.k_n, params.bonded.gamma_n, std::move(necks),
                                                state, radius_m);
}

std::vector<NeckBreak> NeckModel::break_overstressed(double time_s) {
  std::vector<NeckBreak> breaks;
  if (!breakable_) return breaks;
  std::vector<std::size_t> broken;
  for (std::size_t k = 0; k < necks_.size(); ++k) {
    if (energy_[k] >= necks_[k].e_crit_J) {
      breaks.push_back({time_s, necks_[k].i, necks_[k].j, energy_[k], necks_[k].e_crit_J});
      broken.push_back(k);
    }
  }
  // From the back, so that the remaining indices stay valid; order is kept.
  for (auto k = broken.rbegin(); k != broken.rend(); ++k) {
    erase_model_data(*k);
    necks_.erase(necks_.begin() + static_cast<std::ptrdiff_t>(*k));
    energy_.erase(energy_.begin() + static_cast<std::ptrdiff_t>(*k));
  }
  return breaks;
}

std::vector<PairIndex> NeckModel::bonded_pairs() const {
  std::vector<PairIndex> pairs;
  pairs.reserve(necks_.size());
  for (const Neck& n : necks_) pairs.emplace_back(n.i, n.j);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace sootfit::dem
