#include "sootfit/dem/substrate.hpp"

#include <algorithm>

namespace sootfit::dem {

SubstrateForces::SubstrateForces(const SubstrateParams& params, std::size_t n_particles, double radius_m)
    : params_(params), radius_(radius_m), contacts_(n_particles) {
  if (params_.hamaker) {
    params_.hamaker->geometry = HamakerGeometry::SpherePlane;
    hamaker_.emplace(*params_.hamaker, radius_m);
  }
}

void SubstrateForces::add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) {
  const ContactParams none{};
  with_modes(params_.contact ? *params_.contact : none, [&]<class M>() {
    if (params_.contact && params_.hamaker) loop<true, M, true>(state, hist_dt, scope);
    else if (params_.contact) loop<true, M, false>(state, hist_dt, scope);
    else if (params_.hamaker) loop<false, M, true>(state, hist_dt, scope);
  });
}

template <bool kContact, class M, bool kHamaker>
void SubstrateForces::loop(ParticleState& s, double hist_dt, const ForceScope& scope) {
  const Vec3 n = Vec3::UnitZ();
  const Vec3 still = Vec3::Zero();
  // At a gap of reach_m or more a particle feels nothing of the substrate.
  const double reach_m = kHamaker ? std::max(params_.hamaker->cutoff_gap_m, 0.0) : 0.0;
  const bool scoped = scope.active != nullptr;  // (read once: the loop writes to memory)
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (scoped && !scope.covers(i)) continue;
    const double gap = s.x[i].z() - params_.z_m - radius_;
    if (gap >= reach_m) {
      if constexpr (kContact) contacts_.release(i);
      continue;
    }
    Vec3 f = Vec3::Zero();
    if constexpr (kContact) f = contacts_.force<M>(i, *params_.contact, {n, gap, still}, radius_, s, hist_dt);
    if constexpr (kHamaker) f.z() -= (*hamaker_)(gap);
    s.f[i] += f;
  }
}

double SubstrateForces::potential_energy(const ParticleState& s) const {
  double e = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double gap = s.x[i].z() - params_.z_m - radius_;
    if (params_.contact) e += contacts_.energy(i, *params_.contact, gap);
    if (params_.hamaker) e += params_.hamaker->potential(radius_, gap);
  }
  return e;
}

std::vector<std::size_t> SubstrateForces::touching(const ParticleState& s) const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.x[i].z() - params_.z_m < radius_) out.push_back(i);
  }
  return out;
}

}  // namespace sootfit::dem
