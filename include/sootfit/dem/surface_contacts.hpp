#pragma once
// The frictional contacts of the particles with one rigid, non-rotating
// surface (the substrate, the tip): each particle's tangential history is
// kept while it touches the surface and dropped when the contact opens.
#include <cstddef>
#include <vector>

#include "sootfit/dem/contact_law.hpp"
#include "sootfit/dem/particles.hpp"

namespace sootfit::dem {

// Where a particle meets the surface: the normal from the surface towards the
// particle, the gap (negative: overlap) and the surface's velocity there.
struct SurfaceTouch {
  Vec3 normal;
  double gap_m;
  Vec3 surface_velocity_m_s;
};

class SurfaceContacts {
 public:
  explicit SurfaceContacts(std::size_t n_particles) : history_(n_particles), touching_(n_particles, 0) {}

  // The contact force on particle i, zero unless the gap is negative; the
  // torque is added to state.tau[i].
  template <class M>
  Vec3 force(std::size_t i, const ContactParams& params, const SurfaceTouch& touch, double radius_m,
             ParticleState& state, double hist_dt) {
    if (!(touch.gap_m < 0.0)) {
      release(i);
      return Vec3::Zero();
    }
    const ContactPoint c = sphere_surface_contact(touch.normal, touch.gap_m, radius_m, state.v[i], state.w[i],
                                                  touch.surface_velocity_m_s);
    const ContactForce cf = contact_force<M, true>(params, c, history_[i], hist_dt);
    touching_[i] = 1;
    state.tau[i] += cf.torque_i;
    return cf.force_i;
  }

  // Particle i is out of reach: its contact, if any, has opened.
  void release(std::size_t i) {
    if (!touching_[i]) return;
    history_[i].reset();
    touching_[i] = 0;
  }

  // Elastic energy of particle i's contact at this gap (zero when apart).
  double energy(std::size_t i, const ContactParams& params, double gap_m) const {
    return gap_m < 0.0 ? 0.5 * params.k_n * gap_m * gap_m + history_energy(params, history_[i]) : 0.0;
  }

 private:
  std::vector<ContactHistory> history_;
  std::vector<char> touching_;
};

}  // namespace sootfit::dem
