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
#include "sootfit/dem/interaction.hpp"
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

// Where a neck's springs rest. AsCreated: at the distance the pair has when
// the neck is made, so that every neck starts stress-free. Touching: at
// |d| = 2R (the published model), so that a pair formed within d_crit of
// touching starts loaded. The tangential springs start at zero either way.
enum class NeckRestLength { AsCreated, Touching };

struct NeckParams {
  NeckModelKind model = NeckModelKind::BondedContact;
  // Bonded contact: k_n, gamma_n and the three modes (mu, phi unused).
  // Connector springs: every spring has stiffness bonded.k_n and damping
  // bonded.gamma_n; the other fields are unused.
  ContactParams bonded;
  // Touching here keeps code that builds necks directly on the published
  // model; scenes default to AsCreated (necks.rest_length, scene_blocks.cpp).
  NeckRestLength rest_length = NeckRestLength::Touching;
};

class NeckModel {
 public:
  virtual ~NeckModel() = default;
  static std::unique_ptr<NeckModel> create(const NeckParams& params, std::vector<Neck> necks,
                                           const ParticleState& state, double radius_m);

  // Adds neck forces and torques to state.f / state.tau and records each
  // neck's stored energy at this state (for break_overstressed).
  // (Only the necks `scope` covers: the others keep their history and energy.)
  virtual void add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) = 0;
  // Elastic energy of all necks (compression included), for energy balances.
  virtual double potential_energy(const ParticleState& state) const = 0;
  virtual bool needs_orientation() const = 0;
  virtual std::string name() const = 0;
  // A copy of the model with its necks and history (Simulation::checkpoint).
  virtual std::unique_ptr<NeckModel> clone() const = 0;

  // Removes every neck whose stored energy, as of the last add_forces, is at
  // least its E_crit; returns the breaks.
  std::vector<NeckBreak> break_overstressed(double time_s);
  // Whether some neck's stored energy, as of the last add_forces, is at
  // least its E_crit (what break_overstressed would remove).
  bool overstressed() const;

  // Stored energy of neck k at `state` with its present history (the energy
  // compared with E_crit), and the same for every intact neck.
  virtual double neck_energy_J(std::size_t k, const ParticleState& state) const = 0;
  std::vector<double> neck_energies_J(const ParticleState& state) const;

  const std::vector<Neck>& necks() const { return necks_; }
  // Rest length of neck k: its normal spring (bonded contact) or its side
  // springs (connector springs).
  double rest_length_m(std::size_t k) const { return rest_m_[k]; }
  // Stored energy of neck k as of the last add_forces (tracked only when some
  // neck can break, i.e. has a finite E_crit).
  double stored_energy(std::size_t k) const { return energy_[k]; }
  bool breakable() const { return breakable_; }
  // The intact necks as sorted (i < j) pairs.
  std::vector<PairIndex> bonded_pairs() const;

 protected:
  NeckModel(std::vector<Neck> necks, const ParticleState& state, double radius_m, NeckRestLength rest);
  virtual void erase_model_data(std::size_t k) = 0;

  std::vector<Neck> necks_;
  std::vector<double> rest_m_;  // per neck, see rest_length_m
  std::vector<double> energy_;
  bool breakable_ = false;
};

// Stored energy of each neck at creation, for particles at rest at x (what
// E_crit is compared with before anything moves; with AsCreated, zero for
// bonded contacts and rounding-small for connector springs).
std::vector<double> initial_neck_energies_J(const NeckParams& params, const std::vector<Neck>& necks,
                                            const std::vector<Vec3>& x, double radius_m);

}  // namespace sootfit::dem
