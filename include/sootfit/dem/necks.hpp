#pragma once
// Sintered necks: two models behind one interface (physics.md section 4).
// - BondedContactNecks: the published model, the contact law without Coulomb
//   limits and with the normal spring acting in tension too.
// - ConnectorSpringNecks: the seed's model, five material points on each
//   particle joined by linear springs.
// A neck breaks after a step in which its stored energy (defined with the
// factor 1/2) reached its own E_crit; each break is recorded.
#include <memory>
#include <string>
#include <vector>

#include "sootfit/dem/contact_law.hpp"
#include "sootfit/dem/pair_list.hpp"

namespace sootfit::dem {

struct Neck {
  int i;
  int j;
  double e_crit_J;  // breaks when the stored energy reaches this
};

struct NeckBreak {
  double time_s;
  int i;
  int j;
  double energy_J;
  double e_crit_J;  // the neck's critical energy
};

enum class NeckModelKind { BondedContact, ConnectorSprings };

struct NeckParams {
  NeckModelKind model = NeckModelKind::BondedContact;
  // Bonded contact: k_n, gamma_n and the three modes (mu, phi unused).
  // Connector springs: every spring has stiffness bonded.k_n and damping
  // bonded.gamma_n; the other fields are unused.
  ContactParams bonded;
};

class NeckModel {
 public:
  virtual ~NeckModel() = default;
  static std::unique_ptr<NeckModel> create(const NeckParams& params, std::vector<Neck> necks,
                                           const ParticleState& state, double radius_m);

  // Adds neck forces and torques to state.f / state.tau and records each
  // neck's stored energy at this state (for break_overstressed).
  virtual void add_forces(ParticleState& state, double hist_dt) = 0;
  // Elastic energy of all necks (compression included), for energy balances.
  virtual double potential_energy(const ParticleState& state) const = 0;
  virtual bool needs_orientation() const = 0;
  virtual std::string name() const = 0;

  // Removes every neck whose stored energy, as of the last add_forces, is at
  // least its E_crit; returns the breaks.
  std::vector<NeckBreak> break_overstressed(double time_s);

  const std::vector<Neck>& necks() const { return necks_; }
  // Stored energy of neck k as of the last add_forces (tracked only when some
  // neck can break, i.e. has a finite E_crit).
  double stored_energy(std::size_t k) const { return energy_[k]; }
  bool breakable() const { return breakable_; }
  // The intact necks as sorted (i < j) pairs.
  std::vector<PairIndex> bonded_pairs() const;

 protected:
  explicit NeckModel(std::vector<Neck> necks);
  virtual void erase_model_data(std::size_t k) = 0;

  std::vector<Neck> necks_;
  std::vector<double> energy_;
  bool breakable_ = false;
};

}  // namespace sootfit::dem
