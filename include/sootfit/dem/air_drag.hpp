#pragma once
// Drag of the surrounding gas on every sphere: Stokes drag with the
// Cunningham slip correction, the aerosol-science law for spheres of a few
// tens of nm in air (Knudsen number Kn = lambda / R of about 5 for R = 14 nm,
// the transition regime),
//
//   F = -(6 pi mu R / Cc) v,      tau = -(8 pi mu R^3 / Cc) omega,
//   Cc = 1 + Kn (1.257 + 0.400 exp(-1.10 / Kn))   (Davies 1945),
//
// with v and omega the sphere's own velocity and spin. Each sphere is dragged
// on its own: the shielding of one sphere by its neighbours is left out (weak
// in this regime, where the gas molecules' mean free path is several
// diameters), and the slip correction of rotation is taken equal to that of
// translation (an approximation). Dissipative: it stores no energy.
//
// For R = 14 nm, 1700 kg/m^3 in air at 20 C and 1 atm (mu = 1.81e-5 Pa s,
// lambda = 68 nm): Cc = 8.65, relaxation time m Cc / (6 pi mu R) = 35 ns.
#include <string>

#include "sootfit/dem/interaction.hpp"

namespace sootfit::dem {

struct AirDragParams {
  double viscosity_Pa_s = 1.81e-5;   // dynamic viscosity mu of the gas (air, 20 C)
  double mean_free_path_m = 6.8e-8;  // lambda (air, 20 C, 1 atm); 0: no slip (Cc = 1)
};

// Cc(Kn) of the formula above; 1 at Kn = 0.
double cunningham_correction(double knudsen);

class AirDrag : public Interaction {
 public:
  AirDrag(const AirDragParams& params, double radius_m);
  void add_forces(ParticleState& state, double hist_dt) override;
  double potential_energy(const ParticleState&) const override { return 0.0; }
  std::string name() const override { return "air_drag"; }

  double translational_coefficient_kg_s() const { return b_translation_; }   // 6 pi mu R / Cc
  double rotational_coefficient_kg_m2_s() const { return b_rotation_; }      // 8 pi mu R^3 / Cc

 private:
  double b_translation_;
  double b_rotation_;
};

}  // namespace sootfit::dem
