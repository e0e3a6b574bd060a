#pragma once
// The two neck models behind NeckModel (see necks.hpp).
#include <array>

#include "sootfit/dem/necks.hpp"
#include "sootfit/dem/vec3_array.hpp"

namespace sootfit::dem {

// The published model: each neck is a contact (contact_law.hpp) without
// Coulomb limits whose normal spring acts in tension and compression about
// its rest length (2R, or the distance at creation; see NeckRestLength).
// Stored energy E = 1/2 (k_n xi_n^2 H(xi_n) + k_t |xi_t|^2 + k_r |xi_r|^2 +
// k_o xi_o^2), xi_n = |d| - rest. The levers stay those of the geometry.
class BondedContactNecks final : public NeckModel {
 public:
  BondedContactNecks(const ContactParams& params, std::vector<Neck> necks, const ParticleState& state,
                     double radius_m, NeckRestLength rest);
  void add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) override;
  double potential_energy(const ParticleState& state) const override;
  double neck_energy_J(std::size_t k, const ParticleState& state) const override;
  bool needs_orientation() const override { return false; }
  std::string name() const override { return "bonded_contact"; }
  std::unique_ptr<NeckModel> clone() const override { return std::make_unique<BondedContactNecks>(*this); }
  // The history springs of neck k.
  ContactHistory history(std::size_t k) const { return {xi_t_.get(k), xi_r_.get(k), xi_o_[k]}; }

 private:
  // The force loop runs in three passes over the necks, all in neck order:
  // gather (the pair's relative motion into the arrays below), compute (the
  // contact law on those arrays only, a loop the compiler vectorises) and
  // scatter (the forces onto the particles, in the order the contact law
  // adds them, so that each particle's sum is formed as before). With a
  // scope that leaves necks out, the same passes run over the covered necks
  // alone, their history springs copied into compact arrays and back.
  template <class M, bool kTrackEnergy>
  void add_forces_impl(ParticleState& state, double hist_dt);
  template <class M, bool kTrackEnergy>
  void add_forces_subset(ParticleState& state, double hist_dt, const ForceScope& scope);
  // The relative motion of `count` necks (ends ends_i[m], ends_j[m]) into
  // the scratch arrays at m, and their forces from there onto their ends.
  void gather(const ParticleState& state, const int* ends_i, const int* ends_j, std::size_t count);
  void scatter(ParticleState& state, const int* ends_i, const int* ends_j, std::size_t count) const;
  void erase_model_data(std::size_t k) override;
  // Energy of neck k at separation dist_m; the normal spring counts in
  // compression only when with_compression (E_neck leaves it out).
  double energy_J(std::size_t k, double dist_m, bool with_compression) const;

  ContactParams params_;
  double radius_;
  // Per neck, structure of arrays: the ends, the history springs.
  std::vector<int> i_, j_;
  Vec3Array xi_t_, xi_r_;  // sliding and rolling springs, m
  std::vector<double> xi_o_;  // torsion spring, m
  // Per neck, scratch of one evaluation: x_i - x_j, v_i - v_j, w_i + w_j,
  // w_i - w_j (gathered), the force on i and the torques on i and j.
  Vec3Array d_, dv_, w_sum_, w_diff_, force_i_, torque_i_, torque_j_;
  // A subset's evaluation (add_forces_subset): the covered necks, and their
  // history springs and rest lengths, compact, in the first entries.
  std::vector<std::size_t> subset_;
  std::vector<int> subset_i_, subset_j_;
  Vec3Array subset_xi_t_, subset_xi_r_;
  std::vector<double> subset_xi_o_, subset_rest_;
};

// The seed's model: five material points per particle (the contact point and
// +-R e1, +-R e2), joined pairwise by linear springs of stiffness k and
// dashpots gamma along each spring (the centre dashpot too, so that forces
// stay central and angular momentum is conserved). Side springs rest at the
// neck's rest length (2R, or the distance at creation; see NeckRestLength);
// the centre spring is a vector spring of rest length 0 whose points start
// half the rest length from each centre along n, so that it starts at zero
// length with AsCreated. Points are stored in each particle's body frame, so
// they stay exactly rigid with it.
class ConnectorSpringNecks final : public NeckModel {
 public:
  static constexpr int kSprings = 5;

  ConnectorSpringNecks(double k_N_m, double gamma_kg_s, std::vector<Neck> necks,
                       const ParticleState& state, double radius_m, NeckRestLength rest);
  void add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) override;
  double potential_energy(const ParticleState& state) const override;
  double neck_energy_J(std::size_t k, const ParticleState& state) const override;
  bool needs_orientation() const override { return true; }
  std::string name() const override { return "connector_springs"; }
  std::unique_ptr<NeckModel> clone() const override { return std::make_unique<ConnectorSpringNecks>(*this); }

 private:
  struct Anchors {
    std::array<Vec3, kSprings> on_i;  // body frame of particle i
    std::array<Vec3, kSprings> on_j;  // body frame of particle j
  };
  void erase_model_data(std::size_t k) override;
  // Elastic energy of one spring of neck k given its end-to-end vector.
  double spring_energy(std::size_t k, int spring, const Vec3& d) const;

  double k_;
  double gamma_;
  std::vector<Anchors> anchors_;
};

}  // namespace sootfit::dem
