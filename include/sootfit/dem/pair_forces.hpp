#pragma once
// Particle-particle frictional contact and Hamaker attraction over the pair
// list. Each unordered pair is evaluated once and its force applied to both.
#include <optional>

#include "sootfit/dem/hamaker.hpp"
#include "sootfit/dem/interaction.hpp"
#include "sootfit/dem/pair_list.hpp"

namespace sootfit::dem {

class PairForces final : public CopyableInteraction<PairForces> {
 public:
  // Either part may be absent; an absent part is compiled out of the loop.
  PairForces(std::optional<ContactParams> contact, std::optional<HamakerLaw> hamaker, PairList& pairs,
             double radius_m);
  void add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) override;
  double potential_energy(const ParticleState& state) const override;
  std::string name() const override;
  // Pairs in frictional contact (touching and not joined by a neck).
  std::vector<std::size_t> touching(const ParticleState& state) const override;

 private:
  template <bool kContact, class M, bool kHamaker>
  void loop(ParticleState& state, double hist_dt, const ForceScope& scope);

  std::optional<ContactParams> contact_;
  std::optional<HamakerForce> hamaker_;
  PairList* pairs_;  // the simulation's list (a pointer, so that checkpoints can copy this)
  double radius_;
};

}  // namespace sootfit::dem
