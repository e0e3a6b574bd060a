#pragma once
// Drag of the surrounding gas on every sphere, for spheres of a few tens of
// nm in air (Knudsen number Kn = lambda / R of about 5 for R = 14 nm, the
// transition regime towards free-molecular flow):
//
//   F   = -(6 pi mu R / Cc) v,       Cc = 1 + Kn (1.257 + 0.400 exp(-1.10 / Kn)),
//   tau = -(8 pi mu R^3 / Cr) omega,  Cr = 1 + 5.99 Kn,
//
// with v and omega the sphere's own velocity and spin. Cc is Davies' (1945)
// slip correction of Stokes drag. Cr joins the two limits of rotation: Stokes'
// 8 pi mu R^3 at Kn = 0, and at Kn >> 1 the free-molecular torque of diffuse
// reflection, (2 pi / 3) rho c R^4 omega (rho c the gas density times mean
// molecular speed), which with the kinetic-theory mean free path
// lambda = mu / (0.499 rho c) is 8 pi mu R^3 / (12 x 0.499 Kn).
//
// Each sphere is dragged on its own: the shielding of one sphere by its
// neighbours is left out. That holds for small clusters (lambda = 68 nm is
// 2.4 diameters) but not for large ones: an aggregate whose Rg is several
// lambda (1000 spheres: Rg = 8 lambda) is dragged several times more strongly
// than the real one. For a deposition it sets how fast the aggregate settles,
// not where. Dissipative: it stores no energy.
//
// For R = 14 nm, 1700 kg/m^3 in air at 20 C and 1 atm (mu = 1.81e-5 Pa s,
// lambda = 68 nm): Cc = 8.65, relaxation time m Cc / (6 pi mu R) = 35 ns;
// Cr = 30.1, spin relaxation time 2/5 m R^2 Cr / (8 pi mu R^3) = 37 ns.
#include <string>

#include "sootfit/dem/interaction.hpp"

namespace sootfit::dem {

struct AirDragParams {
  double viscosity_Pa_s = 1.81e-5;   // dynamic viscosity mu of the gas (air, 20 C)
  double mean_free_path_m = 6.8e-8;  // lambda (air, 20 C, 1 atm); 0: no slip (Cc = 1)
};

// Cc(Kn) and Cr(Kn) of the formulas above; 1 at Kn = 0.
double cunningham_correction(double knudsen);
double rotational_slip_correction(double knudsen);

class AirDrag : public CopyableInteraction<AirDrag> {
 public:
  AirDrag(const AirDragParams& params, double radius_m);
  void add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) override;
  double potential_energy(const ParticleState&) const override { return 0.0; }
  std::string name() const override { return "air_drag"; }

  double translational_coefficient_kg_s() const { return b_translation_; }   // 6 pi mu R / Cc
  double rotational_coefficient_kg_m2_s() const { return b_rotation_; }      // 8 pi mu R^3 / Cr

 private:
  double b_translation_;
  double b_rotation_;
};

}  // namespace sootfit::dem
