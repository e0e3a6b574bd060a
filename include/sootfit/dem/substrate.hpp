#pragma once
// The substrate: the plane z = z0 as a body of infinite mass, with its own
// frictional contact and Hamaker parameters (physics.md section 6).
#include <optional>
#include <vector>

#include "sootfit/dem/contact_law.hpp"
#include "sootfit/dem/hamaker.hpp"
#include "sootfit/dem/interaction.hpp"
#include "sootfit/dem/surface_contacts.hpp"

namespace sootfit::dem {

struct SubstrateParams {
  double z_m = 0.0;
  std::optional<ContactParams> contact;
  std::optional<HamakerLaw> hamaker;  // geometry is forced to sphere-plane
};

class SubstrateForces final : public CopyableInteraction<SubstrateForces> {
 public:
  SubstrateForces(const SubstrateParams& params, std::size_t n_particles, double radius_m);
  void add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) override;
  double potential_energy(const ParticleState& state) const override;
  std::string name() const override { return "substrate"; }
  std::vector<std::size_t> touching(const ParticleState& state) const override;

 private:
  template <bool kContact, class M, bool kHamaker>
  void loop(ParticleState& state, double hist_dt, const ForceScope& scope);

  SubstrateParams params_;
  std::optional<HamakerForce> hamaker_;
  double radius_;
  SurfaceContacts contacts_;
};

}  // namespace sootfit::dem
