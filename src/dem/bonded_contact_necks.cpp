#include "sootfit/dem/neck_models.hpp"

namespace sootfit::dem {

BondedContactNecks::BondedContactNecks(const ContactParams& params, std::vector<Neck> necks,
                                       const ParticleState& state, double radius_m, NeckRestLength rest)
    : NeckModel(std::move(necks), state, radius_m, rest),
      params_(params),
      radius_(radius_m),
      history_(necks_.size()) {}

void BondedContactNecks::add_forces(ParticleState& state, double hist_dt) {
  with_modes(params_, [&]<class M>() {
    if (breakable_) add_forces_impl<M, true>(state, hist_dt);
    else add_forces_impl<M, false>(state, hist_dt);
  });
}

template <class M, bool kTrackEnergy>
void BondedContactNecks::add_forces_impl(ParticleState& s, double hist_dt) {
  for (std::size_t k = 0; k < necks_.size(); ++k) {
    const int i = necks_[k].i;
    const int j = necks_[k].j;
    const Vec3 d = s.x[i] - s.x[j];
    const double dist = d.norm();
    ContactPoint c = sphere_pair_contact(d, dist, radius_, s.v[i], s.v[j], s.w[i], s.w[j]);
    c.overlap = rest_m_[k] - dist;  // the normal spring about the rest length; the levers keep the geometry
    const ContactForce cf = contact_force<M, false>(params_, c, history_[k], hist_dt);
    s.f[i] += cf.force_i;
    s.f[j] -= cf.force_i;
    s.tau[i] += cf.torque_i;
    s.tau[j] += cf.torque_j;
    if constexpr (kTrackEnergy) energy_[k] = energy_J(k, dist, false);
  }
}

double BondedContactNecks::energy_J(std::size_t k, double dist_m, bool with_compression) const {
  const double xi_n = dist_m - rest_m_[k];
  const double normal = with_compression || xi_n > 0.0 ? 0.5 * params_.k_n * xi_n * xi_n : 0.0;
  return normal + history_energy(params_, history_[k]);
}

double BondedContactNecks::neck_energy_J(std::size_t k, const ParticleState& s) const {
  return energy_J(k, (s.x[necks_[k].i] - s.x[necks_[k].j]).norm(), false);
}

double BondedContactNecks::potential_energy(const ParticleState& s) const {
  double e = 0.0;
  for (std::size_t k = 0; k < necks_.size(); ++k) {
    e += energy_J(k, (s.x[necks_[k].i] - s.x[necks_[k].j]).norm(), true);
  }
  return e;
}

void BondedContactNecks::erase_model_data(std::size_t k) {
  history_.erase(history_.begin() + static_cast<std::ptrdiff_t>(k));
}

}  // namespace sootfit::dem
