#include "sootfit/dem/necks.hpp"

#include <algorithm>
#include <cmath>

#include "sootfit/dem/neck_models.hpp"

namespace sootfit::dem {

NeckModel::NeckModel(std::vector<Neck> necks, const ParticleState& s, double radius_m, NeckRestLength rest)
    : necks_(std::move(necks)), energy_(necks_.size(), 0.0) {
  rest_m_.reserve(necks_.size());
  for (Neck& n : necks_) {
    if (n.i > n.j) std::swap(n.i, n.j);
    breakable_ = breakable_ || std::isfinite(n.e_crit_J);
    rest_m_.push_back(rest == NeckRestLength::Touching ? 2.0 * radius_m : (s.x[n.i] - s.x[n.j]).norm());
  }
}

std::unique_ptr<NeckModel> NeckModel::create(const NeckParams& params, std::vector<Neck> necks,
                                             const ParticleState& state, double radius_m) {
  if (params.model == NeckModelKind::BondedContact) {
    return std::make_unique<BondedContactNecks>(params.bonded, std::move(necks), state, radius_m,
                                                params.rest_length);
  }
  return std::make_unique<ConnectorSpringNecks>(params.bonded.k_n, params.bonded.gamma_n, std::move(necks),
                                                state, radius_m, params.rest_length);
}

std::vector<double> NeckModel::neck_energies_J(const ParticleState& state) const {
  std::vector<double> e(necks_.size());
  for (std::size_t k = 0; k < necks_.size(); ++k) e[k] = neck_energy_J(k, state);
  return e;
}

std::vector<double> initial_neck_energies_J(const NeckParams& params, const std::vector<Neck>& necks,
                                            const std::vector<Vec3>& x, double radius_m) {
  const ParticleState at_rest(x);
  return NeckModel::create(params, necks, at_rest, radius_m)->neck_energies_J(at_rest);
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
    const auto at = static_cast<std::ptrdiff_t>(*k);
    necks_.erase(necks_.begin() + at);
    rest_m_.erase(rest_m_.begin() + at);
    energy_.erase(energy_.begin() + at);
  }
  return breaks;
}

bool NeckModel::overstressed() const {
  if (!breakable_) return false;
  for (std::size_t k = 0; k < necks_.size(); ++k) {
    if (energy_[k] >= necks_[k].e_crit_J) return true;
  }
  return false;
}

std::vector<PairIndex> NeckModel::bonded_pairs() const {
  std::vector<PairIndex> pairs;
  pairs.reserve(necks_.size());
  for (const Neck& n : necks_) pairs.emplace_back(n.i, n.j);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace sootfit::dem
