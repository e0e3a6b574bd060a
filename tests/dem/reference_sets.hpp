#pragma once
// Parameter sets of physics.md section 9, for tests.
#include "sootfit/dem/contact_law.hpp"
#include "sootfit/dem/hamaker.hpp"
#include "sootfit/dem/particles.hpp"

namespace sootfit::test {

inline constexpr double kRadius = 14e-9;  // m

inline dem::ParticleProperties set_a_particles() { return {kRadius, 1700.0}; }

// Set A frictional contact: k = 1e4 N/m in every mode, gamma_n, gamma_t,
// gamma_r = gamma_o = 5e-9, 1e-9, 2.5e-10 kg/s, mu_t = 1, mu_r = mu_o = 0.1.
inline dem::ContactParams set_a_contact() {
  dem::ContactParams p;
  p.k_n = 1e4;
  p.gamma_n = 5e-9;
  p.sliding = {1e4, 1e-9, 1.0, 1.0};
  p.rolling = {1e4, 2.5e-10, 0.1, 1.0};
  p.torsion = {1e4, 2.5e-10, 0.1, 1.0};
  return p;
}

// Set A bonded neck: k_n,b = k_t,b = k_r,b = k_o,b = 1e5 N/m, gamma 1.25e-7,
// 2.5e-8, 6.25e-9 kg/s.
inline dem::ContactParams set_a_neck() {
  dem::ContactParams p;
  p.k_n = 1e5;
  p.gamma_n = 1.25e-7;
  p.sliding = {1e5, 2.5e-8, 0.0, 1.0};
  p.rolling = {1e5, 6.25e-9, 0.0, 1.0};
  p.torsion = {1e5, 6.25e-9, 0.0, 1.0};
  return p;
}

// Set A Hamaker between particles: A = 1e-19 J, h0 = 1 nm, cut-off gap R.
inline dem::HamakerLaw set_a_hamaker() { return {1e-19, 1e-9, kRadius, dem::HamakerGeometry::SphereSphere}; }

// The same parameters with every damping set to zero.
inline dem::ContactParams undamped(dem::ContactParams p) {
  p.gamma_n = 0.0;
  p.sliding.gamma = p.rolling.gamma = p.torsion.gamma = 0.0;
  return p;
}

}  // namespace sootfit::test
