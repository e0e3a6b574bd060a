#pragma once
// Van der Waals (Hamaker) attraction between equal spheres and between a
// sphere and a plane, with the full geometric formulas and the gap saturated
// at h0 (physics.md section 5).
namespace sootfit::dem {

// Potential U(h) of two spheres of radii R1, R2 at surface gap h:
// U = -(A/6) [ 2 R1 R2 / a + 2 R1 R2 / (a + 4 R1 R2) + ln(a / (a + 4 R1 R2)) ],
// a = h^2 + 2 (R1 + R2) h.
double sphere_sphere_potential(double A_J, double R1_m, double R2_m, double h_m);
// Magnitude of the attractive force, dU/dh (positive), N.
double sphere_sphere_attraction(double A_J, double R1_m, double R2_m, double h_m);
// Equal spheres of radius R.
inline double sphere_sphere_potential(double A_J, double R_m, double h_m) {
  return sphere_sphere_potential(A_J, R_m, R_m, h_m);
}
inline double sphere_sphere_attraction(double A_J, double R_m, double h_m) {
  return sphere_sphere_attraction(A_J, R_m, R_m, h_m);
}
// Sphere-plane potential and attraction magnitude at gap h.
double sphere_plane_potential(double A_J, double R_m, double h_m);
double sphere_plane_attraction(double A_J, double R_m, double h_m);

enum class HamakerGeometry { SphereSphere, SpherePlane };

// A Hamaker interaction of one pair kind: constant A, saturation gap h0 (the
// force is constant for h < h0), and a cut-off gap beyond which it is zero.
struct HamakerLaw {
  double A_J = 0.0;
  double h0_m = 1e-9;
  double cutoff_gap_m = 14e-9;
  HamakerGeometry geometry = HamakerGeometry::SphereSphere;
  double partner_radius_m = 0.0;  // sphere-sphere: the other sphere's radius (0: same as the particle)

  bool enabled() const { return A_J > 0.0; }
  // Attraction magnitude at gap h for spheres of radius R (zero beyond the cut-off).
  double attraction(double R_m, double h_m) const;
  // Potential consistent with attraction() inside the cut-off: U(h) for h >= h0,
  // continued linearly below h0.
  double potential(double R_m, double h_m) const;
  // The unsaturated formula of this law's geometry at gap h.
  double unsaturated_attraction(double R_m, double h_m) const;
};

// A HamakerLaw bound to the particle radius, for force loops: the same
// values as HamakerLaw::attraction, with the saturated force below h0
// computed once.
class HamakerForce {
 public:
  HamakerForce(const HamakerLaw& law, double radius_m)
      : law_(law), radius_(radius_m), saturated_(law.unsaturated_attraction(radius_m, law.h0_m)) {}
  double operator()(double h_m) const {
    if (h_m >= law_.cutoff_gap_m) return 0.0;
    if (h_m <= law_.h0_m) return saturated_;
    return law_.unsaturated_attraction(radius_, h_m);
  }
  const HamakerLaw& law() const { return law_; }

 private:
  HamakerLaw law_;
  double radius_;
  double saturated_;
};

}  // namespace sootfit::dem
