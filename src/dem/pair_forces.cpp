#include "sootfit/dem/pair_forces.hpp"

#include <algorithm>
#include <cmath>

namespace sootfit::dem {

PairForces::PairForces(std::optional<ContactParams> contact, std::optional<HamakerLaw> hamaker, PairList& pairs,
                       double radius_m)
    : contact_(contact), pairs_(&pairs), radius_(radius_m) {
  if (hamaker) hamaker_.emplace(*hamaker, radius_m);
}

std::string PairForces::name() const {
  std::string s;
  if (contact_) s = "contact";
  if (hamaker_) s += s.empty() ? "hamaker" : "+hamaker";
  return s;
}

void PairForces::add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) {
  const ContactParams none{};
  with_modes(contact_ ? *contact_ : none, [&]<class M>() {
    if (contact_ && hamaker_) loop<true, M, true>(state, hist_dt, scope);
    else if (contact_) loop<true, M, false>(state, hist_dt, scope);
    else if (hamaker_) loop<false, M, true>(state, hist_dt, scope);
  });
}

// The centre distance is taken only for a frictional contact: the Hamaker
// force comes from |d|^2 (HamakerForce::over_distance).
template <bool kContact, class M, bool kHamaker>
void PairForces::loop(ParticleState& s, double hist_dt, const ForceScope& scope) {
  const double R = radius_;
  const double cut = pairs_->cutoff();
  const double cut2 = cut * cut;
  const double touch2 = 4.0 * R * R;
  const bool scoped = scope.active != nullptr;  // (read once: the loop writes to memory)
  for (PairEntry& e : pairs_->entries()) {
    if (scoped && !scope.covers(static_cast<std::size_t>(e.i), static_cast<std::size_t>(e.j))) continue;
    const Vec3 d = s.x[e.i] - s.x[e.j];
    const double r2 = d.squaredNorm();
    const bool touching = r2 < touch2;
    if constexpr (kContact) {
      if (!touching && e.history_active) {
        e.history.reset();
        e.history_active = false;
      }
    }
    if (r2 >= cut2) continue;
    Vec3 f_i = Vec3::Zero();
    if constexpr (kContact) {
      if (touching && !e.bonded) {
        const double dist = std::sqrt(r2);
        const ContactPoint c = sphere_pair_contact(d, dist, R, s.v[e.i], s.v[e.j], s.w[e.i], s.w[e.j]);
        const ContactForce cf = contact_force<M, true>(*contact_, c, e.history, hist_dt);
        e.history_active = true;
        f_i = cf.force_i;
        s.tau[e.i] += cf.torque_i;
        s.tau[e.j] += cf.torque_j;
      }
    }
    if constexpr (kHamaker) f_i -= hamaker_->over_distance(r2) * d;
    s.f[e.i] += f_i;
    s.f[e.j] -= f_i;
  }
}

double PairForces::potential_energy(const ParticleState& s) const {
  double e = 0.0;
  const double R = radius_;
  for (const PairEntry& p : pairs_->entries()) {
    const double gap = (s.x[p.i] - s.x[p.j]).norm() - 2.0 * R;
    if (contact_ && !p.bonded && gap < 0.0) {
      e += 0.5 * contact_->k_n * gap * gap + history_energy(*contact_, p.history);
    }
    if (hamaker_) e += hamaker_->law().potential(R, gap);
  }
  return e;
}

std::vector<std::size_t> PairForces::touching(const ParticleState& s) const {
  std::vector<std::size_t> out;
  const double touch2 = 4.0 * radius_ * radius_;
  for (const PairEntry& p : pairs_->entries()) {
    if (!p.bonded && (s.x[p.i] - s.x[p.j]).squaredNorm() < touch2) {
      out.push_back(static_cast<std::size_t>(p.i) * s.size() + static_cast<std::size_t>(p.j));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace sootfit::dem
